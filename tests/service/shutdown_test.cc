// eddyd's exit on SIGTERM, with the real binary: it exits 0 within
// --shutdown_grace plus a moment, whatever its clients do (issue 9, defect 4:
// an idle open channel held exit for up to 5 s, and a large response sent
// before SIGTERM held it for 10 s after "shut down").

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eddy/v1/fields.grpc.pb.h"
#include "eddy/v1/studies.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/wait_for.h"

namespace eddy {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

// Bound on the time from SIGTERM to exit beyond the grace period. The fixed
// server needs a few milliseconds; the old one needed 5 s (idle channel) or
// 10 s (after a large response). Generous, so a loaded machine passes.
constexpr auto kExitSlack = seconds(3);

// eddyd with one worker and the given grace, plus what these tests need.
class Eddyd : public testing::EddydProcess {
 public:
  explicit Eddyd(double grace)
      : EddydProcess(EDDYD_PATH, {"--threads=1", absl::StrCat("--shutdown_grace=", grace)}) {}

  std::shared_ptr<grpc::Channel> Connect() const {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(-1);
    auto channel = grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args);
    EXPECT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() + seconds(30)));
    return channel;
  }

  // CPU seconds the process has used (user + system), from /proc.
  double CpuSeconds() const {
    std::ifstream stat(absl::StrCat("/proc/", pid(), "/stat"));
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    // Fields after the parenthesised command: state is field 3, utime 14, stime 15.
    std::istringstream rest(text.substr(text.rfind(')') + 2));
    std::string field;
    double ticks = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i >= 14) ticks += std::stod(field);
    }
    return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
  }
};

// Velocity on a 3D grid of `side`^3 points of `octaves`-octave curl noise.
v1::SampleVelocityRequest GridRequest(int side, int octaves, bool jacobian) {
  v1::SampleVelocityRequest request;
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  term->mutable_curl()->mutable_fbm()->set_octaves(octaves);
  for (int k = 0; k < 3; ++k) {
    request.mutable_grid()->add_counts(side);
    request.mutable_grid()->add_min(-1);
    request.mutable_grid()->add_max(1);
  }
  request.set_jacobian(jacobian);
  return request;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

TEST(EddydShutdown, IdleOpenChannelDoesNotDelayExit) {
  Eddyd eddyd(/*grace=*/30);
  auto channel = eddyd.Connect();  // open, connected and idle until exit
  const auto [elapsed, code] = eddyd.Terminate();
  EXPECT_EQ(code, 0) << eddyd.log();
  EXPECT_LT(elapsed, kExitSlack) << Seconds(elapsed) << " s\n" << eddyd.log();
}

TEST(EddydShutdown, LargeResponseBeforeSigtermDoesNotDelayExit) {
  Eddyd eddyd(/*grace=*/30);
  auto channel = eddyd.Connect();
  auto stub = v1::Fields::NewStub(channel);
  // 128^3 velocities: a 50 MB response.
  grpc::ClientContext context;
  v1::SampleVelocityResponse response;
  const grpc::Status status = stub->SampleVelocity(&context, GridRequest(128, 1, false), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.velocities_size(), 3 * 128 * 128 * 128);
  const auto [elapsed, code] = eddyd.Terminate();
  EXPECT_EQ(code, 0) << eddyd.log();
  EXPECT_LT(elapsed, kExitSlack) << Seconds(elapsed) << " s\n" << eddyd.log();
}

TEST(EddydShutdown, CallsRunningAtTheDeadlineAreCancelledPromptly) {
  constexpr double kGrace = 0.5;
  Eddyd eddyd(kGrace);
  auto channel = eddyd.Connect();
  auto stub = v1::Studies::NewStub(channel);
  // Three calls of seconds each (backward Euler, 2 10^6 Newton steps through
  // 12-octave curl noise, and their fine RK4 reference): still running when
  // the grace period ends.
  v1::RunConvergenceRequest study;
  study.set_problem(v1::STUDY_PROBLEM_FIELD);
  study.add_integrators(v1::INTEGRATOR_BACKWARD_EULER);
  study.add_steps(2'000'000);
  study.mutable_field()->mutable_fbm()->set_octaves(12);
  std::vector<grpc::Status> results(3);
  std::vector<std::thread> calls;
  for (grpc::Status& result : results) {
    calls.emplace_back([&] {
      grpc::ClientContext context;
      v1::RunConvergenceResponse response;
      result = stub->RunConvergence(&context, study, &response);
    });
  }
  // Wait until the handlers are at work: eddyd has used CPU for them.
  const double cpu = eddyd.CpuSeconds();
  // EXPECT, not ASSERT: returning now would destroy the joinable call
  // threads (std::terminate) and leave eddyd running.
  EXPECT_TRUE(testing::WaitFor([&] { return eddyd.CpuSeconds() > cpu + 0.2; }))
      << "the calls never started working";
  const auto [elapsed, code] = eddyd.Terminate();
  for (std::thread& t : calls) t.join();
  EXPECT_EQ(code, 0) << eddyd.log();
  EXPECT_LT(elapsed,
            std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kGrace)) +
                kExitSlack)
      << Seconds(elapsed) << " s\n"
      << eddyd.log();
  for (const grpc::Status& result : results) {
    EXPECT_FALSE(result.ok()) << "a call of seconds finished within a 0.5 s grace";
  }
}

}  // namespace
}  // namespace eddy
