// Durable sessions with the real eddyd binary: SIGTERM loses nothing;
// kill -9 at random moments (20 runs) never loses a session or leaves an
// unreadable file, and every restored state is one the session really
// passed through (its hash equals an in-process reference run's at that
// step); damaged files are quarantined and the rest served; a file-size
// limit (as a full disk) is reported while the simulation continues; a
// second eddyd on the same directory exits non-zero.

#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/convert_sessions.h"
#include "server/sim/simulation.h"
#include "server/store/checkpoint.h"
#include "tests/service/durability_configs.h"
#include "tests/support/child_process.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/test_pki.h"
#include "tests/support/wait_for.h"

namespace eddy {
namespace {

using std::chrono::milliseconds;
using testing::EddydProcess;
using testing::ReadFile;
using testing::WaitFor;
using testing::WriteFile;

// The names in `dir`, sorted (none if it cannot be read).
std::vector<std::string> Files(const std::string& dir) {
  std::vector<std::string> names;
  if (DIR* d = opendir(dir.c_str())) {
    while (const dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") names.push_back(name);
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// True if `dir` holds a checkpoint being written (a *.tmp file).
bool HasTemporary(const std::string& dir) {
  for (const std::string& name : Files(dir)) {
    if (absl::EndsWith(name, ".tmp")) return true;
  }
  return false;
}

// One eddyd on a state directory, with the calls these tests make.
class Eddyd : public EddydProcess {
 public:
  Eddyd(const std::string& dir, std::vector<std::string> args = {},
        const std::vector<std::string>& wrapper = {})
      : EddydProcess(EDDYD_PATH, WithDir(dir, std::move(args)), wrapper) {
    stub_ = v1::Sessions::NewStub(grpc::CreateChannel(address(), grpc::InsecureChannelCredentials()));
  }

  grpc::Status Call(const std::function<grpc::Status(grpc::ClientContext*)>& rpc) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    return rpc(&context);
  }
  v1::Session Create(const v1::SessionConfig& config) {
    v1::CreateSessionRequest request;
    *request.mutable_config() = config;
    v1::Session out;
    const grpc::Status st =
        Call([&](grpc::ClientContext* c) { return stub_->CreateSession(c, request, &out); });
    EXPECT_TRUE(st.ok()) << st.error_message();
    return out;
  }
  grpc::Status Get(const std::string& id, v1::Session* out) {
    v1::GetSessionRequest request;
    request.set_id(id);
    return Call([&](grpc::ClientContext* c) { return stub_->GetSession(c, request, out); });
  }
  v1::Session Get(const std::string& id) {
    v1::Session out;
    const grpc::Status st = Get(id, &out);
    EXPECT_TRUE(st.ok()) << id << ": " << st.error_message();
    return out;
  }
  std::vector<v1::Session> List() {
    v1::ListSessionsResponse out;
    const grpc::Status st = Call([&](grpc::ClientContext* c) {
      return stub_->ListSessions(c, v1::ListSessionsRequest(), &out);
    });
    EXPECT_TRUE(st.ok()) << st.error_message();
    return {out.sessions().begin(), out.sessions().end()};
  }
  void SetRunState(const std::string& id, v1::RunState state) {
    v1::UpdateSessionRequest request;
    request.set_id(id);
    request.set_run_state(state);
    v1::Session out;
    const grpc::Status st =
        Call([&](grpc::ClientContext* c) { return stub_->UpdateSession(c, request, &out); });
    EXPECT_TRUE(st.ok()) << st.error_message();
  }
  v1::Session Step(const std::string& id, int64_t steps) {
    v1::StepSessionRequest request;
    request.set_id(id);
    request.set_steps(steps);
    v1::Session out;
    const grpc::Status st =
        Call([&](grpc::ClientContext* c) { return stub_->StepSession(c, request, &out); });
    EXPECT_TRUE(st.ok()) << st.error_message();
    return out;
  }

 private:
  static std::vector<std::string> WithDir(const std::string& dir, std::vector<std::string> args) {
    args.insert(args.begin(), {"--threads=2", absl::StrCat("--state_dir=", dir)});
    return args;
  }
  std::unique_ptr<v1::Sessions::Stub> stub_;
};

// The states a session passes through, by an in-process simulation of its
// config: hash(step) for any step reached so far.
class Reference {
 public:
  explicit Reference(const v1::SessionConfig& config) {
    service::RunSettings run;
    absl::StatusOr<SimulationConfig> c =
        service::SimulationConfigFromProto(config, service::ServerLimits(), &run);
    EXPECT_TRUE(c.ok()) << c.status();
    sim_ = Simulation::Create(*c);
    hashes_.push_back(sim_->StateHash());
  }
  uint64_t HashAt(int64_t step) {
    while (static_cast<int64_t>(hashes_.size()) <= step) {
      sim_->Step();
      hashes_.push_back(sim_->StateHash());
    }
    return hashes_[step];
  }

 private:
  std::unique_ptr<Simulation> sim_;
  std::vector<uint64_t> hashes_;
};

v1::SessionConfig Tracers(int64_t particles, v1::RunState state, double rate) {
  v1::SessionConfig c;
  c.set_particle_count(particles);
  c.set_run_state(state);
  c.set_target_rate(rate);
  return c;
}
v1::SessionConfig Inertial2(v1::RunState state, double rate) {
  return testing::Inertial2Config(state, rate);
}

// The step of `id`'s final checkpoint, from the log of a SIGTERM'ed eddyd.
int64_t FinalStep(const std::string& log, const std::string& id) {
  const std::regex pattern(absl::StrCat("session ", id, ": final checkpoint at step ([0-9]+)"));
  std::smatch match;
  if (!std::regex_search(log, match, pattern)) {
    ADD_FAILURE() << "no final checkpoint of " << id << " in:\n" << log;
    return -1;
  }
  return std::stoll(match[1].str());
}

TEST(DurabilityProcess, SigtermLosesNothing) {
  const std::string dir = testing::MakeTempDir("eddy-sigterm") + "/state";
  const v1::SessionConfig running = Tracers(2000, v1::RUN_STATE_RUNNING, 300);
  const v1::SessionConfig paused = Inertial2(v1::RUN_STATE_PAUSED, 60);
  std::string a, b;
  v1::Session b_before;
  int64_t a_final = -1;
  {
    // No periodic checkpoint in the test: what is restored is the final one.
    Eddyd eddyd(dir, {"--checkpoint_interval=3600"});
    a = eddyd.Create(running).id();
    b = eddyd.Create(paused).id();
    eddyd.Step(b, 37);
    b_before = eddyd.Get(b);
    ASSERT_TRUE(WaitFor([&] { return eddyd.Get(a).step() >= 40; }));
    const auto [took, code] = eddyd.Terminate();
    EXPECT_EQ(code, 0) << eddyd.log();
    a_final = FinalStep(eddyd.log(), a);
    EXPECT_GE(a_final, 40);
    EXPECT_EQ(FinalStep(eddyd.log(), b), 37);
  }
  Eddyd eddyd(dir, {"--checkpoint_interval=3600"});
  const v1::Session a_after = eddyd.Get(a);
  EXPECT_EQ(a_after.checkpoint().last_step(), a_final);
  Reference reference(running);
  EXPECT_EQ(eddyd.Get(b).state_hash(), b_before.state_hash());
  EXPECT_EQ(eddyd.Get(b).step(), 37);
  // The running session resumed; its restored state was the final one.
  EXPECT_GE(a_after.step(), a_final);
  const v1::Session a_now = eddyd.Step(a, 1);
  EXPECT_EQ(a_now.state_hash(), reference.HashAt(a_now.step()));
}

TEST(DurabilityProcess, KillNineAtRandomMomentsNeverLosesASessionOrAFile) {
  const std::string dir = testing::MakeTempDir("eddy-kill9") + "/state";
  // Checkpoints as often as they can go: kills land during writes.
  const std::vector<std::string> args = {"--checkpoint_interval=0.02"};
  std::map<std::string, v1::SessionConfig> configs;
  std::map<std::string, std::unique_ptr<Reference>> references;
  std::map<std::string, int64_t> last_restored;
  std::mt19937 rng(20261215);
  std::uniform_int_distribution<int> pause_ms(0, 400);
  constexpr int kRuns = 20;
  int checked = 0, cut_writes = 0;
  for (int run = 0; run < kRuns; ++run) {
    SCOPED_TRACE(absl::StrCat("run ", run));
    Eddyd eddyd(dir, args);
    ASSERT_FALSE(eddyd.address().empty());
    // Every session created so far is back, in a state it passed through.
    // Paused while they are checked, so that the reference runs (in this
    // process, on one thread, perhaps under a sanitizer) have a fixed
    // number of steps to catch up on; resumed for the next kill.
    const std::vector<v1::Session> sessions = eddyd.List();
    EXPECT_EQ(sessions.size(), configs.size()) << eddyd.log();
    for (const v1::Session& s : sessions) eddyd.SetRunState(s.id(), v1::RUN_STATE_PAUSED);
    for (const v1::Session& s : sessions) {
      ASSERT_EQ(configs.count(s.id()), 1u) << s.id();
      // The first Get may see a step or two after the restore; the log
      // names the restored step and the hash must be its state's.
      const std::regex pattern(absl::StrCat("session ", s.id(), " restored at step ([0-9]+)"));
      std::smatch match;
      const std::string log = eddyd.log();
      ASSERT_TRUE(std::regex_search(log, match, pattern)) << log;
      const int64_t restored = std::stoll(match[1].str());
      EXPECT_GE(restored, last_restored[s.id()]);
      last_restored[s.id()] = restored;
      EXPECT_GE(s.checkpoint().last_step(), restored);
      // Pin a state to compare: one StepSession, then its hash.
      const v1::Session stepped = eddyd.Step(s.id(), 1);
      EXPECT_EQ(stepped.state_hash(), references[s.id()]->HashAt(stepped.step()))
          << s.id() << " at step " << stepped.step();
      ++checked;
    }
    for (const v1::Session& s : sessions) eddyd.SetRunState(s.id(), v1::RUN_STATE_RUNNING);
    if (run == 0) {
      // Paced, so that the reference runs (in this process, one thread,
      // perhaps under a sanitizer) keep up with eddyd; the large one's
      // 0.6 MB checkpoints take a while to write.
      for (const v1::SessionConfig& c :
           {Tracers(3000, v1::RUN_STATE_RUNNING, 50), Inertial2(v1::RUN_STATE_RUNNING, 50),
            Tracers(30000, v1::RUN_STATE_RUNNING, 5)}) {
        const std::string id = eddyd.Create(c).id();
        configs[id] = c;
        references[id] = std::make_unique<Reference>(c);
      }
    }
    if (run == 7) {
      // Killed right after CreateSession returned: the session survives.
      const v1::SessionConfig c = Tracers(1000, v1::RUN_STATE_RUNNING, 50);
      const std::string id = eddyd.Create(c).id();
      configs[id] = c;
      references[id] = std::make_unique<Reference>(c);
    } else if (run % 2 == 1) {
      // Aimed: killed as soon as a write is under way (a temporary file
      // exists), or after 2 s.
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      while (!HasTemporary(dir) && std::chrono::steady_clock::now() < deadline) {
      }
    } else {
      std::this_thread::sleep_for(milliseconds(pause_ms(rng)));
    }
    eddyd.Kill();
    // Every file left is a readable checkpoint; nothing was quarantined.
    for (const std::string& name : Files(dir)) {
      if (absl::EndsWith(name, ".tmp")) ++cut_writes;
      if (name == "LOCK" || name == "quarantine" || absl::EndsWith(name, ".tmp")) continue;
      absl::StatusOr<store::SessionCheckpoint> c =
          store::DecodeCheckpoint(ReadFile(absl::StrCat(dir, "/", name)));
      EXPECT_TRUE(c.ok()) << name << ": " << c.status();
    }
    EXPECT_TRUE(Files(dir + "/quarantine").empty());
  }
  // How many kills cut a write short (left a temporary file), for the log.
  std::printf("%d of %d kills cut a checkpoint write short\n", cut_writes, kRuns);
  EXPECT_GT(cut_writes, 0) << "no kill landed during a write: the test lost its point";
  EXPECT_EQ(configs.size(), 4u);
  EXPECT_GE(checked, 3 * (kRuns - 1));
  // The sessions got somewhere across the kills.
  for (const auto& [id, step] : last_restored) EXPECT_GT(step, 0) << id;
}

TEST(DurabilityProcess, DamagedFilesAreQuarantinedAndTheRestServed) {
  const std::string dir = testing::MakeTempDir("eddy-damaged") + "/state";
  std::vector<std::string> ids;
  {
    Eddyd eddyd(dir);
    for (int i = 0; i < 5; ++i) {
      ids.push_back(
          eddyd.Create(Tracers(i == 4 ? 5000 : 1000, v1::RUN_STATE_PAUSED, 60)).id());
    }
    eddyd.Step(ids[0], 5);
    EXPECT_EQ(eddyd.Terminate().second, 0);
  }
  auto path = [&](const std::string& name) { return absl::StrCat(dir, "/", name); };
  auto file_of = [&](int i) { return path(store::CheckpointFileName(ids[i])); };
  const std::string good = ReadFile(file_of(0));
  std::map<std::string, std::string> damaged;  // file name -> the reason logged
  // Truncated (a write cut short outside eddyd's atomic protocol).
  std::string bytes = ReadFile(file_of(1));
  WriteFile(file_of(1), bytes.substr(0, bytes.size() / 2));
  damaged[store::CheckpointFileName(ids[1])] = "truncated";
  // A flipped bit.
  bytes = ReadFile(file_of(2));
  bytes[bytes.size() / 2] ^= 0x10;
  WriteFile(file_of(2), bytes);
  damaged[store::CheckpointFileName(ids[2])] = "checksum mismatch";
  // Another format version.
  bytes = ReadFile(file_of(3));
  bytes[8] = 9;
  WriteFile(file_of(3), bytes);
  damaged[store::CheckpointFileName(ids[3])] = "version 9";
  // A sound file over this server's limits (the restart below allows 4000
  // particles) is not restored but stays in place, for a start with a
  // higher limit.
  const std::string over_limit = store::CheckpointFileName(ids[4]);
  const std::string over_limit_bytes = ReadFile(path(over_limit));
  // Foreign, empty, and a copy under another session's name.
  WriteFile(path("notes.ckpt"), "#!/bin/sh\necho hello\n");
  damaged["notes.ckpt"] = "foreign";
  WriteFile(path("empty.ckpt"), "");
  damaged["empty.ckpt"] = "foreign";
  WriteFile(path("s-000000000000.ckpt"), good);
  damaged["s-000000000000.ckpt"] = "holds session";
  std::map<std::string, std::string> contents;
  for (const auto& [name, reason] : damaged) contents[name] = ReadFile(path(name));

  Eddyd eddyd(dir, {"--max_particles=4000"});
  const std::vector<v1::Session> served = eddyd.List();
  ASSERT_EQ(served.size(), 1u) << eddyd.log();
  EXPECT_EQ(served[0].id(), ids[0]);
  EXPECT_EQ(served[0].step(), 5);
  const std::string log = eddyd.log();
  for (const auto& [name, reason] : damaged) {
    const std::regex line(absl::StrCat("checkpoint [^\n]*/", name, " cannot be restored: [^\n]*",
                                       reason, "[^\n]*moved to [^\n]*quarantine/", name));
    EXPECT_TRUE(std::regex_search(log, line)) << name << " (" << reason << ") in:\n" << log;
    // Moved, never deleted: the bytes are all there.
    EXPECT_TRUE(ReadFile(absl::StrCat(dir, "/quarantine/", name)) == contents[name]) << name;
  }
  EXPECT_EQ(Files(dir + "/quarantine").size(), damaged.size());
  EXPECT_TRUE(std::regex_search(
      log, std::regex(absl::StrCat("checkpoint [^\n]*/", over_limit,
                                   " is not restored: [^\n]*max_particles[^\n]*stays in place"))))
      << log;
  EXPECT_TRUE(ReadFile(path(over_limit)) == over_limit_bytes);
  // The server works: the restored session steps and a new one is created.
  EXPECT_EQ(eddyd.Step(ids[0], 2).step(), 7);
  EXPECT_FALSE(eddyd.Create(Tracers(100, v1::RUN_STATE_PAUSED, 60)).id().empty());
}

TEST(DurabilityProcess, AFullDiskIsReportedAndTheSimulationContinues) {
  const std::string dir = testing::MakeTempDir("eddy-full") + "/state";
  // A file-size limit makes every write past 200 kB fail (EFBIG), as a
  // full disk makes it fail with ENOSPC: the 20000-particle session's
  // 400 kB checkpoints fail, the 1000-particle one's 20 kB succeed.
  Eddyd eddyd(dir, {"--checkpoint_interval=0.05"}, {"/usr/bin/prlimit", "--fsize=200000"});
  ASSERT_FALSE(eddyd.address().empty());
  const v1::Session big = eddyd.Create(Tracers(20000, v1::RUN_STATE_RUNNING, 200));
  const v1::Session small = eddyd.Create(Tracers(1000, v1::RUN_STATE_RUNNING, 200));
  // The write on creation has been tried by the time Create answers; the
  // periodic checkpointer (every 50 ms, the session already stepping) may
  // have tried again before Create describes the session (seen under ASan).
  EXPECT_GE(big.checkpoint().failures(), 1);
  EXPECT_TRUE(absl::StrContains(big.checkpoint().last_error(), "File too large"))
      << big.checkpoint().last_error();
  EXPECT_EQ(big.checkpoint().last_step(), -1);
  EXPECT_GE(small.checkpoint().written(), 1);
  const int64_t step = eddyd.Get(big.id()).step();
  ASSERT_TRUE(WaitFor([&] {
    const v1::Session s = eddyd.Get(big.id());
    return s.checkpoint().failures() >= 3 && s.step() > step + 20;
  }));
  EXPECT_TRUE(WaitFor([&] { return eddyd.Get(small.id()).checkpoint().written() >= 3; }));
  EXPECT_EQ(eddyd.Get(small.id()).checkpoint().failures(), 0);
  // Logged once per distinct error, not once per attempt.
  const std::string log = eddyd.log();
  const std::string needle = absl::StrCat("session ", big.id(), ": checkpoint of step");
  size_t count = 0;
  for (size_t at = log.find(needle); at != std::string::npos; at = log.find(needle, at + 1)) {
    ++count;
  }
  EXPECT_EQ(count, 1u) << log;
  // Failed writes leave no temporary file behind (checked once eddyd has
  // stopped: while it runs, a write under way legitimately has one).
  EXPECT_EQ(eddyd.Terminate().second, 0);
  EXPECT_FALSE(HasTemporary(dir)) << absl::StrJoin(Files(dir), " ");
}

TEST(DurabilityProcess, ASecondEddydOnTheSameDirectoryExitsNonZero) {
  const std::string dir = testing::MakeTempDir("eddy-lock") + "/state";
  Eddyd first(dir);
  const std::string id = first.Create(Tracers(500, v1::RUN_STATE_PAUSED, 60)).id();
  testing::Child second({EDDYD_PATH, "--listen=127.0.0.1:0", absl::StrCat("--state_dir=", dir)});
  const int status = second.Wait(std::chrono::seconds(60));
  EXPECT_EQ(testing::ExitCode(status), 2) << second.Stderr();
  EXPECT_TRUE(absl::StrContains(second.Stderr(), "in use by another eddyd (pid "))
      << second.Stderr();
  EXPECT_EQ(first.Step(id, 3).step(), 3);
  EXPECT_EQ(first.List().size(), 1u);
}

}  // namespace
}  // namespace eddy
