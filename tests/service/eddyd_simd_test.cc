// eddyd --simd with the real binary: every target this CPU runs steps the
// same sessions to the same state_hash (simd.h's promise, seen through the
// service), the start-up log names the target in use, and a bad choice is a
// start-up error (exit 2) that names the valid ones.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <iterator>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/field/simd.h"
#include "tests/support/child_process.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/wait_for.h"

namespace eddy {
namespace {

using std::chrono::seconds;

constexpr int kSteps = 20;

// eddyd on one worker with --simd=`target`.
class Eddyd : public testing::EddydProcess {
 public:
  explicit Eddyd(const std::string& target)
      : EddydProcess(EDDYD_PATH, {"--threads=1", absl::StrCat("--simd=", target)}) {}

  std::unique_ptr<v1::Sessions::Stub> Sessions() const {
    auto channel = grpc::CreateChannel(address(), grpc::InsecureChannelCredentials());
    EXPECT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() + seconds(30)));
    return v1::Sessions::NewStub(channel);
  }
};

// The names of `targets`, "avx512, avx2, sse4, scalar" (as simd.cc lists them).
std::string Names(const std::vector<SimdTarget>& targets) {
  return absl::StrJoin(targets, ", ", [](std::string* out, SimdTarget t) {
    absl::StrAppend(out, SimdTargetName(t));
  });
}

std::unique_ptr<grpc::ClientContext> Context() {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + seconds(60));
  return c;
}

// A paused session of 4096 tracers from a fixed emitter seed in the curl
// noise of seed 7; `edit` changes it from there.
struct SessionCase {
  std::string name;
  void (*edit)(v1::SessionConfig*, v1::CurlNoiseSpec*);
};

v1::SessionConfig Config(const SessionCase& c) {
  v1::SessionConfig config;
  config.set_particle_count(4096);
  config.mutable_emitter()->set_seed(11);
  config.set_run_state(v1::RUN_STATE_PAUSED);
  v1::FieldTerm* term = config.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  term->mutable_curl()->set_seed(7);
  term->mutable_curl()->mutable_fbm()->set_frequency(0.5);
  c.edit(&config, term->mutable_curl());
  return config;
}

const SessionCase kCases[] = {
    {"3D steady float RK4", [](v1::SessionConfig*, v1::CurlNoiseSpec*) {}},
    {"3D time-varying",
     [](v1::SessionConfig*, v1::CurlNoiseSpec* curl) { curl->set_time_scale(0.05); }},
    {"3D double", [](v1::SessionConfig* config,
                     v1::CurlNoiseSpec*) { config->set_precision(v1::PRECISION_DOUBLE); }},
    {"3D sphere obstacle",
     [](v1::SessionConfig*, v1::CurlNoiseSpec* curl) {
       v1::Shape* sphere = curl->mutable_obstacles()->add_shapes();
       sphere->set_kind(v1::SHAPE_KIND_SPHERE);
       sphere->set_radius(0.5);
     }},
    {"2D", [](v1::SessionConfig* config,
              v1::CurlNoiseSpec*) { config->mutable_field()->set_dimension(2); }},
};

// A case's state_hash when created and after kSteps steps.
struct Hashes {
  uint64_t created = 0;
  uint64_t stepped = 0;
};

Hashes StepCase(v1::Sessions::Stub& stub, const SessionCase& c) {
  v1::CreateSessionRequest create;
  *create.mutable_config() = Config(c);
  v1::Session created;
  grpc::Status status = stub.CreateSession(Context().get(), create, &created);
  EXPECT_TRUE(status.ok()) << c.name << ": " << status.error_message();
  v1::StepSessionRequest step;
  step.set_id(created.id());
  step.set_steps(kSteps);
  v1::Session stepped;
  status = stub.StepSession(Context().get(), step, &stepped);
  EXPECT_TRUE(status.ok()) << c.name << ": " << status.error_message();
  EXPECT_EQ(stepped.step(), kSteps) << c.name;
  v1::GetSessionRequest get;
  get.set_id(created.id());
  v1::Session got;
  status = stub.GetSession(Context().get(), get, &got);
  EXPECT_TRUE(status.ok()) << c.name << ": " << status.error_message();
  return {created.state_hash(), got.state_hash()};
}

TEST(EddydSimd, EveryTargetStepsSessionsToTheSameStateHash) {
  const std::vector<SimdTarget> targets = SupportedSimdTargets();
  ASSERT_EQ(targets.back(), SimdTarget::kScalar);
  if (targets.size() < 2) GTEST_SKIP() << "this CPU runs only the scalar target";
  std::vector<Hashes> scalar;  // per case
  // Scalar first: the reference every vector target must match.
  for (auto t = targets.rbegin(); t != targets.rend(); ++t) {
    const std::string name = SimdTargetName(*t);
    Eddyd eddyd(name);
    ASSERT_FALSE(eddyd.address().empty());
    // The flag took effect: this process runs `name`, not the CPU's best.
    ASSERT_TRUE(testing::WaitFor([&] {
      return eddyd.log().find(absl::StrCat("simd=", name, "\n")) != std::string::npos;
    })) << eddyd.log();
    auto stub = eddyd.Sessions();
    for (size_t i = 0; i < std::size(kCases); ++i) {
      const Hashes h = StepCase(*stub, kCases[i]);
      if (*t == SimdTarget::kScalar) {
        // Not vacuous: the steps moved the particles.
        EXPECT_NE(h.stepped, h.created) << kCases[i].name;
        scalar.push_back(h);
        continue;
      }
      EXPECT_EQ(h.created, scalar[i].created) << kCases[i].name << " on " << name;
      EXPECT_EQ(h.stepped, scalar[i].stepped)
          << kCases[i].name << ": " << kSteps << " steps on " << name << " differ from scalar";
    }
    EXPECT_EQ(eddyd.Terminate().second, 0) << eddyd.log();
  }
}

TEST(EddydSimd, StartupLogNamesTheTargetInUse) {
  {
    Eddyd scalar("scalar");
    EXPECT_TRUE(testing::WaitFor([&] {
      return scalar.log().find("simd=scalar\n") != std::string::npos;
    })) << scalar.log();
  }
  // auto = the best target the CPU runs.
  const std::string best = SimdTargetName(SupportedSimdTargets().front());
  Eddyd automatic("auto");
  EXPECT_TRUE(testing::WaitFor([&] {
    return automatic.log().find(absl::StrCat("simd=", best, "\n")) != std::string::npos;
  })) << automatic.log();
}

// eddyd with --simd=`target`, expected to exit at once: its exit code and stderr.
std::pair<int, std::string> RunToExit(const std::string& target) {
  testing::Child child({EDDYD_PATH, "--listen=127.0.0.1:0", absl::StrCat("--simd=", target)});
  const int code = testing::ExitCode(child.Wait(seconds(30)));
  return {code, child.Stderr()};
}

TEST(EddydSimd, UnknownTargetIsAStartupErrorNamingTheChoices) {
  const auto [code, err] = RunToExit("bogus");
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find("--simd"), std::string::npos) << err;
  EXPECT_NE(err.find("'bogus'"), std::string::npos) << err;
  EXPECT_NE(err.find("auto, avx512vbmi, avx512, avx2, sse4, scalar"), std::string::npos) << err;
  EXPECT_EQ(err.find("listening"), std::string::npos) << err;
}

TEST(EddydSimd, TargetThisCpuCannotRunIsAStartupErrorNamingItsTargets) {
  const std::vector<SimdTarget> supported = SupportedSimdTargets();
  std::vector<SimdTarget> unsupported;
  for (SimdTarget t :
       {SimdTarget::kAvx512Vbmi, SimdTarget::kAvx512, SimdTarget::kAvx2, SimdTarget::kSse4}) {
    if (std::find(supported.begin(), supported.end(), t) == supported.end()) {
      unsupported.push_back(t);
    }
  }
  if (unsupported.empty()) GTEST_SKIP() << "this CPU runs every target: " << Names(supported);
  for (SimdTarget t : unsupported) {
    const auto [code, err] = RunToExit(SimdTargetName(t));
    EXPECT_EQ(code, 2) << err;
    EXPECT_NE(err.find(absl::StrCat("cannot run SIMD target ", SimdTargetName(t))),
              std::string::npos)
        << err;
    EXPECT_NE(err.find(absl::StrCat("supports ", Names(supported))), std::string::npos) << err;
  }
}

}  // namespace
}  // namespace eddy
