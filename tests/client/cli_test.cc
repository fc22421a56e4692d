// Every eddy command in-process (RunCli) against an in-process EddyServer
// on a loopback port: exit codes, JSON that parses back into the response
// type, PNGs that decode with the expected size and are not blank, SVG plots
// with one curve per integrator, recordings that read back in order.

#include "client/cli/cli.h"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "client/cli/parse.h"
#include "client/cli/recording.h"
#include "client/render/png.h"
#include "eddy/v1/fields.pb.h"
#include "eddy/v1/sessions.pb.h"
#include "eddy/v1/studies.pb.h"
#include "google/protobuf/util/json_util.h"
#include "grpc/health/v1/health.pb.h"
#include "gtest/gtest.h"
#include "server/service/server.h"
#include "tests/client/test_files.h"

namespace eddy::cli {
namespace {

using ::eddy::testing::ReadFile;
using ::eddy::testing::TempPath;
using Clock = std::chrono::steady_clock;

struct Result {
  int code;
  std::string out, err;
};

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    service::EddyServer::Options options;
    options.listen = "127.0.0.1:0";
    options.workers = 2;
    auto started = service::EddyServer::Start(options);
    ASSERT_TRUE(started.ok()) << started.status();
    server_ = std::move(started).value().release();
    address_ = absl::StrCat("127.0.0.1:", server_->port());
  }
  static void TearDownTestSuite() {
    server_->Shutdown(absl::Seconds(1));
    delete server_;
  }

  // Runs `eddy --server <test server> --timeout 60 args...`.
  static Result Run(std::vector<std::string> args) {
    std::vector<std::string> full = {"--server", address_, "--timeout", "60"};
    full.insert(full.end(), args.begin(), args.end());
    std::ostringstream out, err;
    const int code = RunCli(full, out, err);
    return {code, out.str(), err.str()};
  }

  // A new session's id; `flags` are `session create` flags.
  static std::string CreateSession(std::vector<std::string> flags = {}) {
    flags.insert(flags.begin(), {"session", "create"});
    Result r = Run(flags);
    EXPECT_EQ(r.code, 0) << r.err;
    std::string id = r.out;
    while (!id.empty() && id.back() == '\n') id.pop_back();
    return id;
  }

  static service::EddyServer* server_;
  static std::string address_;
};

service::EddyServer* CliTest::server_ = nullptr;
std::string CliTest::address_;

template <typename M>
M ParseJson(const std::string& json) {
  M message;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &message);
  EXPECT_TRUE(status.ok()) << status << "\n" << json;
  return message;
}

// Pixel variance over all channels: a blank picture has ~0.
double Variance(const render::Image& image) {
  double sum = 0, sum2 = 0;
  for (uint8_t v : image.data()) {
    sum += v;
    sum2 += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(image.data().size());
  return sum2 / n - (sum / n) * (sum / n);
}

void ExpectPicture(const std::string& path, int width, int height, int channels,
                   double min_variance = 20) {
  absl::StatusOr<render::Image> image = render::ReadPng(path);
  ASSERT_TRUE(image.ok()) << image.status();
  EXPECT_EQ(image->width(), width) << path;
  EXPECT_EQ(image->height(), height) << path;
  EXPECT_EQ(image->channels(), channels) << path;
  EXPECT_GT(Variance(*image), min_variance) << path << " looks blank";
}

// A loopback port with nothing listening on it.
int ClosedPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address = {};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  close(fd);
  return ntohs(address.sin_port);
}

// --- health -----------------------------------------------------------------

TEST_F(CliTest, HealthIsServing) {
  Result r = Run({"health"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "SERVING\n");
  r = Run({"--json", "health"});
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(ParseJson<grpc::health::v1::HealthCheckResponse>(r.out).status(),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(CliTest, HealthOfUnknownServiceIsNotFound) {
  Result r = Run({"health", "--service", "no.such.Service"});
  EXPECT_EQ(r.code, 64 + 5) << r.err;
  EXPECT_NE(r.err.find("eddy: NOT_FOUND"), std::string::npos) << r.err;
}

// --- sessions ---------------------------------------------------------------

TEST_F(CliTest, SessionCreateWithNoFlagsPrintsOnlyTheId) {
  Result r = Run({"session", "create"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_match(r.out, std::regex("s-[0-9a-f]{12}\n"))) << r.out;
  const std::string id = r.out.substr(0, r.out.size() - 1);
  r = Run({"--json", "session", "get", id});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::Session s = ParseJson<v1::Session>(r.out);
  EXPECT_EQ(s.id(), id);
  EXPECT_EQ(s.config().field().dimension(), 3);
  EXPECT_EQ(s.config().field().terms(0).kind(), v1::FIELD_KIND_CURL_NOISE);
  EXPECT_GE(s.config().particle_count(), 1000);
  EXPECT_EQ(s.config().integrator(), v1::INTEGRATOR_RK4);
  EXPECT_EQ(Run({"session", "delete", id}).code, 0);
}

TEST_F(CliTest, SessionCreateFlagsReachTheConfig) {
  Result r = Run({"session",
                  "create",
                  "--json",
                  "--dimension",
                  "2",
                  "--field",
                  "plume",
                  "--seed",
                  "7",
                  "--octaves=3",
                  "--spectrum",
                  "kolmogorov",
                  "--sphere",
                  "0.5,0,0.3",
                  "--box=-1,-1,0.2,0.2",
                  "--influence",
                  "0.25",
                  "--particles",
                  "300",
                  "--emitter",
                  "line",
                  "--emitter-start",
                  "-1,-1",
                  "--emitter-end",
                  "1,-1",
                  "--integrator",
                  "midpoint",
                  "--dt",
                  "0.02",
                  "--domain",
                  "respawn",
                  "--domain-box",
                  "-3,-3:3,3",
                  "--lifetime",
                  "5",
                  "--precision",
                  "double",
                  "--state",
                  "paused",
                  "--snapshot-every",
                  "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::Session s = ParseJson<v1::Session>(r.out);
  const v1::SessionConfig& c = s.config();
  EXPECT_EQ(c.field().dimension(), 2);
  ASSERT_EQ(c.field().terms_size(), 2);
  const v1::CurlNoiseSpec& curl = c.field().terms(0).curl();
  EXPECT_EQ(curl.seed(), 7u);
  EXPECT_EQ(curl.fbm().octaves(), 3);
  EXPECT_EQ(curl.fbm().spectrum(), v1::SPECTRUM_POWER_LAW);
  EXPECT_NEAR(curl.fbm().exponent(), 5.0 / 6.0, 1e-12);
  ASSERT_EQ(curl.obstacles().shapes_size(), 2);
  EXPECT_EQ(curl.obstacles().shapes(0).kind(), v1::SHAPE_KIND_SPHERE);
  EXPECT_DOUBLE_EQ(curl.obstacles().shapes(0).radius(), 0.3);
  EXPECT_EQ(curl.obstacles().shapes(1).kind(), v1::SHAPE_KIND_BOX);
  EXPECT_DOUBLE_EQ(curl.obstacles().influence(), 0.25);
  EXPECT_EQ(c.field().terms(1).kind(), v1::FIELD_KIND_UNIFORM);
  EXPECT_GT(c.field().terms(1).velocity().y(), 0);
  EXPECT_EQ(c.particle_count(), 300);
  EXPECT_EQ(c.emitter().kind(), v1::EMITTER_KIND_LINE);
  EXPECT_EQ(c.integrator(), v1::INTEGRATOR_MIDPOINT);
  EXPECT_DOUBLE_EQ(c.dt(), 0.02);
  EXPECT_EQ(c.domain(), v1::DOMAIN_POLICY_RESPAWN);
  EXPECT_DOUBLE_EQ(c.domain_box().max().x(), 3);
  EXPECT_DOUBLE_EQ(c.lifetime(), 5);
  EXPECT_EQ(c.precision(), v1::PRECISION_DOUBLE);
  EXPECT_EQ(s.run_state(), v1::RUN_STATE_PAUSED);
  EXPECT_EQ(c.snapshot_every(), 2);
  EXPECT_EQ(Run({"session", "delete", s.id()}).code, 0);
}

TEST_F(CliTest, NoiseVectorFieldAndCubicFadeFlagsReachTheConfig) {
  Result r = Run({"session", "create", "--json", "--field", "noise", "--seed", "4", "--octaves",
                  "2", "--fade", "cubic", "--particles", "100", "--state", "paused"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::Session s = ParseJson<v1::Session>(r.out);
  ASSERT_EQ(s.config().field().terms_size(), 1);
  const v1::FieldTerm& t = s.config().field().terms(0);
  EXPECT_EQ(t.kind(), v1::FIELD_KIND_NOISE_VECTOR);
  EXPECT_EQ(t.curl().seed(), 4u);
  EXPECT_EQ(t.curl().fbm().octaves(), 2);
  EXPECT_EQ(t.curl().fbm().fade(), v1::NOISE_FADE_CUBIC);
  r = Run({"session", "get", s.id()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("noise vector (seed 4, 2 octaves"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("cubic fade"), std::string::npos) << r.out;
  EXPECT_EQ(Run({"session", "delete", s.id()}).code, 0);
  // "noise-vector" is the same kind; unknown fades name the choices.
  r = Run({"session", "create", "--field", "noise-vector", "--state", "paused"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Run({"session", "delete", r.out.substr(0, r.out.size() - 1)}).code, 0);
  r = Run({"session", "create", "--fade", "septic"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("expected quintic, nonic or cubic"), std::string::npos) << r.err;
}

TEST_F(CliTest, SessionLifecycle) {
  const std::string id = CreateSession({"--particles", "200", "--state", "paused"});
  Result r = Run({"session", "list"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(id), std::string::npos);
  EXPECT_NE(r.out.find("PARTICLES"), std::string::npos);
  r = Run({"--json", "session", "list"});
  ASSERT_EQ(r.code, 0);
  EXPECT_GE(ParseJson<v1::ListSessionsResponse>(r.out).sessions_size(), 1);

  r = Run({"session", "step", id, "--steps", "25", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ParseJson<v1::Session>(r.out).step(), 25);
  r = Run({"session", "get", id});
  ASSERT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("step        25"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0.25 s"), std::string::npos) << r.out;

  r = Run({"session", "update", id, "--dt", "0.005", "--rate", "120", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  v1::Session s = ParseJson<v1::Session>(r.out);
  EXPECT_DOUBLE_EQ(s.config().dt(), 0.005);
  EXPECT_DOUBLE_EQ(s.target_rate(), 120);

  r = Run({"session", "resume", id, "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ParseJson<v1::Session>(r.out).run_state(), v1::RUN_STATE_RUNNING);
  r = Run({"session", "resume", id, "--fast", "--json"});
  EXPECT_EQ(ParseJson<v1::Session>(r.out).run_state(), v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
  r = Run({"session", "pause", id});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("paused"), std::string::npos);

  r = Run({"session", "delete", id});
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.out, "deleted " + id + "\n");
  r = Run({"session", "get", id});
  EXPECT_EQ(r.code, 69);
}

// The implicit methods' sessions show their Newton failures: with one
// Newton iteration allowed, no step converges (the update from z = x is
// O(dt |u|), far above the tolerance), so 40 tracers x 5 steps fail.
TEST_F(CliTest, ImplicitSessionsShowTheirNewtonFailures) {
  for (const char* integrator : {"backward-euler", "implicit-midpoint"}) {
    const std::string id =
        CreateSession({"--particles", "40", "--state", "paused", "--integrator", integrator,
                       "--newton-max-iterations", "1"});
    ASSERT_EQ(Run({"session", "step", id, "--steps", "5"}).code, 0);
    Result r = Run({"session", "get", id});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(integrator), std::string::npos) << r.out;
    EXPECT_TRUE(std::regex_search(r.out, std::regex("\nnewton failures +200\n"))) << r.out;
    EXPECT_EQ(Run({"session", "delete", id}).code, 0);
  }
  const std::string id = CreateSession({"--particles", "40", "--state", "paused"});
  Result r = Run({"session", "get", id});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("newton failures"), std::string::npos) << "rk4 has no Newton: " << r.out;
  EXPECT_EQ(Run({"session", "delete", id}).code, 0);
}

TEST_F(CliTest, UnknownSessionExits69WithTheServerMessage) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"session", "get", "s-000000000000"},
        {"session", "step", "s-000000000000"},
        {"session", "delete", "s-000000000000"},
        {"watch", "s-000000000000", "--frames", "1"}}) {
    Result r = Run(args);
    EXPECT_EQ(r.code, 69) << args[0] << " " << args[1] << ": " << r.err;
    EXPECT_NE(r.err.find("eddy: NOT_FOUND: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("s-000000000000"), std::string::npos) << r.err;
  }
}

TEST_F(CliTest, ServerValidationErrorsMapTo64PlusCode) {
  Result r = Run({"session", "create", "--dt", "-1"});
  EXPECT_EQ(r.code, 64 + 3) << r.err;
  EXPECT_NE(r.err.find("eddy: INVALID_ARGUMENT: "), std::string::npos) << r.err;
  r = Run({"session", "create", "--integrator", "leapfrog"});
  EXPECT_EQ(r.code, 64 + 9) << r.err;
  EXPECT_NE(r.err.find("FAILED_PRECONDITION"), std::string::npos) << r.err;
}

// --- usage errors -----------------------------------------------------------

TEST_F(CliTest, BadUsageExits2WithAHelpfulMessage) {
  struct Case {
    std::vector<std::string> args;
    std::string must_mention;
  };
  const Case cases[] = {
      {{"session", "create", "--dt", "abc"}, "--dt: 'abc' is not a number"},
      {{"session", "create", "--bogus"}, "unknown flag --bogus"},
      {{"session", "create", "--integrator", "rk5"}, "expected one of euler, backward-euler"},
      {{"session", "create", "--field", "lava"}, "--field: unknown kind 'lava'"},
      {{"session", "create", "--sphere", "1,2"}, "--sphere"},
      {{"session", "get"}, "missing the SESSION id"},
      {{"session", "fly"}, "unknown subcommand 'fly'"},
      {{"session"}, "missing a subcommand"},
      {{"frobnicate"}, "unknown command 'frobnicate'"},
      {{"watch", "s-1", "--encoding", "jpeg"}, "--encoding: unknown value 'jpeg'"},
      {{"watch", "s-1", "--out", "x.txt"}, "use .ndjson, .csv, .bin, .pvd, .npz or .ply"},
      {{"watch", "s-1", "--out", "x.ply", "--frames", "2"}, "holds 1 snapshot"},
      {{"sample", "noise", "--grid", "12xq"}, "--grid"},
      {{"sample", "noise", "--kind", "worley"}, "expected perlin, fbm or nearest"},
      {{"sample", "noise", "--kind", "nearest", "--octaves", "3"}, "takes no fBm flags"},
      {{"sample", "noise", "--grid", "8x8x8", "--out", "x.png"}, "exactly two axes"},
      {{"sample", "velocity", "--bounds", "0,0"}, "--bounds"},
      {{"lic"}, "--out FILE.png is required"},
      {{"converge", "--problem", "pendulum"}, "--problem: unknown value 'pendulum'"},
      {{"converge", "--plot", "x.pdf"}, "must end in .svg or .png"},
      {{"converge", "--problem", "circle", "--octaves", "2"}, "to --problem field only"},
      {{"converge", "--problem", "oscillator", "--start", "1,0,0"}, "--start applies"},
      {{"converge", "--problem", "field", "--session", "s-1", "--field", "rotation"},
       "drop the field flags"},
      {{"render", "s-1", "--out", "x.png", "--axis", "w"}, "--axis"},
      {{"--timeout", "0", "health"}, "--timeout must be > 0"},
  };
  for (const Case& c : cases) {
    Result r = Run(c.args);
    EXPECT_EQ(r.code, 2) << c.args[0] << ": " << r.err;
    EXPECT_NE(r.err.find(c.must_mention), std::string::npos)
        << "expected '" << c.must_mention << "' in: " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // A flag error names the command's usage and points at --help.
  Result r = Run({"session", "create", "--dt", "abc"});
  EXPECT_NE(r.err.find("usage: eddy session create [flags]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("eddy session create --help"), std::string::npos) << r.err;
}

// Defect 7 (issue 9): --timeout 1e300 (or inf) overflowed `timeout * 1e6`
// microseconds and every call failed at once with DEADLINE_EXCEEDED; 1e10 s
// overflowed the clock's nanoseconds. From 1e9 s on there is no deadline.
TEST_F(CliTest, TimeoutBeyondAnyDeadlineMeansNoDeadline) {
  for (const char* timeout : {"1e300", "inf", "1e10", "5e8"}) {
    Result r = Run({"--timeout", timeout, "health"});
    EXPECT_EQ(r.code, 0) << "--timeout " << timeout << ": " << r.err;
    EXPECT_EQ(r.out, "SERVING\n") << timeout;
    r = Run({"session", "list", "--timeout", timeout});
    EXPECT_EQ(r.code, 0) << "--timeout " << timeout << ": " << r.err;
  }
  for (const char* timeout : {"nan", "-inf", "-1", "0"}) {
    Result r = Run({"--timeout", timeout, "health"});
    EXPECT_EQ(r.code, 2) << "--timeout " << timeout << ": " << r.err;
    EXPECT_NE(r.err.find("--timeout must be > 0 seconds"), std::string::npos) << r.err;
  }
}

// Defect 7 (issue 9): an empty or blank server address reached gRPC, which
// logged a core error and failed with UNKNOWN (exit 66).
TEST_F(CliTest, EmptyOrBlankServerIsAUsageError) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--server", "", "health"},
                                               {"--server=", "session", "list"},
                                               {"health", "--server", "   "},
                                               {"--server", " 127.0.0.1:1", "health"}}) {
    std::ostringstream out, err;
    EXPECT_EQ(RunCli(args, out, err), 2) << args[1] << ": " << err.str();
    EXPECT_NE(err.str().find("--server: '"), std::string::npos) << err.str();
    EXPECT_NE(err.str().find("expected HOST:PORT"), std::string::npos) << err.str();
  }
  // The same from the environment, named as such; a good $EDDY_SERVER works.
  const char* saved = std::getenv("EDDY_SERVER");
  const std::string previous = saved == nullptr ? "" : saved;
  setenv("EDDY_SERVER", " ", 1);
  std::ostringstream out, err;
  EXPECT_EQ(RunCli({"health"}, out, err), 2) << err.str();
  EXPECT_NE(err.str().find("$EDDY_SERVER: ' ' is not an address"), std::string::npos) << err.str();
  setenv("EDDY_SERVER", address_.c_str(), 1);
  std::ostringstream out2, err2;
  EXPECT_EQ(RunCli({"health"}, out2, err2), 0) << err2.str();
  if (saved == nullptr) {
    unsetenv("EDDY_SERVER");
  } else {
    setenv("EDDY_SERVER", previous.c_str(), 1);
  }
}

// An integer flag used to be read as int64 and cast to the proto field's
// type, so --octaves 4294967300 ran 4 octaves and --snapshot-every
// 4294967297 made a session with 1; negative seeds wrapped to 2^64 - 1.
TEST_F(CliTest, IntegerFlagsOutsideTheProtoTypeAreUsageErrors) {
  const std::string png = TempPath("wrapped.png");
  struct Case {
    std::vector<std::string> args;
    std::string must_mention;
  };
  const Case cases[] = {
      {{"sample", "noise", "--octaves", "4294967300", "--grid", "2x2"},
       "--octaves: 4294967300 is outside [-2147483648, 2147483647]"},
      {{"sample", "velocity", "--dimension", "4294967298", "--grid", "2x2"},
       "--dimension: 4294967298 is outside"},
      {{"lic", "--width", "4294967297", "--height", "4", "--out", png},
       "--width: 4294967297 is outside [0, 4294967295]"},
      {{"lic", "--width", "4", "--height", "4", "--noise-seed", "-1", "--out", png},
       "--noise-seed: -1 is outside [0, 18446744073709551615]"},
      {{"session", "create", "--snapshot-every", "4294967297"}, "--snapshot-every: 4294967297"},
      {{"session", "create", "--emitter-seed", "-1"}, "--emitter-seed: -1 is outside"},
      {{"converge", "--problem", "decay", "--steps", "16,32", "--newton-max-iterations",
        "4294967297"},
       "--newton-max-iterations: 4294967297 is outside"},
  };
  for (const Case& c : cases) {
    Result r = Run(c.args);
    EXPECT_EQ(r.code, 2) << c.args[0] << " " << c.args[2] << ": " << r.err;
    EXPECT_NE(r.err.find(c.must_mention), std::string::npos)
        << "expected '" << c.must_mention << "' in: " << r.err;
  }
  // A negative cap is the server's to reject, not a silent "no cap".
  const std::string id = CreateSession({"--particles", "100", "--rate", "200"});
  Result r = Run({"watch", id, "--frames", "1", "--max-particles", "-5"});
  EXPECT_EQ(r.code, 64 + 3) << r.err;
  EXPECT_NE(r.err.find("max_particles"), std::string::npos) << r.err;
  Run({"session", "delete", id});
}

TEST_F(CliTest, HelpListsCommandsAndEveryFlagWithDefaults) {
  Result r = Run({"help"});
  EXPECT_EQ(r.code, 0);
  for (const char* command :
       {"health", "session create", "watch", "sample noise", "lic", "converge", "render"}) {
    EXPECT_NE(r.out.find(command), std::string::npos) << command;
  }
  r = Run({"session", "create", "--help"});
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"--field",
                           "--dimension",
                           "--seed",
                           "--octaves",
                           "--frequency",
                           "--lacunarity",
                           "--gain",
                           "--spectrum",
                           "--time-scale",
                           "--sphere",
                           "--box",
                           "--plane",
                           "--influence",
                           "--integrator",
                           "--dt",
                           "--particles",
                           "--emitter",
                           "--dynamics",
                           "--response-time",
                           "--gravity",
                           "--domain",
                           "--lifetime",
                           "--precision",
                           "--rate",
                           "--state",
                           "--snapshot-every",
                           "--server",
                           "--json"}) {
    EXPECT_NE(r.out.find(std::string(flag) + " "), std::string::npos) << flag;
  }
  EXPECT_NE(r.out.find("(default: 4096)"), std::string::npos);
  r = Run({"help", "watch"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("EDDYREC1"), std::string::npos) << "the binary format is documented";
  EXPECT_NE(r.out.find("--frames N"), std::string::npos);
}

TEST_F(CliTest, UnreachableServerIsUnavailableQuickly) {
  const std::string address = absl::StrCat("127.0.0.1:", ClosedPort());
  const auto start = Clock::now();
  std::ostringstream out, err;
  const int code = RunCli({"--server", address, "--timeout", "5", "health"}, out, err);
  EXPECT_EQ(code, 78) << err.str();
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(5));
  EXPECT_NE(err.str().find("eddy: UNAVAILABLE: "), std::string::npos) << err.str();
  EXPECT_NE(err.str().find(address), std::string::npos) << "names the address: " << err.str();
  std::ostringstream out2, err2;
  EXPECT_EQ(RunCli({"--server", address, "--timeout", "5", "session", "list"}, out2, err2), 78);
}

// Every particle at one point (a sphere emitter of radius 0) fills one of
// the 4096 cells however the field moves them, so the density CV is
// exactly sqrt(4095) = 63.9922 (density.h) in `session get` and every
// row and JSON snapshot of `watch`.
TEST_F(CliTest, SessionGetAndWatchShowTheDensityCv) {
  const std::string id = CreateSession({"--particles", "50", "--emitter", "sphere",
                                        "--emitter-radius", "0", "--rate", "200"});
  const double expected = std::sqrt(4095.0);
  Result r = Run({"session", "get", id});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\ndensity CV +63\\.9922 \\(cells: 16\\^3\\)\n")))
      << r.out;
  r = Run({"--json", "session", "get", id});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(ParseJson<v1::Session>(r.out).density_cv(), expected, 1e-9) << r.out;

  r = Run({"watch", id, "--frames", "2", "--rate", "100"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 4u) << r.out;  // header, 2 rows, summary
  EXPECT_NE(lines[0].find("DENSITY_CV"), std::string::npos) << lines[0];
  for (int i : {1, 2}) {
    EXPECT_TRUE(std::regex_search(lines[i], std::regex(" 63\\.9922$"))) << lines[i];
  }
  r = Run({"--json", "watch", id, "--frames", "1", "--rate", "100"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(ParseJson<v1::Snapshot>(r.out).density_cv(), expected, 1e-9) << r.out;
  Run({"session", "delete", id});

  // A 2D session says its grid.
  const std::string flat = CreateSession({"--particles", "50", "--dimension", "2", "--state",
                                          "paused"});
  r = Run({"session", "get", flat});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(cells: 64^2)"), std::string::npos) << r.out;
  Run({"session", "delete", flat});
}

// --- watch ------------------------------------------------------------------

TEST_F(CliTest, WatchPrintsARowPerSnapshotAndASummary) {
  const std::string id = CreateSession({"--particles", "100", "--rate", "200"});
  Result r = Run({"watch", id, "--frames", "3", "--rate", "100"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 5u) << r.out;  // header, 3 rows, summary
  EXPECT_NE(lines[0].find("SEQUENCE"), std::string::npos);
  EXPECT_NE(lines[4].find("3 snapshots"), std::string::npos) << lines[4];
  Run({"session", "delete", id});
}

TEST_F(CliTest, WatchJsonIsOneSnapshotPerLineInOrder) {
  const std::string id = CreateSession({"--particles", "64", "--rate", "200"});
  Result r = Run({"--json", "watch", id, "--frames", "4", "--rate", "200", "--velocities"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 4u);
  uint64_t previous = 0;
  for (const std::string& line : lines) {
    const v1::Snapshot s = ParseJson<v1::Snapshot>(line);
    EXPECT_EQ(s.session_id(), id);
    EXPECT_GT(s.sequence(), previous);
    previous = s.sequence();
    EXPECT_EQ(s.particle_count(), 64u);
    EXPECT_EQ(s.positions().size(), 64u * 12);
    EXPECT_EQ(s.velocities().size(), 64u * 12);
  }
  EXPECT_NE(r.err.find("4 snapshots"), std::string::npos) << "summary on stderr with --json";
  Run({"session", "delete", id});
}

TEST_F(CliTest, WatchJoinsSnapshotsThatComeInChunks) {
  // 10,000 particles with velocities and speeds are 280 kB a snapshot:
  // five messages of at most 64 KiB each, joined into one row each.
  const std::string id = CreateSession({"--particles", "10000", "--rate", "100"});
  Result r = Run({"--json", "watch", id, "--frames", "3", "--rate", "100", "--velocities",
                  "--speed", "--max-message-bytes", "65536"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 3u);
  uint64_t previous = 0;
  for (const std::string& line : lines) {
    const v1::Snapshot s = ParseJson<v1::Snapshot>(line);
    EXPECT_GT(s.sequence(), previous);
    previous = s.sequence();
    EXPECT_EQ(s.particle_count(), 10000u);
    EXPECT_EQ(s.first_particle(), 0u);
    EXPECT_TRUE(s.last_chunk());
    EXPECT_EQ(s.positions().size(), 10000u * 12);
    EXPECT_EQ(s.velocities().size(), 10000u * 12);
    EXPECT_EQ(s.speed().size(), 10000u * 4);
  }
  r = Run({"watch", id, "--frames", "1", "--max-message-bytes", "1000"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("max_message_bytes"), std::string::npos) << r.err;
  Run({"session", "delete", id});
}

TEST_F(CliTest, WatchRecordsEveryFormatAndItReadsBackInOrder) {
  const std::string id = CreateSession({"--particles", "500", "--rate", "300"});
  struct Case {
    std::string file;
    std::vector<std::string> extra;
    uint32_t particles;
  };
  const Case cases[] = {
      {"stream.ndjson", {}, 500},
      {"stream.csv", {"--velocities", "--speed"}, 500},
      {"stream.bin", {"--encoding", "quantized16", "--velocities", "--speed"}, 500},
      {"strided.bin", {"--stride", "10"}, 50},
      {"capped.csv", {"--max-particles", "20"}, 20},
  };
  for (const Case& c : cases) {
    const std::string path = TempPath(c.file);
    std::vector<std::string> args = {"watch", id, "--frames", "5", "--rate", "300", "--out", path};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    Result r = Run(args);
    ASSERT_EQ(r.code, 0) << c.file << ": " << r.err;
    EXPECT_NE(r.out.find("recorded to " + path), std::string::npos) << r.out;
    absl::StatusOr<std::vector<RecordedSnapshot>> recording = ReadRecording(path);
    ASSERT_TRUE(recording.ok()) << recording.status();
    ASSERT_EQ(recording->size(), 5u) << c.file;
    for (size_t i = 0; i < recording->size(); ++i) {
      const RecordedSnapshot& s = (*recording)[i];
      if (i > 0) {
        EXPECT_GT(s.sequence, (*recording)[i - 1].sequence) << c.file;
        EXPECT_GE(s.step, (*recording)[i - 1].step) << c.file;
      }
      EXPECT_LE(s.particle_count, c.particles) << c.file;
      EXPECT_GE(s.particle_count, c.particles * 9 / 10) << c.file;
      ASSERT_EQ(s.positions.size(), 3u * s.particle_count);
      for (float p : s.positions) {
        ASSERT_TRUE(std::isfinite(p));
        ASSERT_LE(std::abs(p), 2.0f + 1e-3f) << c.file << " position outside the domain box";
      }
    }
  }
  Run({"session", "delete", id});
}

TEST_F(CliTest, WatchStopsOnSigintAndExitsZeroWithASummary) {
  const std::string id = CreateSession({"--particles", "50", "--rate", "100"});
  const std::string path = TempPath("interrupted.ndjson");
  // Interrupt once the recording holds two snapshots (two NDJSON lines;
  // a fixed sleep raced a loaded machine), or after 20 s. Lines appear only
  // while watch runs, so its SIGINT handler is in place.
  std::remove(path.c_str());
  std::thread interrupter([&path] {
    const auto deadline = Clock::now() + std::chrono::seconds(20);
    while (Clock::now() < deadline) {
      const std::string text = ReadFile(path);
      if (std::count(text.begin(), text.end(), '\n') >= 2) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    kill(getpid(), SIGINT);
  });
  const auto start = Clock::now();
  Result r = Run({"watch", id, "--rate", "50", "--out", path});
  interrupter.join();
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(25));
  EXPECT_NE(r.out.find("(interrupted)"), std::string::npos) << r.out;
  absl::StatusOr<std::vector<RecordedSnapshot>> recording = ReadRecording(path);
  ASSERT_TRUE(recording.ok()) << recording.status();
  EXPECT_GE(recording->size(), 2u);
  Run({"session", "delete", id});
}

TEST_F(CliTest, WatchEndsWithNotFoundWhenTheSessionIsDeleted) {
  const std::string id = CreateSession({"--particles", "50", "--rate", "100"});
  std::thread deleter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    std::ostringstream out, err;
    RunCli({"--server", address_, "session", "delete", id}, out, err);
  });
  Result r = Run({"watch", id, "--frames", "100000", "--rate", "20"});
  deleter.join();
  EXPECT_EQ(r.code, 69) << r.err;
  EXPECT_NE(r.out.find("snapshots in"), std::string::npos) << "summary first: " << r.out;
}

// --- sample -----------------------------------------------------------------

TEST_F(CliTest, SampleNoisePngIsTheGridSizeAndNotBlank) {
  const std::string gray = TempPath("noise.png");
  Result r = Run({"sample", "noise", "--dimension", "2", "--grid", "96x64", "--bounds", "0,0:6,4",
                  "--out", gray});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("6144 Perlin samples"), std::string::npos) << r.out;
  ExpectPicture(gray, 96, 64, 1);
  const std::string color = TempPath("fbm.png");
  r = Run({"sample", "noise", "--octaves", "5", "--grid", "80x60", "--colormap", "viridis", "--out",
           color});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectPicture(color, 80, 60, 3);
  // An x-z slice of 3D noise.
  const std::string slice = TempPath("slice.png");
  r = Run({"sample", "noise", "--grid", "40x1x30", "--bounds", "0,0,0:4,0,3", "--out", slice});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectPicture(slice, 40, 30, 1);
  // The lecture's first panel: nearest-neighbour linear gradients.
  const std::string nearest = TempPath("nearest.png");
  r = Run({"sample", "noise", "--kind", "nearest", "--dimension", "2", "--grid", "64x64",
           "--bounds", "0,0:4,4", "--out", nearest});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("4096 nearest-gradient samples"), std::string::npos) << r.out;
  ExpectPicture(nearest, 64, 64, 1);
  // The server's values, not only the label: on y = 0.3 across [0.2, 1.7]
  // (the README's example) the nearest-gradient line differs from Perlin's.
  r = Run({"sample", "noise", "--kind", "nearest", "--dimension", "2", "--grid", "4x1",
           "--bounds", "0.2,0.3:1.7,0.3"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("min -0.3000, mean -0.1250, max 0.1000"), std::string::npos) << r.out;
  r = Run({"sample", "noise", "--dimension", "2", "--grid", "4x1", "--bounds",
           "0.2,0.3:1.7,0.3"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.find("min -0.3000, mean -0.1250, max 0.1000"), std::string::npos) << r.out;
}

// --range sets the PNG's colour scale; the summary used to print the range
// as the sampled "min" and "max".
TEST_F(CliTest, SampleNoiseRangeScalesThePngNotTheSummary) {
  const std::string full = TempPath("noise_full.png"), ranged = TempPath("noise_ranged.png");
  Result a = Run({"sample", "noise", "--dimension", "2", "--grid", "32x24", "--out", full});
  Result b = Run({"sample", "noise", "--dimension", "2", "--grid", "32x24", "--range", "-4,4",
                  "--out", ranged});
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  const std::string summary = a.out.substr(0, a.out.find('\n'));
  EXPECT_EQ(b.out.substr(0, b.out.find('\n')), summary);
  EXPECT_EQ(summary.find("4.0000"), std::string::npos) << summary;
  // Noise in [-1, 1] on a [-4, 4] scale stays near mid-gray.
  absl::StatusOr<render::Image> image = render::ReadPng(ranged);
  ASSERT_TRUE(image.ok()) << image.status();
  for (uint8_t v : image->data()) {
    EXPECT_GT(v, 85);
    EXPECT_LT(v, 170);
  }
  ExpectPicture(full, 32, 24, 1);
}

TEST_F(CliTest, SampleNoiseJsonAndCsv) {
  Result r = Run({"--json", "sample", "noise", "--grid", "4x3", "--gradient"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::SampleNoiseResponse response = ParseJson<v1::SampleNoiseResponse>(r.out);
  EXPECT_EQ(response.count(), 12u);
  EXPECT_EQ(response.gradients_size(), 36);
  const std::string csv = TempPath("noise.csv");
  r = Run({"sample", "noise", "--dimension", "2", "--grid", "4x3", "--out", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(ReadFile(csv), '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 13u);
  EXPECT_EQ(lines[0], "x,y,value");
  EXPECT_EQ(lines[1].substr(0, 4), "0,0,");
  // Seed 0, 3D, at the lattice point (0, 0, 0): Perlin noise is 0 there.
  EXPECT_DOUBLE_EQ(response.values(0), 0.0);
}

TEST_F(CliTest, SampleNoiseAtPointsFromAFile) {
  const std::string points = TempPath("points.txt");
  std::ofstream(points) << "3.14 42 7\n0.5,0.5,0.5\n";
  Result r = Run({"sample", "noise", "--points", points});
  ASSERT_EQ(r.code, 0) << r.err;
  // Perlin's reference implementation: noise(3.14, 42, 7) = 0.136919958784.
  EXPECT_NE(r.out.find("0.136920"), std::string::npos) << r.out;
  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  EXPECT_EQ(lines.size(), 3u);
  std::ofstream(points) << "1 2\n";
  r = Run({"sample", "noise", "--points", points});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("multiple of the dimension 3"), std::string::npos) << r.err;
}

TEST_F(CliTest, SampleVelocityPngCsvAndJson) {
  const std::string png = TempPath("velocity.png");
  Result r = Run({"sample", "velocity", "--dimension", "2", "--frequency", "0.5", "--grid",
                  "128x96", "--arrows", "--out", png});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectPicture(png, 128, 96, 3);
  const std::string csv = TempPath("velocity.csv");
  r = Run({"sample", "velocity", "--field", "rotation", "--dimension", "2", "--grid", "3x3",
           "--divergence", "--out", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> lines = absl::StrSplit(ReadFile(csv), '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 10u);
  EXPECT_EQ(lines[0], "x,y,vx,vy,divergence");
  // Rotation at rate 1 about the origin: v(-2, -2) = (2, -2).
  EXPECT_EQ(lines[1], "-2,-2,2,-2,0") << lines[1];
  r = Run({"--json", "sample", "velocity", "--grid", "2x2x2", "--jacobian", "--divergence"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::SampleVelocityResponse v = ParseJson<v1::SampleVelocityResponse>(r.out);
  EXPECT_EQ(v.count(), 8u);
  EXPECT_EQ(v.jacobians_size(), 72);
  for (double d : v.divergence()) EXPECT_LT(std::abs(d), 1e-9) << "curl noise is divergence-free";
}

// --- lic --------------------------------------------------------------------

TEST_F(CliTest, LicPngGrayAndColouredBySpeed) {
  const std::string gray = TempPath("lic.png");
  Result r = Run({"lic", "--dimension", "2", "--frequency", "0.5", "--width", "72", "--height",
                  "48", "--length", "6", "--out", gray});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + gray + " (72x48"), std::string::npos) << r.out;
  ExpectPicture(gray, 72, 48, 1);
  const std::string color = TempPath("lic_speed.png");
  r = Run({"--json", "lic", "--width", "40", "--height", "40", "--length", "5", "--color-by-speed",
           "--slice-origin", "0,0,0.3", "--out", color});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::RenderLicResponse summary = ParseJson<v1::RenderLicResponse>(r.out);
  EXPECT_EQ(summary.width(), 40u);
  EXPECT_GT(summary.max_speed(), 0);
  ExpectPicture(color, 40, 40, 3);
}

// --- converge ---------------------------------------------------------------

TEST_F(CliTest, ConvergePrintsTheTableAndObservedOrders) {
  Result r = Run({"converge", "--problem", "circle", "--integrators", "euler,midpoint,rk4",
                  "--steps", "32,64,128"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* header : {"INTEGRATOR", "STEPS", "H(s)", "F EVALS", "FINAL ERROR", "DRIFT",
                             "AREA FACTOR", "UNSTABLE", "REGIME", "OBSERVED", "95% CI", "R2",
                             "NOMINAL"}) {
    EXPECT_NE(r.out.find(header), std::string::npos) << header;
  }
  // The rk4 summary row: observed ~4, its interval, r², nominal 4, 3 rows.
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex("\nrk4 +(3\\.9|4)[0-9.]* +\\[[0-9.]+, [0-9.]+\\] +(0\\.99|1\\.0)[0-9]* +4 +3")))
      << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\nrk4 +128 .* asymptotic\n"))) << r.out;
  // A geometric sweep: 16 to 16384 in 11 counts reaches RK4's round-off floor.
  r = Run({"converge", "--problem", "circle", "--integrators", "rk4", "--steps-min", "16",
           "--steps-max", "16384", "--steps-count", "11"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("\nrk4 +16384 .* round-off\n"))) << r.out;
  EXPECT_NE(r.out.find("round-off row(s) dropped"), std::string::npos) << r.out;
  // Self-convergence: the header says so, and JSON carries the reference.
  r = Run({"converge", "--problem", "oscillator", "--integrators", "midpoint", "--steps",
           "64,128,256", "--reference", "self"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("self-convergence"), std::string::npos) << r.out;
  r = Run({"--json", "converge", "--problem", "oscillator", "--integrators", "midpoint",
           "--steps", "64,128", "--reference", "self"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ParseJson<v1::RunConvergenceResponse>(r.out).reference(), v1::REFERENCE_SELF);
  r = Run({"converge", "--reference", "nearby"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected exact, fine-rk4 or self"), std::string::npos) << r.err;
  r = Run({"converge", "--problem", "circle", "--reference", "fine-rk4"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("does not apply to the circle problem"), std::string::npos) << r.err;
  // The sweep's rules are the server's, naming the request's fields.
  r = Run({"converge", "--steps-min", "16", "--steps-max", "64"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("steps_count"), std::string::npos) << r.err;
  r = Run({"converge", "--steps", "8,16", "--steps-min", "16", "--steps-max", "64",
           "--steps-count", "3"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("use one"), std::string::npos) << r.err;
  r = Run({"--json", "converge", "--problem", "oscillator", "--steps", "16,32"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::RunConvergenceResponse response = ParseJson<v1::RunConvergenceResponse>(r.out);
  EXPECT_EQ(response.problem(), v1::STUDY_PROBLEM_OSCILLATOR);
  // Every integrator applies to the oscillator (second-order ones in split
  // form, first-order ones in system form): one summary each.
  EXPECT_EQ(response.summaries_size(), v1::Integrator_descriptor()->value_count() - 1);
  for (const v1::IntegratorSummary& s : response.summaries()) {
    EXPECT_FALSE(s.skipped()) << v1::Integrator_Name(s.integrator());
  }
}

// Any field (--field, --dimension, the curl and analytic flags) and a live
// session's field (--session), for the field problem.
TEST_F(CliTest, ConvergeStudiesAnyFieldAndALiveSessionsField) {
  Result r = Run({"--json", "converge", "--problem", "field", "--field", "rotation",
                  "--dimension", "2", "--angular-rate", "1.5", "--start", "1,0,0", "--duration",
                  "2", "--steps", "32,64,128", "--integrators", "midpoint,rk4"});
  ASSERT_EQ(r.code, 0) << r.err;
  v1::RunConvergenceResponse response = ParseJson<v1::RunConvergenceResponse>(r.out);
  EXPECT_EQ(response.field_spec().dimension(), 2);
  ASSERT_EQ(response.field_spec().terms_size(), 1);
  EXPECT_EQ(response.field_spec().terms(0).rate(), 1.5);
  ASSERT_EQ(response.summaries_size(), 2);
  EXPECT_NEAR(response.summaries(1).observed_order(), 4, 0.1);
  r = Run({"converge", "--problem", "field", "--field", "rotation", "--dimension", "2",
           "--start", "1,0,0", "--steps", "16,32", "--integrators", "rk4"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("particle in 2D rotation 1 rad/s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("from (1, 0, 0)"), std::string::npos) << r.out;

  r = Run({"--json", "session", "create", "--dimension", "2", "--octaves", "2", "--state",
           "paused", "--domain-box", "0,0,0:2,4,0"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::Session session = ParseJson<v1::Session>(r.out);
  ASSERT_EQ(Run({"session", "step", session.id(), "--steps", "5"}).code, 0);
  r = Run({"converge", "--problem", "field", "--session", session.id(), "--steps", "16,32",
           "--integrators", "rk4"});
  ASSERT_EQ(r.code, 0) << r.err;
  // The session's field, from its domain box's centre, at its time.
  EXPECT_NE(r.out.find("particle in 2D curl noise (seed 0, 2 octaves"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("from (1, 2, 0) at t = 0.05 s (session " + session.id() + ")"),
            std::string::npos)
      << r.out;
  r = Run({"converge", "--problem", "field", "--session", "s-000000000000"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
}

TEST_F(CliTest, ConvergeDrawsWorkPrecisionCurvesAndShowsTheGeometryColumns) {
  const std::string svg = TempPath("work.svg");
  Result r = Run({"converge", "--problem", "oscillator", "--laps", "1.25", "--steps",
                  "32,64,128", "--integrators", "euler,rk4,leapfrog", "--plot-work", svg,
                  "--work-axis", "evaluations"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* header : {"NS/STEP", "E-T CORR", "RETURN"}) {
    EXPECT_NE(r.out.find(header), std::string::npos) << header;
  }
  EXPECT_NE(r.out.find("wrote " + svg), std::string::npos) << r.out;
  const std::string text = ReadFile(svg);
  EXPECT_NE(text.find("work-precision"), std::string::npos);
  EXPECT_NE(text.find("log10 evaluations of f"), std::string::npos);
  for (const char* name : {"euler (", "rk4 (", "leapfrog ("}) {
    EXPECT_NE(text.find(std::string("<polyline data-series=\"") + name), std::string::npos) << name;
  }
  EXPECT_EQ(text.find("class=\"reference\""), std::string::npos) << "no slope references";
  // JSON carries the new row fields.
  r = Run({"--json", "converge", "--problem", "oscillator", "--laps", "1.25", "--steps", "32,64",
           "--integrators", "leapfrog"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::RunConvergenceResponse study = ParseJson<v1::RunConvergenceResponse>(r.out);
  ASSERT_EQ(study.rows_size(), 2);
  EXPECT_GT(study.rows(0).ns_per_step(), 0);
  EXPECT_TRUE(study.rows(0).has_energy_time_correlation());
  EXPECT_LT(study.rows(0).return_error(), 1e-13);  // leapfrog is reversible
  r = Run({"converge", "--plot-work", TempPath("work.gif")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--plot-work"), std::string::npos) << r.err;
  r = Run({"converge", "--work-axis", "joules"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("seconds or evaluations"), std::string::npos) << r.err;
}

TEST_F(CliTest, ConvergeSvgPlotHasOneCurvePerIntegrator) {
  const std::string svg = TempPath("converge.svg");
  const std::vector<std::string> names = {
      "euler",    "backward-euler",   "midpoint", "rk4", "symplectic-euler",
      "leapfrog", "implicit-midpoint"};
  Result r = Run({"converge", "--problem", "oscillator", "--laps", "1.25", "--steps",
                  "16,32,64,128,256", "--integrators",
                  "euler,backward-euler,midpoint,rk4,symplectic-euler,leapfrog,implicit-midpoint",
                  "--plot", svg});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string text = ReadFile(svg);
  ASSERT_EQ(text.rfind("<svg", 0), 0u);
  size_t polylines = 0;
  for (size_t at = text.find("<polyline"); at != std::string::npos;
       at = text.find("<polyline", at + 1)) {
    ++polylines;
  }
  EXPECT_EQ(polylines, names.size());
  for (const std::string& name : names) {
    EXPECT_NE(text.find("<polyline data-series=\"" + name + " ("), std::string::npos) << name;
  }
  size_t references = 0;
  for (size_t at = text.find("<line class=\"reference\""); at != std::string::npos;
       at = text.find("<line class=\"reference\"", at + 1)) {
    ++references;
  }
  EXPECT_EQ(references, 3u) << "dashed slopes 1, 2 and 4";
  // The rows the fit left out are the hollow points.
  r = Run({"--json", "converge", "--problem", "oscillator", "--laps", "1.25", "--steps",
           "16,32,64,128,256", "--integrators",
           "euler,backward-euler,midpoint,rk4,symplectic-euler,leapfrog,implicit-midpoint"});
  ASSERT_EQ(r.code, 0) << r.err;
  size_t dropped = 0;
  const v1::RunConvergenceResponse study = ParseJson<v1::RunConvergenceResponse>(r.out);
  for (const v1::StudyRow& row : study.rows()) {
    dropped += row.regime() != v1::REGIME_ASYMPTOTIC;
  }
  size_t hollow = 0;
  for (size_t at = text.find("data-hollow=\"1\""); at != std::string::npos;
       at = text.find("data-hollow=\"1\"", at + 1)) {
    ++hollow;
  }
  EXPECT_GT(dropped, 0u) << "euler's 16 steps a lap are pre-asymptotic";
  EXPECT_EQ(hollow, dropped);
  const std::string png = TempPath("converge.png");
  r = Run({"converge", "--problem", "decay", "--steps", "16,32,64", "--plot", png});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectPicture(png, 960, 560, 3);
}

// The panels of a PlotGrid SVG, split at each "<g data-panel=".
std::vector<std::string> SvgPanels(const std::string& svg) {
  std::vector<std::string> panels;
  for (size_t at = svg.find("<g data-panel="); at != std::string::npos;) {
    const size_t next = svg.find("<g data-panel=", at + 1);
    panels.push_back(svg.substr(at, next == std::string::npos ? std::string::npos : next - at));
    at = next;
  }
  return panels;
}

// The pixel points of the polyline named `series` in `svg`.
std::vector<std::pair<double, double>> Polyline(const std::string& svg,
                                                const std::string& series) {
  std::smatch m;
  std::vector<std::pair<double, double>> points;
  if (!std::regex_search(svg, m, std::regex("data-series=\"" + series + "\"[^>]*points=\"([^\"]*)\""))) {
    return points;
  }
  for (absl::string_view p : absl::StrSplit(std::string(m[1]), ' ', absl::SkipEmpty())) {
    const std::vector<std::string> xy = absl::StrSplit(p, ',');
    points.emplace_back(std::stod(xy[0]), std::stod(xy[1]));
  }
  return points;
}

TEST_F(CliTest, ConvergePlotPathsDrawsEachRowsStatesInItsOwnPanel) {
  const std::string svg = TempPath("paths.svg");
  Result r = Run({"--json", "converge", "--problem", "circle", "--integrators",
                  "euler,symplectic-euler", "--steps", "16,32", "--plot-paths", svg});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::RunConvergenceResponse study = ParseJson<v1::RunConvergenceResponse>(r.out);
  ASSERT_EQ(study.rows_size(), 4);
  const std::string text = ReadFile(svg);
  const std::vector<std::string> panels = SvgPanels(text);
  ASSERT_EQ(panels.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const v1::StudyRow& row = study.rows(i);
    const std::string& panel = panels[i];
    const std::string name = IntegratorName(row.integrator());
    EXPECT_NE(panel.find(absl::StrFormat("%s, %d steps/lap", name, row.steps())),
              std::string::npos) << panel.substr(0, 600);
    EXPECT_NE(panel.find(absl::StrFormat("area factor %.4f", row.area_factor())),
              std::string::npos) << i;
    ASSERT_EQ(row.path_size(), 2 * (row.steps() + 1)) << "(x, y) of y_0..y_N";
    const auto path = Polyline(panel, name);
    const auto orbit = Polyline(panel, "exact orbit");
    ASSERT_EQ(path.size(), static_cast<size_t>(row.steps() + 1)) << i;
    ASSERT_EQ(orbit.size(), 129u) << "the dashed unit circle";
    EXPECT_NE(panel.find("class=\"guide\""), std::string::npos);
    // The orbit's centre and radius in pixels place every state: the
    // pixel distance of y_k from the centre is |y_k| unit radii (equal
    // aspect), so Euler's last state lies outside the orbit by its growth.
    const double cx = (orbit[0].first + orbit[64].first) / 2;
    const double cy = orbit[32].second + (orbit[96].second - orbit[32].second) / 2;
    const double radius = (orbit[0].first - orbit[64].first) / 2;
    EXPECT_NEAR(orbit[96].second - orbit[32].second, 2 * radius, 1e-3 * radius) << "equal aspect";
    for (size_t k = 0; k < path.size(); ++k) {
      const double x = row.path(2 * k), y = row.path(2 * k + 1);
      EXPECT_NEAR(path[k].first, cx + x * radius, 1e-3 * radius) << i << " state " << k;
      EXPECT_NEAR(path[k].second, cy - y * radius, 1e-3 * radius) << i << " state " << k;
    }
  }
  // Forward Euler spirals out (area factor 1 + h^2), symplectic Euler keeps
  // its area factor at 1.
  EXPECT_GT(study.rows(0).area_factor(), 1.1);
  EXPECT_NEAR(study.rows(2).area_factor(), 1.0, 1e-12);
  // A PNG of 2 x 2 panels under the title band.
  const std::string png = TempPath("paths.png");
  r = Run({"converge", "--problem", "oscillator", "--integrators", "midpoint,leapfrog", "--steps",
           "16,32", "--plot-paths", png, "--panel-size", "200"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + png), std::string::npos) << r.out;
  ExpectPicture(png, 400, 40 + 400, 3);
  // The field problem's x-y projection and decay's y against t need no orbit.
  r = Run({"converge", "--problem", "field", "--dimension", "2", "--integrators", "rk4",
           "--steps", "16", "--plot-paths", svg});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadFile(svg).find("class=\"guide\""), std::string::npos);
  r = Run({"converge", "--problem", "decay", "--integrators", "euler", "--steps", "64",
           "--plot-paths", svg});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Polyline(ReadFile(svg), "euler").size(), 65u);
  // Bad input is a usage error.
  EXPECT_EQ(Run({"converge", "--plot-paths", TempPath("paths.txt")}).code, 2);
  EXPECT_EQ(Run({"converge", "--plot-paths", png, "--panel-size", "10"}).code, 2);
}

TEST_F(CliTest, ConvergeFieldProblemUsesCurlFlags) {
  Result r = Run({"--json", "converge", "--problem", "field", "--integrators", "midpoint,rk4",
                  "--steps", "16,32", "--seed", "3", "--octaves", "2", "--duration", "0.5",
                  "--start", "0.1,0.2,0.3"});
  ASSERT_EQ(r.code, 0) << r.err;
  const v1::RunConvergenceResponse response = ParseJson<v1::RunConvergenceResponse>(r.out);
  EXPECT_EQ(response.rows_size(), 4);
  EXPECT_GT(response.reference_steps(), 0);
}

// --- gallery ----------------------------------------------------------------

// A shell line of the gallery's index as words: "eddy" and its arguments,
// unquoted ('...' and "..."); `capture` gets NAME of NAME=$(eddy ...).
std::vector<std::string> ShellWords(std::string line, std::string* capture) {
  capture->clear();
  if (const size_t eq = line.find("=$("); eq != std::string::npos && line.back() == ')') {
    *capture = line.substr(0, eq);
    line = line.substr(eq + 3, line.size() - eq - 4);
  }
  std::vector<std::string> words;
  std::string word;
  char quote = 0;
  bool in_word = false;
  for (char c : line) {
    if (quote != 0) {
      if (c == quote) {
        quote = 0;
      } else {
        word += c;
      }
    } else if (c == '\'' || c == '"') {
      quote = c;
      in_word = true;
    } else if (c == ' ') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

std::string HtmlUnescape(std::string text) {
  return absl::StrReplaceAll(
      text, {{"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&#39;", "'"},
             {"&amp;", "&"}});
}

// The gallery at --size 64 against the test server: every picture the index
// shows is a PNG of its expected size that is not blank, every line under a
// picture is an eddy command line, and the lines that write a picture (all
// but the sessions' ones, which depend on timing) write the same bytes again
// when run on their own.
TEST_F(CliTest, GalleryMakesEveryPictureAndItsCommandsMakeThemAgain) {
  const std::string dir = TempPath("gallery");
  const auto start = Clock::now();
  Result r = Run({"gallery", "--out", dir, "--size", "64"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("5 figures"), std::string::npos) << r.out;
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_LT(seconds, 60) << "the reduced gallery takes seconds";
  const std::string html = ReadFile(dir + "/index.html");
  const std::regex panel(
      "<img src=\"([^\"]+)\"[^>]*>\\s*<figcaption>[^<]*</figcaption>\\s*"
      "<pre class=\"command\">([^<]*)</pre>");
  int pictures = 0, remade = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), panel);
       it != std::sregex_iterator(); ++it) {
    ++pictures;
    const std::string file = (*it)[1];
    SCOPED_TRACE(file);
    absl::StatusOr<render::Image> image = render::ReadPng(dir + "/" + file);
    ASSERT_TRUE(image.ok()) << image.status();
    // Square pictures at --size; the trajectory grids of 160-pixel panels
    // (4 rows: 2 x 2; 2 rows: 2 x 1) under a 40-pixel title; plots 480 x 280.
    int width = 64, height = 64;
    if (file == "circle-1-lap.png") width = 320, height = 40 + 320;
    if (file == "circle-10-laps.png") width = 320, height = 40 + 160;
    if (file == "curl-rms-per-band.png" || file == "density-cv.png") width = 480, height = 280;
    EXPECT_EQ(image->width(), width);
    EXPECT_EQ(image->height(), height);
    EXPECT_GT(Variance(*image), 50) << "blank";
    for (absl::string_view text : absl::StrSplit(HtmlUnescape((*it)[2]), '\n', absl::SkipEmpty())) {
      std::string capture;
      std::vector<std::string> words = ShellWords(std::string(text), &capture);
      ASSERT_FALSE(words.empty());
      ASSERT_EQ(words[0], "eddy") << text;
      words.erase(words.begin());
      const bool uses_session =
          !capture.empty() || std::any_of(words.begin(), words.end(),
                                          [](const std::string& w) { return w[0] == '$'; });
      const auto out = std::find(words.begin(), words.end(), file);
      if (uses_session || out == words.end()) {
        // Its flags parse: --help after them still names the command.
        std::vector<std::string> help = words;
        help.push_back("--help");
        Result h = Run(help);
        EXPECT_EQ(h.code, 0) << text << "\n" << h.err;
        EXPECT_EQ(h.out.rfind("usage: eddy " + words[0], 0), 0u) << text;
        continue;
      }
      *out = TempPath("again-" + file);
      Result again = Run(words);
      ASSERT_EQ(again.code, 0) << text << "\n" << again.err;
      EXPECT_EQ(ReadFile(*out), ReadFile(dir + "/" + file)) << text;
      ++remade;
    }
  }
  EXPECT_EQ(pictures, 2 + 8 + 13 + 2 + 3) << "figures 1 to 5";
  EXPECT_GE(remade, 2 + 8 + 12 + 2);
}

TEST_F(CliTest, GalleryNeedsAnOutDirAndAServer) {
  Result r = Run({"gallery"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--out DIR is required"), std::string::npos) << r.err;
  EXPECT_EQ(Run({"gallery", "--out", TempPath("g"), "--size", "8"}).code, 2);
  std::ostringstream out, err;
  const int code = RunCli({"--server", absl::StrCat("127.0.0.1:", ClosedPort()), "--timeout", "5",
                           "gallery", "--out", TempPath("gallery-down")},
                          out, err);
  EXPECT_EQ(code, 64 + static_cast<int>(grpc::StatusCode::UNAVAILABLE)) << err.str();
  EXPECT_NE(err.str().find("UNAVAILABLE"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("eddy converge"), std::string::npos) << "names the line that failed";
}

// --- render -----------------------------------------------------------------

TEST_F(CliTest, RenderAccumulatesTrailsIntoAPicture) {
  const std::string id2 = CreateSession(
      {"--dimension", "2", "--particles", "400", "--rate", "300", "--emitter", "sphere"});
  const std::string flat = TempPath("trails2d.png");
  Result r =
      Run({"render", id2, "--frames", "12", "--rate", "300", "--width", "200", "--out", flat});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("12 frames of 400 particles"), std::string::npos) << r.out;
  ExpectPicture(flat, 200, 200, 3, 5);

  const std::string id3 = CreateSession({"--particles", "300", "--rate", "300"});
  const std::string oblique = TempPath("trails3d.png");
  r = Run({"render", id3, "--frames", "8", "--rate", "300", "--width", "160", "--height", "120",
           "--axis", "oblique", "--color-by", "density", "--out", oblique});
  ASSERT_EQ(r.code, 0) << r.err;
  ExpectPicture(oblique, 160, 120, 3, 5);
  Run({"session", "delete", id2});
  Run({"session", "delete", id3});
}

}  // namespace
}  // namespace eddy::cli
