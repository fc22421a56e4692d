// Durable sessions against in-process EddyServers sharing a state
// directory: a restart restores every session (id, config, run state,
// state) and it continues bit-identically with one that never stopped;
// checkpoint status; deletion; a directory that goes away and comes back.

#include <sys/stat.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "google/protobuf/util/message_differencer.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/server.h"
#include "tests/service/durability_configs.h"
#include "tests/support/wait_for.h"

namespace eddy::service {
namespace {

using eddy::testing::WaitFor;

class Server {
 public:
  explicit Server(const std::string& state_dir, double interval = 10) {
    EddyServer::Options options;
    options.listen = "127.0.0.1:0";
    options.workers = 2;
    options.state_dir = state_dir;
    options.checkpoint_interval = absl::Seconds(interval);
    auto started = EddyServer::Start(options);
    EXPECT_TRUE(started.ok()) << started.status();
    if (!started.ok()) return;
    server_ = std::move(started).value();
    stub_ = v1::Sessions::NewStub(grpc::CreateChannel(
        absl::StrCat("127.0.0.1:", server_->port()), grpc::InsecureChannelCredentials()));
  }
  ~Server() { Stop(); }
  void Stop() {
    if (server_ != nullptr) server_->Shutdown(absl::Seconds(5));
    server_.reset();
  }

  v1::Session Create(const v1::SessionConfig& config) {
    v1::CreateSessionRequest request;
    *request.mutable_config() = config;
    v1::Session out;
    grpc::ClientContext context;
    const grpc::Status status = stub_->CreateSession(&context, request, &out);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return out;
  }
  v1::Session Get(const std::string& id, grpc::Status* status_out = nullptr) {
    v1::GetSessionRequest request;
    request.set_id(id);
    v1::Session out;
    grpc::ClientContext context;
    const grpc::Status status = stub_->GetSession(&context, request, &out);
    if (status_out != nullptr) {
      *status_out = status;
    } else {
      EXPECT_TRUE(status.ok()) << status.error_message();
    }
    return out;
  }
  v1::Session Update(const v1::UpdateSessionRequest& request) {
    v1::Session out;
    grpc::ClientContext context;
    const grpc::Status status = stub_->UpdateSession(&context, request, &out);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return out;
  }
  v1::Session Pause(const std::string& id) {
    v1::UpdateSessionRequest request;
    request.set_id(id);
    request.set_run_state(v1::RUN_STATE_PAUSED);
    return Update(request);
  }
  v1::Session Step(const std::string& id, int64_t steps) {
    v1::StepSessionRequest request;
    request.set_id(id);
    request.set_steps(steps);
    v1::Session out;
    grpc::ClientContext context;
    const grpc::Status status = stub_->StepSession(&context, request, &out);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return out;
  }
  void Delete(const std::string& id) {
    v1::DeleteSessionRequest request;
    request.set_id(id);
    v1::DeleteSessionResponse out;
    grpc::ClientContext context;
    EXPECT_TRUE(stub_->DeleteSession(&context, request, &out).ok());
  }

 private:
  std::unique_ptr<EddyServer> server_;
  std::unique_ptr<v1::Sessions::Stub> stub_;
};

class DurabilityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/eddy-durability-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    root_ = tmpl;
    dir_ = root_ + "/state";
  }
  void TearDown() override { std::system(absl::StrCat("rm -rf '", root_, "'").c_str()); }

  bool Exists(const std::string& name) const {
    struct stat st;
    return ::stat(absl::StrCat(dir_, "/", name).c_str(), &st) == 0;
  }

  std::string root_;
  std::string dir_;
};

// Three sessions that between them use every part of the state: 3D float
// tracers with obstacles, 2D double inertial particles with a lifetime and
// gravity, a respawning domain.
v1::SessionConfig Tracers3() {
  v1::SessionConfig c;
  c.set_particle_count(3000);
  c.set_run_state(v1::RUN_STATE_PAUSED);
  v1::FieldTerm* t = c.mutable_field()->add_terms();
  t->set_kind(v1::FIELD_KIND_CURL_NOISE);
  t->mutable_curl()->mutable_fbm()->set_frequency(0.5);
  v1::Shape* o = t->mutable_curl()->mutable_obstacles()->add_shapes();
  o->set_kind(v1::SHAPE_KIND_SPHERE);
  o->set_radius(0.4);
  return c;
}
v1::SessionConfig Inertial2() {
  return eddy::testing::Inertial2Config(v1::RUN_STATE_PAUSED, 60);
}

void ExpectSameSession(const v1::Session& a, const v1::Session& b) {
  EXPECT_EQ(a.id(), b.id());
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(a.config(), b.config()))
      << a.config().DebugString() << "\nvs\n"
      << b.config().DebugString();
  EXPECT_EQ(a.run_state(), b.run_state());
  EXPECT_EQ(a.target_rate(), b.target_rate());
  EXPECT_EQ(a.step(), b.step());
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.state_hash(), b.state_hash());
  EXPECT_EQ(a.respawned(), b.respawned());
  EXPECT_EQ(a.snapshots_published(), b.snapshots_published());
}

TEST_F(DurabilityTest, ARestartRestoresEverySessionAndItContinuesBitIdentically) {
  std::string ids[2];
  v1::Session before[2];
  {
    Server a(dir_);
    ids[0] = a.Create(Tracers3()).id();
    ids[1] = a.Create(Inertial2()).id();
    a.Step(ids[0], 12);
    a.Step(ids[1], 9);
    // A config changed mid-run is what is restored.
    v1::UpdateSessionRequest u;
    u.set_id(ids[1]);
    u.set_dt(0.007);
    u.set_target_rate(123);
    a.Update(u);
    a.Step(ids[1], 30);  // past the 0.15 s lifetime: respawns, generations, ages
    for (int i = 0; i < 2; ++i) before[i] = a.Get(ids[i]);
    EXPECT_GT(before[1].respawned(), 0);
  }  // graceful shutdown: the final checkpoints
  EXPECT_TRUE(Exists(absl::StrCat(ids[0], ".ckpt")));

  Server b(dir_);
  for (int i = 0; i < 2; ++i) {
    const v1::Session after = b.Get(ids[i]);
    ExpectSameSession(before[i], after);
    EXPECT_TRUE(after.checkpoint().enabled());
    EXPECT_EQ(after.checkpoint().last_step(), before[i].step());
    EXPECT_GT(after.checkpoint().last_bytes(), 1500 * 4 * 4);
    EXPECT_EQ(after.run_state(), v1::RUN_STATE_PAUSED);  // paused stays paused
  }
  const v1::Session continued[2] = {b.Step(ids[0], 25), b.Step(ids[1], 25)};

  // The same sessions on a server without a state dir, never stopped.
  Server reference("");
  for (int i = 0; i < 2; ++i) {
    const std::string id = reference.Create(i == 0 ? Tracers3() : Inertial2()).id();
    if (i == 0) {
      reference.Step(id, 12 + 25);
    } else {
      reference.Step(id, 9);
      v1::UpdateSessionRequest u;
      u.set_id(id);
      u.set_dt(0.007);
      reference.Update(u);
      reference.Step(id, 30 + 25);
    }
    const v1::Session never_stopped = reference.Get(id);
    EXPECT_FALSE(never_stopped.checkpoint().enabled());
    EXPECT_EQ(continued[i].step(), never_stopped.step()) << i;
    EXPECT_EQ(continued[i].time(), never_stopped.time()) << i;
    EXPECT_EQ(continued[i].state_hash(), never_stopped.state_hash()) << i;
    EXPECT_EQ(continued[i].respawned(), never_stopped.respawned()) << i;
  }
}

TEST_F(DurabilityTest, RunningSessionsResumeRunningAndCheckpointStatusIsShown) {
  std::string id;
  {
    Server a(dir_, /*interval=*/0.05);
    v1::SessionConfig c = Tracers3();
    c.set_run_state(v1::RUN_STATE_RUNNING);
    c.set_target_rate(200);
    const v1::Session created = a.Create(c);
    id = created.id();
    // Written before CreateSession returned (the 50 ms checkpointer may
    // have written the stepping session again before it was described).
    EXPECT_GE(created.checkpoint().last_step(), 0);
    EXPECT_GE(created.checkpoint().written(), 1);
    EXPECT_GT(created.checkpoint().last_bytes(), 3000 * 5 * 4);
    EXPECT_GT(created.checkpoint().last_unix_seconds(), 1.7e9);
    // Periodic checkpoints follow the running session.
    ASSERT_TRUE(WaitFor([&] { return a.Get(id).checkpoint().last_step() >= 20; }));
    const v1::CheckpointStatus s = a.Get(id).checkpoint();
    EXPECT_GE(s.written(), 2);
    EXPECT_EQ(s.failures(), 0);
    EXPECT_EQ(s.last_error(), "");
    EXPECT_GT(s.last_write_seconds(), 0);
    EXPECT_GT(s.last_capture_seconds(), 0);  // the copy of 3000 particles takes time
  }
  Server b(dir_);
  const v1::Session restored = b.Get(id);
  EXPECT_EQ(restored.run_state(), v1::RUN_STATE_RUNNING);
  EXPECT_EQ(restored.target_rate(), 200);
  EXPECT_TRUE(WaitFor([&] { return b.Get(id).step() > restored.step() + 10; }));
}

TEST_F(DurabilityTest, PausingCheckpointsAtOnceAndDeletingRemovesTheFile) {
  Server a(dir_, /*interval=*/3600);  // no periodic pass within the test
  v1::SessionConfig c = Tracers3();
  c.set_run_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
  const std::string id = a.Create(c).id();
  ASSERT_TRUE(WaitFor([&] { return a.Get(id).step() >= 30; }));
  const v1::Session paused = a.Pause(id);
  ASSERT_TRUE(WaitFor([&] { return a.Get(id).checkpoint().written() >= 2; }));
  const v1::Session got = a.Get(id);
  EXPECT_EQ(got.checkpoint().last_step(), got.step());
  EXPECT_GE(got.step(), paused.step());
  const std::string file = absl::StrCat(id, ".ckpt");
  EXPECT_TRUE(Exists(file));
  a.Delete(id);
  EXPECT_FALSE(Exists(file));
  EXPECT_FALSE(Exists(file + ".tmp"));
}

TEST_F(DurabilityTest, ADirectoryThatGoesAwayIsReportedAndTheSimulationContinues) {
  Server a(dir_, /*interval=*/0.05);
  v1::SessionConfig c = Tracers3();
  c.set_run_state(v1::RUN_STATE_RUNNING);
  c.set_target_rate(300);
  const std::string id = a.Create(c).id();
  ASSERT_EQ(std::rename(dir_.c_str(), (dir_ + ".gone").c_str()), 0);
  ASSERT_TRUE(WaitFor([&] { return a.Get(id).checkpoint().failures() >= 2; }));
  v1::Session s = a.Get(id);
  EXPECT_NE(s.checkpoint().last_error().find("cannot create"), std::string::npos)
      << s.checkpoint().last_error();
  EXPECT_NE(s.checkpoint().last_error().find(dir_), std::string::npos);
  const int64_t written = s.checkpoint().written();
  const int64_t step = s.step();
  EXPECT_TRUE(WaitFor([&] { return a.Get(id).step() > step + 20; }));  // still running

  ASSERT_EQ(std::rename((dir_ + ".gone").c_str(), dir_.c_str()), 0);
  ASSERT_TRUE(WaitFor([&] {
    const v1::CheckpointStatus now = a.Get(id).checkpoint();
    return now.written() > written && now.last_error().empty();
  }));
  EXPECT_TRUE(Exists(absl::StrCat(id, ".ckpt")));
}

TEST_F(DurabilityTest, ASecondServerOnTheSameDirectoryIsRefused) {
  Server a(dir_);
  const std::string id = a.Create(Tracers3()).id();
  EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.state_dir = dir_;
  auto second = EddyServer::Start(options);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(second.status().message().find("in use by another eddyd"), std::string::npos)
      << second.status();
  EXPECT_EQ(a.Step(id, 3).step(), 3);  // the first is undisturbed
}

}  // namespace
}  // namespace eddy::service
