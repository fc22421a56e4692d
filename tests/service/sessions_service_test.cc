// Sessions over a real loopback channel against an in-process EddyServer:
// happy paths checked against the core, bad inputs, streaming (latest wins,
// stalled viewers, cancellation, deletion, shutdown), many sessions and
// viewers, limits and determinism.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/common/snapshot_assembler.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/convert_sessions.h"
#include "server/service/server.h"
#include "server/service/session.h"
#include "server/sim/simulation.h"
#include "tests/support/wait_for.h"

namespace eddy::service {
namespace {

using Clock = std::chrono::steady_clock;
using eddy::testing::WaitFor;

class TestServer {
 public:
  explicit TestServer(int workers = 2, ServerLimits limits = ServerLimits(),
                      std::string replica = "") {
    EddyServer::Options options;
    options.listen = "127.0.0.1:0";
    options.workers = workers;
    options.limits = limits;
    options.replica = replica;
    auto started = EddyServer::Start(options);
    EXPECT_TRUE(started.ok()) << started.status();
    server_ = std::move(started).value();
    channel_ = grpc::CreateChannel(absl::StrCat("127.0.0.1:", server_->port()),
                                   grpc::InsecureChannelCredentials());
    stub_ = v1::Sessions::NewStub(channel_);
  }

  v1::Sessions::Stub& stub() { return *stub_; }
  EddyServer& server() { return *server_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }

  // A fresh stub on its own channel (a separate HTTP/2 connection), so one
  // stalled stream's flow control cannot affect another viewer.
  std::unique_ptr<v1::Sessions::Stub> NewConnection() {
    grpc::ChannelArguments args;
    args.SetInt("grpc.use_local_subchannel_pool", 1);
    args.SetString("test-connection", absl::StrCat(next_connection_++));
    return v1::Sessions::NewStub(grpc::CreateCustomChannel(
        absl::StrCat("127.0.0.1:", server_->port()), grpc::InsecureChannelCredentials(), args));
  }

 private:
  std::unique_ptr<EddyServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Sessions::Stub> stub_;
  int next_connection_ = 0;
};

std::unique_ptr<grpc::ClientContext> Context(double seconds = 20) {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() +
                  std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
  return c;
}

v1::SessionConfig PausedConfig(int64_t particles) {
  v1::SessionConfig c;
  c.set_particle_count(particles);
  c.set_run_state(v1::RUN_STATE_PAUSED);
  return c;
}

// Tracers in a uniform wind, forward Euler: a step costs next to nothing,
// so a snapshot (12 bytes per particle) is the session's main work.
v1::SessionConfig WindConfig(int64_t particles) {
  v1::SessionConfig c = PausedConfig(particles);
  c.set_integrator(v1::INTEGRATOR_EULER);
  v1::FieldTerm* term = c.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_UNIFORM);
  term->mutable_velocity()->set_x(0.1);
  return c;
}

v1::Session Create(TestServer& t, const v1::SessionConfig& config) {
  v1::CreateSessionRequest req;
  *req.mutable_config() = config;
  v1::Session s;
  const grpc::Status st = t.stub().CreateSession(Context().get(), req, &s);
  EXPECT_TRUE(st.ok()) << st.error_message();
  return s;
}

grpc::Status Step(TestServer& t, const std::string& id, int64_t steps, v1::Session* out) {
  v1::StepSessionRequest req;
  req.set_id(id);
  req.set_steps(steps);
  return t.stub().StepSession(Context().get(), req, out);
}

v1::Session Get(TestServer& t, const std::string& id) {
  v1::GetSessionRequest req;
  req.set_id(id);
  v1::Session s;
  EXPECT_TRUE(t.stub().GetSession(Context().get(), req, &s).ok());
  return s;
}

// Waits until the session reports `n` viewers (a stream's handler runs
// asynchronously after the client starts the call).
void WaitForViewers(TestServer& t, const std::string& id, int n) {
  ASSERT_TRUE(WaitFor([&] { return Get(t, id).viewers() == n; }))
      << Get(t, id).viewers() << " viewers, expected " << n;
}

// True if session `id` takes no step while `control`, another session of
// the same server, takes three (StepSession). The scheduler is round-robin
// over the sessions that want a step, so a session that wanted one would
// get a turn between the control's steps, however loaded the machine is.
bool StandsStillWhileAnotherSteps(TestServer& t, const std::string& id,
                                  const std::string& control) {
  const int64_t before = Get(t, id).step();
  v1::Session stepped;
  EXPECT_TRUE(Step(t, control, 3, &stepped).ok());
  return Get(t, id).step() == before;
}

// The core's own run of the same config (the oracle for the service).
std::unique_ptr<Simulation> CoreAfter(const v1::SessionConfig& config, int64_t steps) {
  RunSettings run;
  auto c = SimulationConfigFromProto(config, ServerLimits(), &run);
  EXPECT_TRUE(c.ok());
  auto sim = Simulation::Create(*c);
  for (int64_t i = 0; i < steps; ++i) sim->Step();
  return sim;
}
uint64_t CoreHashAfter(const v1::SessionConfig& config, int steps) {
  return CoreAfter(config, steps)->StateHash();
}
double CoreDensityCvAfter(const v1::SessionConfig& config, int64_t steps) {
  std::vector<uint32_t> counts;
  return CoreAfter(config, steps)->DensityCv(&counts);
}

std::vector<float> DecodeFloats(const std::string& bytes) {
  std::vector<float> v(bytes.size() / 4);
  std::memcpy(v.data(), bytes.data(), v.size() * 4);
  return v;
}

TEST(SessionsService, CreateGetListStepUpdateDeleteAgainstTheCore) {
  TestServer t;
  const v1::SessionConfig config = PausedConfig(1000);
  const v1::Session created = Create(t, config);
  EXPECT_EQ(created.id().substr(0, 2), "s-");
  EXPECT_EQ(created.step(), 0);
  EXPECT_EQ(created.config().particle_count(), 1000);
  EXPECT_EQ(created.config().integrator(), v1::INTEGRATOR_RK4);  // defaults filled in
  EXPECT_EQ(created.owner(), absl::StrCat("127.0.0.1:", t.server().port()));
  EXPECT_EQ(created.state_hash(), CoreHashAfter(config, 0));
  // 1000 tracers in [-1, 1]^3 of the domain [-2, 2]^3: 1/8 of the 4096
  // cells hold them, CV >= sqrt(8 - 1) (even filling of those 512 cells).
  EXPECT_EQ(created.density_cv(), CoreDensityCvAfter(config, 0));
  EXPECT_GT(created.density_cv(), std::sqrt(7.0));

  v1::Session stepped;
  ASSERT_TRUE(Step(t, created.id(), 7, &stepped).ok());
  EXPECT_EQ(stepped.step(), 7);
  EXPECT_NEAR(stepped.time(), 0.07, 1e-12);
  EXPECT_EQ(stepped.state_hash(), CoreHashAfter(config, 7));
  EXPECT_EQ(stepped.density_cv(), CoreDensityCvAfter(config, 7));
  EXPECT_NE(stepped.density_cv(), created.density_cv());

  v1::ListSessionsResponse list;
  ASSERT_TRUE(t.stub().ListSessions(Context().get(), {}, &list).ok());
  ASSERT_EQ(list.sessions_size(), 1);
  EXPECT_EQ(list.sessions(0).id(), created.id());
  EXPECT_EQ(list.sessions(0).density_cv(), stepped.density_cv());
  EXPECT_EQ(Get(t, created.id()).density_cv(), stepped.density_cv());

  // Paused: nothing moves on its own.
  const v1::Session control = Create(t, PausedConfig(10));
  EXPECT_TRUE(StandsStillWhileAnotherSteps(t, created.id(), control.id()));
  EXPECT_EQ(Get(t, created.id()).step(), 7);

  v1::UpdateSessionRequest up;
  up.set_id(created.id());
  up.set_run_state(v1::RUN_STATE_RUNNING);
  up.set_target_rate(200);
  v1::Session updated;
  ASSERT_TRUE(t.stub().UpdateSession(Context().get(), up, &updated).ok());
  EXPECT_EQ(updated.run_state(), v1::RUN_STATE_RUNNING);
  // Running: it moves on its own (the pace is for Scheduler.* and the bench).
  EXPECT_TRUE(WaitFor([&] { return Get(t, created.id()).step() >= 7 + 20; }))
      << Get(t, created.id()).step();

  v1::DeleteSessionRequest del;
  del.set_id(created.id());
  v1::DeleteSessionResponse dr;
  ASSERT_TRUE(t.stub().DeleteSession(Context().get(), del, &dr).ok());
  v1::GetSessionRequest get;
  get.set_id(created.id());
  v1::Session gone;
  EXPECT_EQ(t.stub().GetSession(Context().get(), get, &gone).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST(SessionsService, ReplicaNamePrefixesSessionIds) {
  TestServer t(1, ServerLimits(), "eddyd-3");
  const v1::Session s = Create(t, PausedConfig(10));
  EXPECT_EQ(s.id().rfind("eddyd-3/s-", 0), 0u) << s.id();
  EXPECT_EQ(s.id().size(), std::string("eddyd-3/s-").size() + 12);
  EXPECT_EQ(Get(t, s.id()).id(), s.id());
}

TEST(SessionsService, UpdateChangesDtAndFieldLive) {
  TestServer t;
  v1::SessionConfig config = PausedConfig(200);
  const v1::Session s = Create(t, config);
  v1::UpdateSessionRequest up;
  up.set_id(s.id());
  up.set_dt(0.05);
  v1::FieldTerm* wind = up.mutable_field()->add_terms();
  wind->set_kind(v1::FIELD_KIND_UNIFORM);
  wind->mutable_velocity()->set_x(1.0);
  v1::Session out;
  ASSERT_TRUE(t.stub().UpdateSession(Context().get(), up, &out).ok());
  EXPECT_EQ(out.config().dt(), 0.05);
  ASSERT_TRUE(Step(t, s.id(), 2, &out).ok());
  EXPECT_NEAR(out.time(), 0.1, 1e-12);
  // The core with the same (updated) config gives the same state.
  v1::SessionConfig updated = config;
  updated.set_dt(0.05);
  *updated.mutable_field() = up.field();
  EXPECT_EQ(out.state_hash(), CoreHashAfter(updated, 2));
}

TEST(SessionsService, ANoiseVectorFieldSessionStepsAndStaysFinite) {
  TestServer t;
  v1::SessionConfig config = PausedConfig(500);
  v1::FieldTerm* term = config.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_NOISE_VECTOR);
  term->mutable_curl()->set_seed(3);
  term->mutable_curl()->mutable_fbm()->set_octaves(2);
  term->mutable_curl()->mutable_fbm()->set_frequency(0.5);
  const v1::Session s = Create(t, config);
  EXPECT_EQ(s.config().field().terms(0).kind(), v1::FIELD_KIND_NOISE_VECTOR);
  v1::Session out;
  ASSERT_TRUE(Step(t, s.id(), 50, &out).ok());
  EXPECT_EQ(out.step(), 50);
  EXPECT_EQ(out.state_hash(), CoreHashAfter(config, 50));
  // The core's run of it: every particle finite, and the flow moved them.
  RunSettings run;
  auto c = SimulationConfigFromProto(config, ServerLimits(), &run);
  ASSERT_TRUE(c.ok()) << c.status();
  auto sim = Simulation::Create(*c);
  std::vector<float> before(3 * sim->size()), after(3 * sim->size());
  sim->WritePositions(1, sim->size(), before.data());
  for (int i = 0; i < 50; ++i) sim->Step();
  sim->WritePositions(1, sim->size(), after.data());
  double moved = 0;
  for (size_t i = 0; i < after.size(); ++i) {
    ASSERT_TRUE(std::isfinite(after[i])) << i;
    moved = std::max(moved, double(std::fabs(after[i] - before[i])));
  }
  EXPECT_GT(moved, 0.01);  // 0.5 s at speeds of order 0.5
}

struct BadCase {
  std::string name;
  std::function<void(v1::SessionConfig*)> edit;
  grpc::StatusCode code;
  std::string needle;
};

TEST(SessionsService, BadConfigsAreRejectedWithTheRightCodeAndChangeNothing) {
  ServerLimits limits;
  limits.max_particles = 100000;
  TestServer t(2, limits);
  const v1::Session keep = Create(t, PausedConfig(100));
  v1::Session stepped;
  ASSERT_TRUE(Step(t, keep.id(), 3, &stepped).ok());
  const double nan = std::nan("");
  const std::vector<BadCase> cases = {
      {"zero particles", [](auto* c) { c->set_particle_count(0); },
       grpc::StatusCode::INVALID_ARGUMENT, "config.particle_count = 0"},
      {"huge particles", [](auto* c) { c->set_particle_count(int64_t(1) << 40); },
       grpc::StatusCode::INVALID_ARGUMENT, "config.particle_count"},
      {"over limit", [](auto* c) { c->set_particle_count(100001); },
       grpc::StatusCode::RESOURCE_EXHAUSTED, "--max_particles"},
      {"negative dt", [](auto* c) { c->set_dt(-0.01); }, grpc::StatusCode::INVALID_ARGUMENT,
       "config.dt = -0.01"},
      {"zero dt", [](auto* c) { c->set_dt(0); }, grpc::StatusCode::INVALID_ARGUMENT, "config.dt"},
      {"nan dt", [nan](auto* c) { c->set_dt(nan); }, grpc::StatusCode::INVALID_ARGUMENT,
       "must be finite"},
      {"octaves",
       [](auto* c) {
         auto* t = c->mutable_field()->add_terms();
         t->set_kind(v1::FIELD_KIND_CURL_NOISE);
         t->mutable_curl()->mutable_fbm()->set_octaves(13);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "config.field.terms[0].curl.fbm.octaves = 13"},
      {"unknown integrator", [](auto* c) { c->set_integrator(static_cast<v1::Integrator>(77)); },
       grpc::StatusCode::INVALID_ARGUMENT, "config.integrator = 77"},
      {"unknown field kind", [](auto* c) { c->mutable_field()->add_terms(); },
       grpc::StatusCode::INVALID_ARGUMENT, "config.field.terms[0].kind = 0"},
      {"leapfrog with drag",
       [](auto* c) {
         c->set_dynamics(v1::DYNAMICS_INERTIAL);
         c->set_integrator(v1::INTEGRATOR_LEAPFROG);
       },
       grpc::StatusCode::FAILED_PRECONDITION, "leapfrog"},
      {"symplectic tracers", [](auto* c) { c->set_integrator(v1::INTEGRATOR_SYMPLECTIC_EULER); },
       grpc::StatusCode::FAILED_PRECONDITION, "first order"},
      {"inf gravity",
       [](auto* c) {
         c->set_dynamics(v1::DYNAMICS_INERTIAL);
         c->mutable_gravity()->set_y(std::numeric_limits<double>::infinity());
       },
       grpc::StatusCode::INVALID_ARGUMENT, "config.gravity.y = inf"},
      {"dimension", [](auto* c) { c->mutable_field()->set_dimension(4); },
       grpc::StatusCode::INVALID_ARGUMENT, "config.field.dimension = 4"},
      {"empty domain",
       [](auto* c) {
         c->mutable_domain_box()->mutable_min()->set_x(1);
         c->mutable_domain_box()->mutable_max()->set_x(1);
       },
       grpc::StatusCode::INVALID_ARGUMENT, "domain_min[0]"},
  };
  for (const BadCase& bad : cases) {
    v1::SessionConfig config = PausedConfig(100);
    bad.edit(&config);
    v1::CreateSessionRequest req;
    *req.mutable_config() = config;
    v1::Session out;
    const grpc::Status st = t.stub().CreateSession(Context().get(), req, &out);
    EXPECT_EQ(st.error_code(), bad.code) << bad.name << ": " << st.error_message();
    EXPECT_NE(st.error_message().find(bad.needle), std::string::npos)
        << bad.name << ": " << st.error_message();
  }
  // Bad updates and steps, and unknown sessions.
  auto update = [&](std::function<void(v1::UpdateSessionRequest*)> edit) {
    v1::UpdateSessionRequest up;
    up.set_id(keep.id());
    edit(&up);
    v1::Session out;
    return t.stub().UpdateSession(Context().get(), up, &out).error_code();
  };
  EXPECT_EQ(update([](auto* u) { u->set_dt(-1); }), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(update([](auto* u) { u->set_target_rate(0); }), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(update([](auto* u) { u->set_run_state(static_cast<v1::RunState>(9)); }),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(update([](auto* u) {
              u->set_dt(0.5);  // valid, but the field below is not: nothing changes
              u->mutable_field()->set_dimension(2);
              auto* t = u->mutable_field()->add_terms();
              t->set_kind(v1::FIELD_KIND_UNIFORM);
            }),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(update([](auto* u) { u->set_id("s-nope"); }), grpc::StatusCode::NOT_FOUND);
  v1::Session out;
  EXPECT_EQ(Step(t, keep.id(), 0, &out).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Step(t, keep.id(), -5, &out).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(Step(t, "s-000000000000", 1, &out).error_code(), grpc::StatusCode::NOT_FOUND);
  v1::DeleteSessionRequest del;
  del.set_id("nope");
  v1::DeleteSessionResponse dr;
  EXPECT_EQ(t.stub().DeleteSession(Context().get(), del, &dr).error_code(),
            grpc::StatusCode::NOT_FOUND);

  // Nothing changed: one session, still at step 3 with the same state and dt.
  v1::ListSessionsResponse list;
  ASSERT_TRUE(t.stub().ListSessions(Context().get(), {}, &list).ok());
  ASSERT_EQ(list.sessions_size(), 1);
  const v1::Session now = Get(t, keep.id());
  EXPECT_EQ(now.step(), 3);
  EXPECT_EQ(now.state_hash(), stepped.state_hash());
  EXPECT_EQ(now.config().dt(), 0.01);
  EXPECT_EQ(now.run_state(), v1::RUN_STATE_PAUSED);
}

TEST(SessionsService, SessionAndViewerLimitsNameTheirFlags) {
  ServerLimits limits;
  limits.max_sessions = 2;
  limits.max_viewers = 1;
  TestServer t(1, limits);
  const v1::Session a = Create(t, PausedConfig(10));
  Create(t, PausedConfig(10));
  v1::CreateSessionRequest req;
  *req.mutable_config() = PausedConfig(10);
  v1::Session out;
  const grpc::Status st = t.stub().CreateSession(Context().get(), req, &out);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(st.error_message().find("--max_sessions"), std::string::npos);

  v1::WatchSessionRequest w;
  w.set_id(a.id());
  auto c1 = Context();
  auto first = t.stub().WatchSession(c1.get(), w);
  WaitForViewers(t, a.id(), 1);
  v1::Session stepped;
  ASSERT_TRUE(Step(t, a.id(), 1, &stepped).ok());
  v1::Snapshot snap;
  ASSERT_TRUE(first->Read(&snap));  // the first viewer is in
  auto c2 = Context();
  auto second = t.stub().WatchSession(c2.get(), w);
  EXPECT_FALSE(second->Read(&snap));
  const grpc::Status refused = second->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.error_message().find("--max_viewers"), std::string::npos);
  c1->TryCancel();
}

// --max_total_viewers counts streams over all sessions; a stream refused
// by a session's own limit takes nothing from it, and a stream that ends
// gives its place back.
TEST(SessionsService, TheTotalViewerLimitSpansSessionsAndFreesOnLeaving) {
  ServerLimits limits;
  limits.max_viewers = 2;
  limits.max_total_viewers = 3;
  TestServer t(1, limits);
  const v1::Session a = Create(t, PausedConfig(10)), b = Create(t, PausedConfig(10));
  struct Stream {
    std::unique_ptr<grpc::ClientContext> context = Context();
    std::unique_ptr<grpc::ClientReader<v1::Snapshot>> reader;
  };
  auto open = [&](const std::string& id) {
    auto s = std::make_unique<Stream>();
    v1::WatchSessionRequest w;
    w.set_id(id);
    s->reader = t.stub().WatchSession(s->context.get(), w);
    return s;
  };
  auto refusal = [](Stream& s) {
    v1::Snapshot snap;
    EXPECT_FALSE(s.reader->Read(&snap));
    return s.reader->Finish();
  };
  auto a1 = open(a.id()), a2 = open(a.id());
  WaitForViewers(t, a.id(), 2);
  auto a3 = open(a.id());  // over the session's limit
  const grpc::Status per_session = refusal(*a3);
  EXPECT_EQ(per_session.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(per_session.error_message().find("--max_viewers"), std::string::npos);
  auto b1 = open(b.id());  // the third of three: a3 took nothing
  WaitForViewers(t, b.id(), 1);
  auto b2 = open(b.id());  // within b's limit, over the total
  const grpc::Status total = refusal(*b2);
  EXPECT_EQ(total.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(total.error_message().find("--max_total_viewers"), std::string::npos)
      << total.error_message();
  EXPECT_EQ(Get(t, b.id()).viewers(), 1);
  a1->context->TryCancel();
  a1->reader->Finish();
  WaitForViewers(t, a.id(), 1);
  // The place a1 held is free again (its OnDone may lag its removal from
  // the session's count by a moment).
  bool joined = false;
  for (int attempt = 0; attempt < 50 && !joined; ++attempt) {
    auto again = open(b.id());
    joined = WaitFor([&] { return Get(t, b.id()).viewers() == 2; }, std::chrono::milliseconds(200));
    again->context->TryCancel();
    again->reader->Finish();
  }
  EXPECT_TRUE(joined);
  a2->context->TryCancel();
  b1->context->TryCancel();
}

TEST(WatchSession, SnapshotsCarryTheStateInBothEncodings) {
  TestServer t;
  v1::SessionConfig config = PausedConfig(500);
  const v1::Session s = Create(t, config);
  for (v1::Encoding encoding : {v1::ENCODING_FLOAT32, v1::ENCODING_QUANTIZED16}) {
    v1::WatchSessionRequest w;
    w.set_id(s.id());
    w.set_encoding(encoding);
    w.set_stride(3);
    w.set_include_velocities(true);
    w.set_include_speed(true);
    w.set_max_rate_hz(1000);
    auto ctx = Context();
    auto reader = t.stub().WatchSession(ctx.get(), w);
    WaitForViewers(t, s.id(), 1);
    v1::Session stepped;
    ASSERT_TRUE(Step(t, s.id(), 4, &stepped).ok());
    v1::Snapshot snap;
    // Take snapshots until the one of the last step (paused: it is forced out).
    do {
      ASSERT_TRUE(reader->Read(&snap));
    } while (snap.step() < stepped.step());
    EXPECT_EQ(snap.session_id(), s.id());
    EXPECT_EQ(snap.dimension(), 3u);
    EXPECT_EQ(snap.total_particles(), 500u);
    EXPECT_EQ(snap.stride(), 3u);
    EXPECT_EQ(snap.particle_count(), 167u);  // 0, 3, ..., 498
    EXPECT_EQ(snap.encoding(), encoding);

    // The oracle: the core stepped as often. The density CV is of every
    // particle, whatever the stride.
    const std::unique_ptr<Simulation> sim = CoreAfter(config, snap.step());
    std::vector<uint32_t> counts;
    EXPECT_EQ(snap.density_cv(), sim->DensityCv(&counts));
    EXPECT_EQ(snap.density_cv(), stepped.density_cv());
    std::vector<float> xyz, vel;
    sim->CopyPositions(3, 1000, &xyz);
    sim->CopyVelocities(3, 1000, &vel);
    ASSERT_EQ(xyz.size(), 3u * 167);
    if (encoding == v1::ENCODING_FLOAT32) {
      EXPECT_EQ(DecodeFloats(snap.positions()), xyz);
      EXPECT_EQ(DecodeFloats(snap.velocities()), vel);
      const std::vector<float> speed = DecodeFloats(snap.speed());
      ASSERT_EQ(speed.size(), 167u);
      EXPECT_NEAR(speed[5], std::sqrt(vel[15] * vel[15] + vel[16] * vel[16] + vel[17] * vel[17]),
                  1e-6);
    } else {
      ASSERT_EQ(snap.positions().size(), 2u * 3 * 167);
      const double lo = snap.bounds().min().x(), hi = snap.bounds().max().x();
      EXPECT_EQ(lo, -2);
      EXPECT_EQ(hi, 2);
      for (size_t i = 0; i < xyz.size(); ++i) {
        const auto* b = reinterpret_cast<const uint8_t*>(snap.positions().data()) + 2 * i;
        const double q = b[0] | (b[1] << 8);
        const double x = lo + q / 65535 * (hi - lo);
        ASSERT_NEAR(x, xyz[i], 0.5 * (hi - lo) / 65535 + 1e-6) << i;  // half a quantum
      }
    }
    ctx->TryCancel();
    WaitForViewers(t, s.id(), 0);
  }
}

// Reads until `n` snapshots arrived; returns their sequence numbers.
std::vector<uint64_t> ReadSequences(grpc::ClientReader<v1::Snapshot>* reader, int n) {
  std::vector<uint64_t> seq;
  v1::Snapshot snap;
  while (static_cast<int>(seq.size()) < n && reader->Read(&snap)) seq.push_back(snap.sequence());
  return seq;
}

int64_t ResidentKiB() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

TEST(WatchSession, StalledViewerDoesNotSlowItsSessionAndFastViewerKeepsReceiving) {
  TestServer t;
  // Two identical paced sessions, each with a fast viewer (so both encode
  // their snapshots); the watched one also gets a viewer that never reads.
  // The watched one must keep the pace of the other, its control (machine
  // load slows both alike). Its 600 kB snapshots at 100 Hz would fill any
  // transport buffer within a second if the session waited for the stalled
  // viewer.
  v1::SessionConfig config = WindConfig(50000);
  config.set_run_state(v1::RUN_STATE_RUNNING);
  config.set_target_rate(100);
  const v1::Session watched = Create(t, config);
  const v1::Session alone = Create(t, config);

  auto stalled_stub = t.NewConnection();
  v1::WatchSessionRequest w;
  w.set_id(watched.id());
  w.set_max_rate_hz(1000);
  auto stalled_ctx = Context(120);
  auto stalled = stalled_stub->WatchSession(stalled_ctx.get(), w);  // never read

  auto fast_stub = t.NewConnection();
  auto fast_ctx = Context(120);
  auto fast = fast_stub->WatchSession(fast_ctx.get(), w);
  WaitForViewers(t, watched.id(), 2);

  v1::WatchSessionRequest control_request = w;
  control_request.set_id(alone.id());
  auto control_stub = t.NewConnection();
  auto control_ctx = Context(120);
  auto control = control_stub->WatchSession(control_ctx.get(), control_request);
  WaitForViewers(t, alone.id(), 1);
  std::thread control_reader([&] {
    v1::Snapshot snapshot;
    while (control->Read(&snapshot)) {
    }
  });

  const int64_t w0 = Get(t, watched.id()).step(), a0 = Get(t, alone.id()).step();
  const std::vector<uint64_t> seq = ReadSequences(fast.get(), 200);
  const int64_t dw = Get(t, watched.id()).step() - w0, da = Get(t, alone.id()).step() - a0;
  control_ctx->TryCancel();
  control_reader.join();

  ASSERT_EQ(seq.size(), 200u);
  for (size_t i = 1; i < seq.size(); ++i) ASSERT_GT(seq[i], seq[i - 1]);
  ASSERT_GT(da, 0);
  EXPECT_NEAR(double(dw) / double(da), 1.0, 0.2) << dw << " vs " << da;
  stalled_ctx->TryCancel();
  fast_ctx->TryCancel();
}

TEST(WatchSession, ASessionBehindItsPacePublishesLessOftenAndSaysSo) {
  TestServer t;
  // 1e6 steps/s is out of reach: after every step the next one is overdue,
  // so the session backs its publications off to 1/kMaxPublishBackoff of
  // its viewer's 1000 Hz. That bounds them from above whatever the load
  // (without the backoff this session publishes about once a millisecond).
  v1::SessionConfig config = WindConfig(20000);
  config.set_run_state(v1::RUN_STATE_RUNNING);
  config.set_target_rate(1e6);
  const v1::Session behind = Create(t, config);
  const v1::Session paused = Create(t, WindConfig(100));
  EXPECT_EQ(Get(t, paused.id()).publish_backoff(), 1);

  auto stub = t.NewConnection();
  v1::WatchSessionRequest w;
  w.set_id(behind.id());
  w.set_max_rate_hz(1000);
  auto ctx = Context(120);
  auto reader = stub->WatchSession(ctx.get(), w);
  const std::vector<uint64_t> first = ReadSequences(reader.get(), 5);
  ASSERT_EQ(first.size(), 5u);
  std::thread drain([&] {
    v1::Snapshot snapshot;
    while (reader->Read(&snapshot)) {
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  const v1::Session s0 = Get(t, behind.id());
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const v1::Session s1 = Get(t, behind.id());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ctx->TryCancel();
  drain.join();

  EXPECT_EQ(s1.publish_backoff(), kMaxPublishBackoff);
  EXPECT_GT(s1.step(), s0.step());
  const double most = seconds * 1000.0 / kMaxPublishBackoff + 2;
  EXPECT_LE(double(s1.snapshots_published() - s0.snapshots_published()), most)
      << (s1.step() - s0.step()) << " steps in " << seconds << " s";
}

TEST(WatchSession, StalledViewerCostsBoundedMemory) {
  TestServer t;
  v1::SessionConfig config = WindConfig(100000);  // 1.2 MB per snapshot
  config.set_run_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
  const v1::Session s = Create(t, config);
  auto stalled_stub = t.NewConnection();
  v1::WatchSessionRequest w;
  w.set_id(s.id());
  w.set_max_rate_hz(1000);
  auto ctx = Context(120);
  auto stalled = stalled_stub->WatchSession(ctx.get(), w);
  WaitForViewers(t, s.id(), 1);
  auto published_reaches = [&](uint64_t n) {
    return WaitFor([&] { return Get(t, s.id()).snapshots_published() >= n; });
  };
  // First the stream's transport buffers fill up.
  ASSERT_TRUE(published_reaches(Get(t, s.id()).snapshots_published() + 50));
  const int64_t rss0 = ResidentKiB();
  const uint64_t published0 = Get(t, s.id()).snapshots_published();
  ASSERT_TRUE(published_reaches(published0 + 200));
  const int64_t rss1 = ResidentKiB();
  const uint64_t published = Get(t, s.id()).snapshots_published() - published0;
  // If a stalled viewer queued the snapshots, memory would grow by
  // published * 1.2 MB (at least 240 MB).
  EXPECT_LT(rss1 - rss0, 64 * 1024) << "published " << published;
  ctx->TryCancel();
}

TEST(WatchSession, CancelDeleteAndShutdownEndStreamsCleanly) {
  auto t = std::make_unique<TestServer>();
  v1::SessionConfig config = PausedConfig(100);
  config.set_run_state(v1::RUN_STATE_RUNNING);
  config.set_target_rate(200);
  const v1::Session a = Create(*t, config), b = Create(*t, config), c = Create(*t, config);
  v1::WatchSessionRequest w;
  w.set_max_rate_hz(100);

  // Cancel mid-stream: the server frees the viewer.
  w.set_id(a.id());
  auto ca = Context();
  auto ra = t->stub().WatchSession(ca.get(), w);
  EXPECT_EQ(ReadSequences(ra.get(), 3).size(), 3u);
  ca->TryCancel();
  v1::Snapshot snap;
  while (ra->Read(&snap)) {
  }
  EXPECT_EQ(ra->Finish().error_code(), grpc::StatusCode::CANCELLED);
  WaitForViewers(*t, a.id(), 0);

  // Delete mid-stream: NOT_FOUND naming the deletion.
  w.set_id(b.id());
  auto cb = Context();
  auto rb = t->stub().WatchSession(cb.get(), w);
  EXPECT_EQ(ReadSequences(rb.get(), 2).size(), 2u);
  v1::DeleteSessionRequest del;
  del.set_id(b.id());
  v1::DeleteSessionResponse dr;
  ASSERT_TRUE(t->stub().DeleteSession(Context().get(), del, &dr).ok());
  while (rb->Read(&snap)) {
  }
  const grpc::Status deleted = rb->Finish();
  EXPECT_EQ(deleted.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(deleted.error_message().find("was deleted"), std::string::npos);

  // Shutdown with open streams: UNAVAILABLE, within the grace period (plus
  // the second eddyd promises for stopping).
  w.set_id(c.id());
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::Snapshot>>> readers;
  for (int i = 0; i < 4; ++i) {
    contexts.push_back(Context());
    readers.push_back(t->stub().WatchSession(contexts.back().get(), w));
    EXPECT_EQ(ReadSequences(readers.back().get(), 1).size(), 1u);
  }
  constexpr double kGraceSeconds = 2;
  const auto start = Clock::now();
  t->server().Shutdown(absl::Seconds(kGraceSeconds));
  const double took = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_LT(took, kGraceSeconds + 1);
  for (auto& r : readers) {
    while (r->Read(&snap)) {
    }
    EXPECT_EQ(r->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  }
}

TEST(WatchSession, ManySessionsAndViewersAllSeeIncreasingSequences) {
  TestServer t;
  constexpr int kSessions = 32, kViewersPerSession = 4, kFrames = 10;
  std::vector<std::string> ids;
  for (int i = 0; i < kSessions; ++i) {
    v1::SessionConfig config = PausedConfig(256);
    config.set_run_state(v1::RUN_STATE_RUNNING);
    config.set_target_rate(100);
    ids.push_back(Create(t, config).id());
  }
  std::atomic<int> failures{0}, finished{0};
  std::vector<std::thread> threads;
  for (int v = 0; v < kSessions * kViewersPerSession; ++v) {
    threads.emplace_back([&, v] {
      v1::WatchSessionRequest w;
      w.set_id(ids[v % kSessions]);
      w.set_max_rate_hz(50);
      w.set_encoding(v % 2 ? v1::ENCODING_QUANTIZED16 : v1::ENCODING_FLOAT32);
      auto ctx = Context(120);
      auto reader = t.stub().WatchSession(ctx.get(), w);
      const std::vector<uint64_t> seq = ReadSequences(reader.get(), kFrames);
      bool ok = seq.size() == static_cast<size_t>(kFrames);
      for (size_t i = 1; i < seq.size(); ++i) ok = ok && seq[i] > seq[i - 1];
      if (!ok) ++failures;
      ctx->TryCancel();
      v1::Snapshot snap;
      while (reader->Read(&snap)) {
      }
      reader->Finish();
      ++finished;
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(finished.load(), kSessions * kViewersPerSession);
}

TEST(SessionsService, StateHashIsTheSameWith1_2And8Workers) {
  // 40000 particles: 5 chunks of kMinChunkParticles, at most 2 per worker,
  // so the three servers split each step differently (2, 4 and 5 chunks).
  v1::SessionConfig config = PausedConfig(40000);
  config.set_lifetime(0.05);  // respawns within the steps
  constexpr int kSteps = 12;
  const uint64_t core = CoreHashAfter(config, kSteps);
  for (int workers : {1, 2, 8}) {
    TestServer t(workers);
    const v1::Session s = Create(t, config);
    ASSERT_NE(s.state_hash(), core);  // the hash really depends on the state
    v1::Session out;
    ASSERT_TRUE(Step(t, s.id(), kSteps, &out).ok());
    EXPECT_EQ(out.step(), kSteps);
    EXPECT_EQ(out.state_hash(), core) << workers << " workers";
  }
}

TEST(Scheduler, SessionsShareTheWorkersFairly) {
  TestServer t(1);  // one worker: every step competes for it
  v1::SessionConfig fast = PausedConfig(500);
  fast.set_run_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
  const v1::Session a = Create(t, fast), b = Create(t, fast);
  // A paced session that can never keep its pace, so it always wants a
  // step: round robin gives it the same share as the other two.
  v1::SessionConfig behind = PausedConfig(500);
  behind.set_run_state(v1::RUN_STATE_RUNNING);
  behind.set_target_rate(1e6);
  const v1::Session p = Create(t, behind);
  // A paced session that easily can: it takes no more than its pace.
  constexpr double kRate = 20;
  v1::SessionConfig paced = PausedConfig(500);
  paced.set_run_state(v1::RUN_STATE_RUNNING);
  paced.set_target_rate(kRate);
  const v1::Session q = Create(t, paced);

  // Steps of every session from one ListSessions call, so that a slow
  // reply (a loaded machine) does not skew one session against another.
  auto steps = [&] {
    v1::ListSessionsResponse list;
    grpc::ClientContext context;
    EXPECT_TRUE(t.stub().ListSessions(&context, v1::ListSessionsRequest(), &list).ok());
    std::map<std::string, int64_t> out;
    for (const v1::Session& s : list.sessions()) out[s.id()] = s.step();
    return out;
  };
  const auto before = Clock::now();
  std::map<std::string, int64_t> start = steps();
  ASSERT_TRUE(WaitFor([&] { return Get(t, a.id()).step() >= start[a.id()] + 1000; }));
  std::map<std::string, int64_t> end = steps();
  const double seconds = std::chrono::duration<double>(Clock::now() - before).count();
  const int64_t da = end[a.id()] - start[a.id()], db = end[b.id()] - start[b.id()],
                dp = end[p.id()] - start[p.id()], dq = end[q.id()] - start[q.id()];
  // Shares in steps, not in time: a loaded machine slows all alike.
  EXPECT_NEAR(double(db) / double(da), 1.0, 0.2) << da << " vs " << db;
  EXPECT_NEAR(double(dp) / double(da), 1.0, 0.2) << da << " vs " << dp;
  // Load only slows a session down: whatever it is, the pace is a ceiling
  // (plus the 250 ms a late session may catch up, and the step under way).
  EXPECT_LE(dq, kRate * (seconds + 0.25) + 2) << dq << " steps in " << seconds << " s";
  // That it keeps its pace beside them is a claim about speed:
  // BM_SchedulerPacedSessionBesideBusyOnes in bench/service_bench.cc.
}

TEST(SessionsService, AnExpiredStepRequestDoesNotHoldBackTheNextOne) {
  // Regression: a withdrawn request used to leave the later requests'
  // targets pointing past the steps that would ever run, so the next
  // request waited for a million steps (hours) and hit its deadline.
  TestServer t(1);
  const v1::Session s = Create(t, PausedConfig(20000));
  std::thread a([&] {
    v1::StepSessionRequest req;
    req.set_id(s.id());
    req.set_steps(1000000);
    auto ctx = Context(3);
    v1::Session out;
    EXPECT_EQ(t.stub().StepSession(ctx.get(), req, &out).error_code(),
              grpc::StatusCode::DEADLINE_EXCEEDED);
  });
  // The first request is queued once its steps run; the second queues
  // behind it and is still waiting when the first expires.
  ASSERT_TRUE(WaitFor([&] { return Get(t, s.id()).step() > 0; }));
  v1::Session out;
  const grpc::Status st = Step(t, s.id(), 10, &out);
  a.join();
  EXPECT_TRUE(st.ok()) << st.error_message();
  EXPECT_GE(out.step(), 10);
}

TEST(WatchSession, PausingSendsTheStateTheSessionStopsAt) {
  TestServer t;
  v1::SessionConfig config = PausedConfig(1000);
  config.set_run_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
  const v1::Session s = Create(t, config);
  v1::WatchSessionRequest w;
  w.set_id(s.id());
  w.set_max_rate_hz(2);  // far slower than the session steps
  auto ctx = Context(60);
  auto reader = t.stub().WatchSession(ctx.get(), w);
  v1::Snapshot snap;
  ASSERT_TRUE(reader->Read(&snap));
  v1::UpdateSessionRequest up;
  up.set_id(s.id());
  up.set_run_state(v1::RUN_STATE_PAUSED);
  v1::Session paused;
  ASSERT_TRUE(t.stub().UpdateSession(Context().get(), up, &paused).ok());
  const int64_t final_step = Get(t, s.id()).step();
  // The last snapshot is the final state (the stream's deadline bounds the
  // wait if it never comes).
  while (snap.step() != final_step && reader->Read(&snap)) {
  }
  EXPECT_EQ(snap.step(), final_step);
  ctx->TryCancel();
}

// gRPC clients refuse messages over 4 MiB unless told otherwise; a
// 2M-particle float32 snapshot is 24 MB. Asked for chunks, a stock client
// receives it whole and exact; not asked, the same client cannot.
TEST(WatchSession, A2MParticleSnapshotReachesAClientAtTheDefault4MiBLimitInChunks) {
  constexpr int64_t kParticles = 2'000'000;
  TestServer t;
  const v1::SessionConfig config = WindConfig(kParticles);
  const v1::Session s = Create(t, config);
  auto chunked_stub = t.NewConnection(), whole_stub = t.NewConnection();  // default limits
  v1::WatchSessionRequest chunked;
  chunked.set_id(s.id());
  chunked.set_max_message_bytes(4 << 20);
  v1::WatchSessionRequest whole = chunked;
  whole.clear_max_message_bytes();
  auto chunked_ctx = Context(120), whole_ctx = Context(120);
  auto chunked_reader = chunked_stub->WatchSession(chunked_ctx.get(), chunked);
  auto whole_reader = whole_stub->WatchSession(whole_ctx.get(), whole);
  WaitForViewers(t, s.id(), 2);
  v1::Session stepped;
  ASSERT_TRUE(Step(t, s.id(), 1, &stepped).ok());

  client::SnapshotAssembler assembler;
  v1::Snapshot m;
  int messages = 0;
  bool complete = false;
  std::vector<double> chunk_cvs;
  while (!complete && chunked_reader->Read(&m)) {
    ++messages;
    chunk_cvs.push_back(m.density_cv());
    const absl::StatusOr<bool> done = assembler.Add(std::move(m));
    ASSERT_TRUE(done.ok()) << done.status();
    complete = *done;
  }
  ASSERT_TRUE(complete);
  EXPECT_GE(messages, 6);  // 24 MB in messages of at most 4 MiB
  const v1::Snapshot& snapshot = assembler.snapshot();
  EXPECT_EQ(snapshot.step(), 1);
  ASSERT_EQ(snapshot.particle_count(), static_cast<uint64_t>(kParticles));
  // Byte for byte the core's state after the same step.
  RunSettings run;
  auto core_config = SimulationConfigFromProto(config, ServerLimits(), &run);
  ASSERT_TRUE(core_config.ok());
  auto sim = Simulation::Create(*core_config);
  sim->Step();
  std::vector<float> expected;
  sim->CopyPositions(1, sim->size(), &expected);
  ASSERT_EQ(snapshot.positions().size(), expected.size() * 4);
  EXPECT_EQ(std::memcmp(snapshot.positions().data(), expected.data(), expected.size() * 4), 0);
  // Every chunk carries the whole snapshot's density CV.
  std::vector<uint32_t> counts;
  EXPECT_EQ(chunk_cvs, std::vector<double>(messages, sim->DensityCv(&counts)));

  EXPECT_FALSE(whole_reader->Read(&m));
  const grpc::Status whole_status = whole_reader->Finish();
  EXPECT_EQ(whole_status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << whole_status.error_message();
  chunked_ctx->TryCancel();
}

TEST(WatchSession, BadChunkAndCompressionOptionsAreRejected) {
  TestServer t;
  const v1::Session s = Create(t, PausedConfig(100));
  struct Case {
    const char* name;
    void (*apply)(v1::WatchSessionRequest*);
    const char* message;
  };
  const Case cases[] = {
      {"below 64 KiB", [](v1::WatchSessionRequest* r) { r->set_max_message_bytes(65535); },
       "max_message_bytes"},
      {"negative", [](v1::WatchSessionRequest* r) { r->set_max_message_bytes(-1); },
       "max_message_bytes"},
      {"over int32", [](v1::WatchSessionRequest* r) { r->set_max_message_bytes(int64_t{1} << 31); },
       "max_message_bytes"},
      {"unknown compression",
       [](v1::WatchSessionRequest* r) { r->set_compression(static_cast<v1::Compression>(7)); },
       "compression"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    v1::WatchSessionRequest w;
    w.set_id(s.id());
    c.apply(&w);
    auto ctx = Context();
    auto reader = t.stub().WatchSession(ctx.get(), w);
    v1::Snapshot snap;
    EXPECT_FALSE(reader->Read(&snap));
    const grpc::Status st = reader->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find(c.message), std::string::npos) << st.error_message();
  }
  EXPECT_EQ(Get(t, s.id()).viewers(), 0);
}

TEST(WatchSession, GzipStreamsCarryTheSameSnapshots) {
  TestServer t;
  const v1::Session s = Create(t, WindConfig(20000));
  v1::WatchSessionRequest plain;
  plain.set_id(s.id());
  plain.set_encoding(v1::ENCODING_QUANTIZED16);
  v1::WatchSessionRequest gzip = plain;
  gzip.set_compression(v1::COMPRESSION_GZIP);
  auto plain_ctx = Context(60), gzip_ctx = Context(60);
  auto plain_reader = t.stub().WatchSession(plain_ctx.get(), plain);
  auto gzip_reader = t.stub().WatchSession(gzip_ctx.get(), gzip);
  WaitForViewers(t, s.id(), 2);
  v1::Session stepped;
  ASSERT_TRUE(Step(t, s.id(), 1, &stepped).ok());
  v1::Snapshot a, b;
  ASSERT_TRUE(plain_reader->Read(&a));
  ASSERT_TRUE(gzip_reader->Read(&b));
  EXPECT_EQ(a.sequence(), b.sequence());
  EXPECT_EQ(a.positions(), b.positions());
  EXPECT_EQ(a.particle_count(), 20000u);
  // (What gzip saves and costs is measured in eddy_service_bench.)
  plain_ctx->TryCancel();
  gzip_ctx->TryCancel();
}

TEST(SessionsService, StepSessionHonoursItsDeadline) {
  TestServer t;
  const v1::Session s = Create(t, PausedConfig(20000));
  const v1::Session control = Create(t, PausedConfig(10));
  v1::StepSessionRequest req;
  req.set_id(s.id());
  req.set_steps(10000000);  // hours of steps
  auto ctx = Context(0.3);
  v1::Session out;
  EXPECT_EQ(t.stub().StepSession(ctx.get(), req, &out).error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
  // The withdrawn steps do not run on: the session comes to rest (the
  // server notices the deadline within its poll interval).
  EXPECT_TRUE(WaitFor([&] { return StandsStillWhileAnotherSteps(t, s.id(), control.id()); }))
      << "still stepping at " << Get(t, s.id()).step();
}

}  // namespace
}  // namespace eddy::service
