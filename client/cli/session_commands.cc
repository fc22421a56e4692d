// eddy session create|list|get|update|step|pause|resume|delete.

#include <cinttypes>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/cli/commands.h"
#include "client/cli/field_flags.h"
#include "client/cli/parse.h"
#include "eddy/v1/sessions.grpc.pb.h"

namespace eddy::cli {
namespace {

// Every SessionConfig option as a flag. Unset flags leave the proto field
// unset (the server default, shown in the help).
struct SessionFlags {
  FieldFlags field;
  int64_t particles = 4096;
  std::string emitter = "box";
  std::string emitter_center = "0,0,0";
  std::string emitter_half_extents = "1,1,1";
  double emitter_radius = 1;
  std::string emitter_normal = "0,0,1";
  std::string emitter_start = "0,0,0";
  std::string emitter_end = "1,0,0";
  uint64_t emitter_seed = 1;
  std::string dynamics = "advection";
  double response_time = 0.1;
  std::string gravity = "0,0,0";
  std::string integrator = "rk4";
  double dt = 0.01;
  std::string domain = "periodic";
  std::string domain_box = "-2,-2,-2:2,2,2";
  double lifetime = 0;
  std::string precision = "float";
  std::string state = "running";
  double rate = 60;
  int32_t snapshot_every = 1;
  double newton_tolerance = 1e-10;
  int32_t newton_max_iterations = 20;
};

void AddSessionFlags(FlagSet& flags, SessionFlags* v) {
  AddFieldFlags(flags, &v->field);
  flags.AddInt("particles", &v->particles, "number of particles, [1, eddyd --max_particles]");
  flags.AddString("emitter", &v->emitter, "where particles start: box, sphere, disk, line, grid",
                  "KIND");
  flags.AddString("emitter-center", &v->emitter_center, "emitter centre", "X,Y,Z");
  flags.AddString("emitter-half-extents", &v->emitter_half_extents, "box/grid emitter half sizes",
                  "X,Y,Z");
  flags.AddDouble("emitter-radius", &v->emitter_radius, "sphere/disk emitter radius", "R");
  flags.AddString("emitter-normal", &v->emitter_normal, "disk emitter normal", "X,Y,Z");
  flags.AddString("emitter-start", &v->emitter_start, "line emitter start", "X,Y,Z");
  flags.AddString("emitter-end", &v->emitter_end, "line emitter end", "X,Y,Z");
  flags.AddInt("emitter-seed", &v->emitter_seed, "emitter random seed");
  flags.AddString("dynamics", &v->dynamics,
                  "advection (tracers) or inertial (drag toward the flow + gravity)", "KIND");
  flags.AddDouble("response-time", &v->response_time, "inertial drag response time tau", "SECONDS");
  flags.AddString("gravity", &v->gravity, "inertial gravity, world units/s^2", "X,Y,Z");
  flags.AddString("integrator", &v->integrator,
                  "euler, backward-euler, midpoint, rk4, symplectic-euler, leapfrog, "
                  "implicit-midpoint",
                  "NAME");
  flags.AddDouble("dt", &v->dt, "time step", "SECONDS");
  flags.AddString("domain", &v->domain, "leaving the domain box: none, periodic, respawn",
                  "POLICY");
  flags.AddString("domain-box", &v->domain_box, "domain box (also the snapshot bounds)",
                  "X0,Y0,Z0:X1,Y1,Z1");
  flags.AddDouble("lifetime", &v->lifetime, "re-emit particles at this age; 0 = never", "SECONDS");
  flags.AddString("precision", &v->precision, "float or double", "P");
  flags.AddString("state", &v->state, "initial run state: running, paused, fast", "STATE");
  flags.AddDouble("rate", &v->rate, "steps per second when running", "STEPS_PER_S");
  flags.AddInt("snapshot-every", &v->snapshot_every, "publish a snapshot every N steps");
  flags.AddDouble("newton-tolerance", &v->newton_tolerance,
                  "backward-euler and implicit-midpoint Newton tolerance", "TOL", "server default");
  flags.AddInt("newton-max-iterations", &v->newton_max_iterations,
               "backward-euler and implicit-midpoint Newton iteration cap", "N", "server default");
}

#define EDDY_RETURN_IF_ERROR(expr)     \
  do {                                 \
    absl::Status status_ = (expr);     \
    if (!status_.ok()) return status_; \
  } while (0)

// Parses `text` with `parse` into *out if `flag` was given.
template <typename T, typename Parse>
absl::Status IfSet(const FlagSet& flags, const std::string& flag, const std::string& text,
                   Parse parse, T* out) {
  if (!flags.IsSet(flag)) return absl::OkStatus();
  auto value = parse(flag, text);
  if (!value.ok()) return value.status();
  *out = *value;
  return absl::OkStatus();
}

// The --emitter* flags into *e (a line emitter always gets both ends).
absl::Status BuildEmitter(const FlagSet& flags, const SessionFlags& v, v1::Emitter* e) {
  v1::EmitterKind kind = v1::EMITTER_KIND_BOX;
  EDDY_RETURN_IF_ERROR(IfSet(flags, "emitter", v.emitter, ParseEmitter, &kind));
  e->set_kind(kind);
  EDDY_RETURN_IF_ERROR(
      IfSet(flags, "emitter-center", v.emitter_center, ParseVec3, e->mutable_center()));
  EDDY_RETURN_IF_ERROR(IfSet(flags, "emitter-half-extents", v.emitter_half_extents, ParseVec3,
                             e->mutable_half_extents()));
  EDDY_RETURN_IF_ERROR(
      IfSet(flags, "emitter-normal", v.emitter_normal, ParseVec3, e->mutable_normal()));
  if (kind == v1::EMITTER_KIND_LINE || flags.IsSet("emitter-start") || flags.IsSet("emitter-end")) {
    absl::StatusOr<v1::Vec3> start = ParseVec3("emitter-start", v.emitter_start);
    if (!start.ok()) return start.status();
    absl::StatusOr<v1::Vec3> end = ParseVec3("emitter-end", v.emitter_end);
    if (!end.ok()) return end.status();
    *e->mutable_start() = *start;
    *e->mutable_end() = *end;
  }
  if (flags.IsSet("emitter-radius")) e->set_radius(v.emitter_radius);
  if (flags.IsSet("emitter-seed")) e->set_seed(v.emitter_seed);
  return absl::OkStatus();
}

// --domain-box X0,Y0[,Z0]:X1,Y1[,Z1]; z spans [-1, 1] when not given.
absl::Status BuildDomainBox(const SessionFlags& v, v1::Box* box) {
  absl::StatusOr<Bounds> b = ParseBounds("domain-box", v.domain_box);
  if (!b.ok()) return b.status();
  box->mutable_min()->set_x(b->min[0]);
  box->mutable_min()->set_y(b->min[1]);
  box->mutable_min()->set_z(b->given > 2 ? b->min[2] : -1);
  box->mutable_max()->set_x(b->max[0]);
  box->mutable_max()->set_y(b->max[1]);
  box->mutable_max()->set_z(b->given > 2 ? b->max[2] : 1);
  return absl::OkStatus();
}

absl::Status BuildConfig(const FlagSet& flags, const SessionFlags& v, v1::SessionConfig* c) {
  EDDY_RETURN_IF_ERROR(BuildField(flags, v.field, c->mutable_field()));
  if (!AnyFieldFlagSet(flags)) c->clear_field();
  if (flags.IsSet("particles")) c->set_particle_count(v.particles);
  for (const char* flag : {"emitter", "emitter-center", "emitter-half-extents", "emitter-radius",
                           "emitter-normal", "emitter-start", "emitter-end", "emitter-seed"}) {
    if (flags.IsSet(flag)) {
      EDDY_RETURN_IF_ERROR(BuildEmitter(flags, v, c->mutable_emitter()));
      break;
    }
  }
  if (flags.IsSet("dynamics")) {
    absl::StatusOr<v1::Dynamics> d = ParseDynamics("dynamics", v.dynamics);
    if (!d.ok()) return d.status();
    c->set_dynamics(*d);
  }
  if (flags.IsSet("response-time")) c->set_response_time(v.response_time);
  EDDY_RETURN_IF_ERROR(IfSet(flags, "gravity", v.gravity, ParseVec3, c->mutable_gravity()));
  if (flags.IsSet("integrator")) {
    absl::StatusOr<v1::Integrator> i = ParseIntegrator("integrator", v.integrator);
    if (!i.ok()) return i.status();
    c->set_integrator(*i);
  }
  if (flags.IsSet("dt")) c->set_dt(v.dt);
  if (flags.IsSet("domain")) {
    absl::StatusOr<v1::DomainPolicy> d = ParseDomain("domain", v.domain);
    if (!d.ok()) return d.status();
    c->set_domain(*d);
  }
  if (flags.IsSet("domain-box")) EDDY_RETURN_IF_ERROR(BuildDomainBox(v, c->mutable_domain_box()));
  if (flags.IsSet("lifetime")) c->set_lifetime(v.lifetime);
  if (flags.IsSet("precision")) {
    absl::StatusOr<v1::Precision> p = ParsePrecision("precision", v.precision);
    if (!p.ok()) return p.status();
    c->set_precision(*p);
  }
  if (flags.IsSet("state")) {
    absl::StatusOr<v1::RunState> s = ParseRunState("state", v.state);
    if (!s.ok()) return s.status();
    c->set_run_state(*s);
  }
  if (flags.IsSet("rate")) c->set_target_rate(v.rate);
  if (flags.IsSet("snapshot-every")) c->set_snapshot_every(v.snapshot_every);
  if (flags.IsSet("newton-tolerance")) c->set_newton_tolerance(v.newton_tolerance);
  if (flags.IsSet("newton-max-iterations")) {
    c->set_newton_max_iterations(v.newton_max_iterations);
  }
  return absl::OkStatus();
}

std::string StateText(const v1::Session& s) {
  switch (s.run_state()) {
    case v1::RUN_STATE_RUNNING:
      return absl::StrFormat("running (target %g steps/s, measured %.1f)", s.target_rate(),
                             s.measured_rate());
    case v1::RUN_STATE_AS_FAST_AS_POSSIBLE:
      return absl::StrFormat("fast (measured %.1f steps/s)", s.measured_rate());
    default:
      return RunStateName(s.run_state());
  }
}

// One line: where the session's durable copy stands (eddyd --state_dir).
std::string CheckpointText(const v1::CheckpointStatus& c) {
  if (!c.enabled()) return "off (eddyd runs without --state_dir)";
  std::string text =
      c.last_step() < 0
          ? std::string("none written yet")
          : absl::StrFormat("step %d (t = %.4g s), %.1f MB, %d written", c.last_step(),
                            c.last_time(), c.last_bytes() / 1e6, c.written());
  if (c.failures() > 0) absl::StrAppendFormat(&text, ", %d failed", c.failures());
  if (!c.last_error().empty()) absl::StrAppend(&text, "; last error: ", c.last_error());
  return text;
}

void PrintSession(std::ostream& out, const v1::Session& s) {
  const v1::SessionConfig& c = s.config();
  Table t;
  t.AddRow({"id", s.id()});
  t.AddRow({"state", StateText(s)});
  t.AddRow({"step", absl::StrCat(s.step())});
  t.AddRow({"time", absl::StrFormat("%.4g s", s.time())});
  t.AddRow({"field", DescribeField(c.field())});
  t.AddRow({"particles", absl::StrFormat("%d %s, %s emitter, %s domain", c.particle_count(),
                                         DynamicsName(c.dynamics()),
                                         EmitterName(c.emitter().kind()), DomainName(c.domain()))});
  t.AddRow(
      {"integrator", absl::StrFormat("%s, dt %g s, %s precision", IntegratorName(c.integrator()),
                                     c.dt(), PrecisionName(c.precision()))});
  const v1::Box& b = c.domain_box();
  t.AddRow(
      {"domain box", absl::StrFormat("[%g, %g] x [%g, %g] x [%g, %g]", b.min().x(), b.max().x(),
                                     b.min().y(), b.max().y(), b.min().z(), b.max().z())});
  t.AddRow({"snapshots",
            absl::StrFormat("%d published (every %d steps), %d viewers%s", s.snapshots_published(),
                            c.snapshot_every(), s.viewers(),
                            s.publish_backoff() > 1
                                ? absl::StrFormat("; behind its rate: publishing at 1/%d of the "
                                                  "viewers' rate",
                                                  s.publish_backoff())
                                : "")});
  t.AddRow({"respawned", absl::StrCat(s.respawned())});
  if (c.integrator() == v1::INTEGRATOR_BACKWARD_EULER ||
      c.integrator() == v1::INTEGRATOR_IMPLICIT_MIDPOINT) {
    t.AddRow({"newton failures", absl::StrCat(s.newton_failures())});
  }
  t.AddRow({"density CV", absl::StrFormat("%.4f (cells: %s)", s.density_cv(),
                                           c.field().dimension() == 2 ? "64^2" : "16^3")});
  t.AddRow({"state hash", absl::StrFormat("%016x", s.state_hash())});
  t.AddRow({"owner", s.owner()});
  t.AddRow({"checkpoint", CheckpointText(s.checkpoint())});
  t.Print(out);
}

// Sessions calls that name no session (create, list) go to any replica.
std::unique_ptr<v1::Sessions::Stub> Stub(CommandContext& ctx) {
  return v1::Sessions::NewStub(ctx.Channel());
}

// Calls about one session go to the replica that owns it.
std::unique_ptr<v1::Sessions::Stub> Stub(CommandContext& ctx, const std::string& id) {
  return v1::Sessions::NewStub(ctx.SessionChannel(id));
}

int PrintResult(CommandContext& ctx, const grpc::Status& status, const v1::Session& session) {
  if (!status.ok()) return ctx.RpcError(status);
  if (ctx.json()) {
    ctx.PrintJson(session);
  } else {
    PrintSession(ctx.out(), session);
  }
  return kExitOk;
}

int UpdateRunState(CommandContext& ctx, const Args& args, bool resume) {
  bool fast = false;
  FlagSet flags(resume ? "eddy session resume SESSION [flags]" : "eddy session pause SESSION",
                resume ? "Sets a session running again (at its target rate, or --fast)."
                       : "Pauses a session (it then steps only through 'eddy session step').");
  if (resume) flags.AddBool("fast", &fast, "run as fast as possible instead of at the target rate");
  std::string id;
  if (int code = ctx.ParseFlagsAndSession(flags, args, &id); code >= 0) return code;
  v1::UpdateSessionRequest request;
  request.set_id(id);
  request.set_run_state(!resume ? v1::RUN_STATE_PAUSED
                        : fast  ? v1::RUN_STATE_AS_FAST_AS_POSSIBLE
                                : v1::RUN_STATE_RUNNING);
  v1::Session session;
  grpc::Status status =
      ctx.Call(*Stub(ctx, id), &v1::Sessions::Stub::UpdateSession, request, &session);
  if (!status.ok()) return ctx.RpcError(status);
  if (ctx.json()) {
    ctx.PrintJson(session);
  } else {
    ctx.out() << session.id() << " " << StateText(session) << " at step " << session.step() << "\n";
  }
  return kExitOk;
}

}  // namespace

int RunSessionCreate(CommandContext& ctx, const Args& args) {
  SessionFlags v;
  FlagSet flags("eddy session create [flags]",
                "Creates a session and prints its id alone (id=$(eddy session create)); --json\n"
                "prints the whole Session. With no flags: 3D curl noise (4 octaves, f0 0.5),\n"
                "4096 tracers in a unit box, RK4 at dt 0.01 s, periodic [-2,2]^3, running at\n"
                "60 steps/s.");
  AddSessionFlags(flags, &v);
  if (int code = ctx.ParseFlagsOnly(flags, args); code >= 0) return code;
  v1::CreateSessionRequest request;
  if (absl::Status s = BuildConfig(flags, v, request.mutable_config()); !s.ok()) {
    return ctx.UsageError(flags, s);
  }
  v1::Session session;
  grpc::Status status = ctx.Call(*Stub(ctx), &v1::Sessions::Stub::CreateSession, request, &session);
  if (!status.ok()) return ctx.RpcError(status);
  if (ctx.json()) {
    ctx.PrintJson(session);
  } else {
    ctx.out() << session.id() << "\n";
  }
  return kExitOk;
}

int RunSessionList(CommandContext& ctx, const Args& args) {
  FlagSet flags("eddy session list [flags]", "Lists this replica's sessions.");
  if (int code = ctx.ParseFlagsOnly(flags, args); code >= 0) return code;
  v1::ListSessionsResponse response;
  grpc::Status status =
      ctx.Call(*Stub(ctx), &v1::Sessions::Stub::ListSessions, v1::ListSessionsRequest(), &response);
  if (!status.ok()) return ctx.RpcError(status);
  if (ctx.json()) {
    ctx.PrintJson(response);
    return kExitOk;
  }
  if (response.sessions().empty()) {
    ctx.out() << "no sessions\n";
    return kExitOk;
  }
  Table t;
  t.AddRow(
      {"ID", "STATE", "STEP", "TIME(s)", "PARTICLES", "INTEGRATOR", "RATE(steps/s)", "VIEWERS"});
  for (const v1::Session& s : response.sessions()) {
    t.AddRow({s.id(), RunStateName(s.run_state()), absl::StrCat(s.step()), FormatNumber(s.time()),
              absl::StrCat(s.config().particle_count()), IntegratorName(s.config().integrator()),
              FormatNumber(s.measured_rate(), 3), absl::StrCat(s.viewers())});
  }
  t.Print(ctx.out());
  return kExitOk;
}

int RunSessionGet(CommandContext& ctx, const Args& args) {
  FlagSet flags("eddy session get SESSION [flags]",
                "Shows a session's configuration (with defaults filled in) and state.");
  std::string id;
  if (int code = ctx.ParseFlagsAndSession(flags, args, &id); code >= 0) return code;
  v1::GetSessionRequest request;
  request.set_id(id);
  v1::Session session;
  return PrintResult(
      ctx, ctx.Call(*Stub(ctx, id), &v1::Sessions::Stub::GetSession, request, &session), session);
}

int RunSessionUpdate(CommandContext& ctx, const Args& args) {
  std::string state = "running";
  double rate = 60;
  double dt = 0.01;
  FieldFlags field;
  FlagSet flags("eddy session update SESSION [flags]",
                "Changes a session's run state, rate, dt or field (same dimension), from its\n"
                "next step; all or nothing. Field flags replace the whole field.");
  flags.AddString("state", &state, "running, paused, fast", "STATE", "unchanged");
  flags.AddDouble("rate", &rate, "target steps per second", "STEPS_PER_S", "unchanged");
  flags.AddDouble("dt", &dt, "time step", "SECONDS", "unchanged");
  AddFieldFlags(flags, &field);
  std::string id;
  if (int code = ctx.ParseFlagsAndSession(flags, args, &id); code >= 0) return code;
  v1::UpdateSessionRequest request;
  request.set_id(id);
  if (flags.IsSet("state")) {
    absl::StatusOr<v1::RunState> s = ParseRunState("state", state);
    if (!s.ok()) return ctx.UsageError(flags, s.status());
    request.set_run_state(*s);
  }
  if (flags.IsSet("rate")) request.set_target_rate(rate);
  if (flags.IsSet("dt")) request.set_dt(dt);
  if (AnyFieldFlagSet(flags)) {
    if (absl::Status s = BuildField(flags, field, request.mutable_field()); !s.ok()) {
      return ctx.UsageError(flags, s);
    }
    // Only --dimension: an explicit default curl term in that dimension.
    if (request.field().terms().empty()) {
      request.mutable_field()->add_terms()->set_kind(v1::FIELD_KIND_CURL_NOISE);
    }
  }
  if (!flags.IsSet("state") && !flags.IsSet("rate") && !flags.IsSet("dt") &&
      !AnyFieldFlagSet(flags)) {
    return ctx.UsageError(flags, "nothing to update: give --state, --rate, --dt or field flags");
  }
  v1::Session session;
  return PrintResult(
      ctx, ctx.Call(*Stub(ctx, id), &v1::Sessions::Stub::UpdateSession, request, &session),
      session);
}

int RunSessionStep(CommandContext& ctx, const Args& args) {
  int64_t steps = 1;
  FlagSet flags("eddy session step SESSION [flags]",
                "Runs steps now, whatever the run state, and shows the session after them.");
  flags.AddInt("steps", &steps, "steps to run, [1, 1e7]");
  std::string id;
  if (int code = ctx.ParseFlagsAndSession(flags, args, &id); code >= 0) return code;
  if (steps < 1) return ctx.UsageError(flags, absl::StrCat("--steps must be >= 1, got ", steps));
  v1::StepSessionRequest request;
  request.set_id(id);
  request.set_steps(steps);
  v1::Session session;
  return PrintResult(ctx,
                     ctx.CallWithProgress("stepping", *Stub(ctx, id),
                                          &v1::Sessions::Stub::StepSession, request, &session),
                     session);
}

int RunSessionPause(CommandContext& ctx, const Args& args) {
  return UpdateRunState(ctx, args, /*resume=*/false);
}

int RunSessionResume(CommandContext& ctx, const Args& args) {
  return UpdateRunState(ctx, args, /*resume=*/true);
}

int RunSessionDelete(CommandContext& ctx, const Args& args) {
  FlagSet flags("eddy session delete SESSION [flags]",
                "Deletes a session; its watchers' streams end with NOT_FOUND.");
  std::string id;
  if (int code = ctx.ParseFlagsAndSession(flags, args, &id); code >= 0) return code;
  v1::DeleteSessionRequest request;
  request.set_id(id);
  v1::DeleteSessionResponse response;
  grpc::Status status =
      ctx.Call(*Stub(ctx, id), &v1::Sessions::Stub::DeleteSession, request, &response);
  if (!status.ok()) return ctx.RpcError(status);
  if (ctx.json()) {
    ctx.PrintJson(response);
  } else {
    ctx.out() << "deleted " << id << "\n";
  }
  return kExitOk;
}

}  // namespace eddy::cli
