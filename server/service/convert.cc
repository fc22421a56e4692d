#include "server/service/convert.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "server/util/status.h"

namespace eddy::service {
namespace {

absl::Status UnknownEnum(const std::string& name, int value) {
  return absl::InvalidArgumentError(absl::StrCat(name, " = ", value, " is not a known value"));
}

bool IsSet(const v1::Vec3& v) { return v.x() != 0 || v.y() != 0 || v.z() != 0; }

}  // namespace

std::array<double, 3> FromProto(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

void ToProto(const std::array<double, 3>& a, v1::Vec3* v) {
  v->set_x(a[0]);
  v->set_y(a[1]);
  v->set_z(a[2]);
}

absl::StatusOr<Integrator> IntegratorFromProto(int value, const std::string& name,
                                               Integrator unspecified) {
  switch (value) {
    case v1::INTEGRATOR_UNSPECIFIED:
      return unspecified;
    case v1::INTEGRATOR_EULER:
      return Integrator::kForwardEuler;
    case v1::INTEGRATOR_BACKWARD_EULER:
      return Integrator::kBackwardEuler;
    case v1::INTEGRATOR_MIDPOINT:
      return Integrator::kMidpoint;
    case v1::INTEGRATOR_RK4:
      return Integrator::kRk4;
    case v1::INTEGRATOR_SYMPLECTIC_EULER:
      return Integrator::kSymplecticEuler;
    case v1::INTEGRATOR_LEAPFROG:
      return Integrator::kLeapfrog;
  }
  return UnknownEnum(name, value);
}

v1::Integrator IntegratorToProto(Integrator integrator) {
  switch (integrator) {
    case Integrator::kForwardEuler:
      return v1::INTEGRATOR_EULER;
    case Integrator::kBackwardEuler:
      return v1::INTEGRATOR_BACKWARD_EULER;
    case Integrator::kMidpoint:
      return v1::INTEGRATOR_MIDPOINT;
    case Integrator::kRk4:
      return v1::INTEGRATOR_RK4;
    case Integrator::kSymplecticEuler:
      return v1::INTEGRATOR_SYMPLECTIC_EULER;
    case Integrator::kLeapfrog:
      return v1::INTEGRATOR_LEAPFROG;
  }
  return v1::INTEGRATOR_UNSPECIFIED;
}

absl::StatusOr<FbmParams> FbmFromProto(const v1::FbmSpec& spec, const std::string& prefix) {
  FbmParams p;
  if (spec.has_octaves()) p.octaves = spec.octaves();
  if (spec.has_frequency()) p.frequency = spec.frequency();
  if (spec.has_lacunarity()) p.lacunarity = spec.lacunarity();
  switch (spec.spectrum()) {
    case v1::SPECTRUM_UNSPECIFIED:
    case v1::SPECTRUM_GAIN:
      p.spectrum = Spectrum::kGain;
      break;
    case v1::SPECTRUM_POWER_LAW:
      p.spectrum = Spectrum::kPowerLaw;
      break;
    default:
      return UnknownEnum(prefix + "spectrum", spec.spectrum());
  }
  switch (spec.fade()) {
    case v1::NOISE_FADE_UNSPECIFIED:
    case v1::NOISE_FADE_QUINTIC: p.fade = NoiseFade::kQuintic; break;
    case v1::NOISE_FADE_NONIC: p.fade = NoiseFade::kNonic; break;
    default: return UnknownEnum(prefix + "fade", spec.fade());
  }
  if (spec.has_gain()) p.gain = spec.gain();
  if (spec.has_exponent()) p.exponent = spec.exponent();
  if (spec.has_amplitude()) p.amplitude = spec.amplitude();
  p.band_weights.assign(spec.band_weights().begin(), spec.band_weights().end());
  const v1::TurbulenceRegion& r = spec.region();
  p.region.enabled = r.enabled();
  if (r.enabled()) {
    p.region.center = FromProto(r.center());
    p.region.radius = r.radius();
    p.region.falloff = r.falloff();
    p.region.band_gain.assign(r.band_gain().begin(), r.band_gain().end());
    if (r.has_gain_inside()) p.region.gain_inside = r.gain_inside();
  }
  EDDY_RETURN_IF_ERROR(ValidateFbmParams(p, prefix));
  return p;
}

absl::StatusOr<CurlNoiseParams> CurlNoiseFromProto(const v1::CurlNoiseSpec& spec, int dimension,
                                                   const std::string& prefix) {
  CurlNoiseParams c;
  c.seed = spec.seed();
  EDDY_ASSIGN_OR_RETURN(c.fbm, FbmFromProto(spec.fbm(), prefix + "fbm."));
  c.time_scale = spec.time_scale();
  if (spec.obstacles().has_influence()) c.obstacles.influence = spec.obstacles().influence();
  for (int i = 0; i < spec.obstacles().shapes_size(); ++i) {
    const v1::Shape& s = spec.obstacles().shapes(i);
    Shape shape;
    switch (s.kind()) {
      case v1::SHAPE_KIND_SPHERE:
        shape.kind = ShapeKind::kSphere;
        break;
      case v1::SHAPE_KIND_BOX:
        shape.kind = ShapeKind::kBox;
        break;
      case v1::SHAPE_KIND_PLANE:
        shape.kind = ShapeKind::kPlane;
        break;
      default:
        return UnknownEnum(absl::StrCat(prefix, "obstacles.shapes[", i, "].kind"), s.kind());
    }
    shape.center = FromProto(s.center());
    shape.radius = s.radius();
    shape.half_extents = FromProto(s.half_extents());
    shape.normal = FromProto(s.normal());
    shape.offset = s.offset();
    c.obstacles.shapes.push_back(shape);
  }
  EDDY_RETURN_IF_ERROR(ValidateCurlNoiseParams(c, dimension, prefix));
  return c;
}

absl::StatusOr<FieldParams> FieldFromProto(const v1::FieldSpec& spec, const std::string& prefix) {
  FieldParams p;
  p.dimension = spec.has_dimension() ? spec.dimension() : 3;
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "dimension", p.dimension, 2, 3));
  if (spec.terms_size() > kMaxFieldTerms) {
    return absl::InvalidArgumentError(absl::StrCat(prefix, "terms has ", spec.terms_size(),
                                                   " entries; at most ", kMaxFieldTerms,
                                                   " are allowed"));
  }
  if (spec.terms_size() == 0) {
    CurlNoiseParams curl;
    curl.fbm.frequency = 0.5;
    p.terms.push_back(FieldTerm::CurlNoise(curl));
  }
  for (int i = 0; i < spec.terms_size(); ++i) {
    const v1::FieldTerm& t = spec.terms(i);
    const std::string tp = absl::StrCat(prefix, "terms[", i, "].");
    FieldTerm term;
    switch (t.kind()) {
      case v1::FIELD_KIND_CURL_NOISE: {
        term.kind = FieldKind::kCurlNoise;
        EDDY_ASSIGN_OR_RETURN(term.curl, CurlNoiseFromProto(t.curl(), p.dimension, tp + "curl."));
        break;
      }
      case v1::FIELD_KIND_UNIFORM:
        term.kind = FieldKind::kUniform;
        break;
      case v1::FIELD_KIND_ROTATION:
        term.kind = FieldKind::kRotation;
        break;
      case v1::FIELD_KIND_POINT_VORTEX:
        term.kind = FieldKind::kPointVortex;
        break;
      default:
        return UnknownEnum(tp + "kind", t.kind());
    }
    term.velocity = FromProto(t.velocity());
    term.center = FromProto(t.center());
    if (IsSet(t.axis())) term.axis = FromProto(t.axis());
    if (t.has_rate()) term.rate = t.rate();
    if (t.has_circulation()) term.circulation = t.circulation();
    if (t.has_core_radius()) term.core_radius = t.core_radius();
    p.terms.push_back(term);
  }
  EDDY_RETURN_IF_ERROR(ValidateFieldParams(p, prefix));
  return p;
}

void ToProto(const FieldParams& params, v1::FieldSpec* spec) {
  spec->Clear();
  spec->set_dimension(params.dimension);
  for (const FieldTerm& t : params.terms) {
    v1::FieldTerm* out = spec->add_terms();
    switch (t.kind) {
      case FieldKind::kCurlNoise: {
        out->set_kind(v1::FIELD_KIND_CURL_NOISE);
        v1::CurlNoiseSpec* c = out->mutable_curl();
        c->set_seed(t.curl.seed);
        c->set_time_scale(t.curl.time_scale);
        v1::FbmSpec* f = c->mutable_fbm();
        const FbmParams& fp = t.curl.fbm;
        f->set_octaves(fp.octaves);
        f->set_frequency(fp.frequency);
        f->set_lacunarity(fp.lacunarity);
        f->set_spectrum(fp.spectrum == Spectrum::kPowerLaw ? v1::SPECTRUM_POWER_LAW
                                                           : v1::SPECTRUM_GAIN);
        f->set_gain(fp.gain);
        f->set_exponent(fp.exponent);
        f->set_amplitude(fp.amplitude);
        f->set_fade(fp.fade == NoiseFade::kNonic ? v1::NOISE_FADE_NONIC : v1::NOISE_FADE_QUINTIC);
        for (double w : fp.band_weights) f->add_band_weights(w);
        if (fp.region.enabled) {
          v1::TurbulenceRegion* r = f->mutable_region();
          r->set_enabled(true);
          ToProto(fp.region.center, r->mutable_center());
          r->set_radius(fp.region.radius);
          r->set_falloff(fp.region.falloff);
          for (double g : fp.region.band_gain) r->add_band_gain(g);
          r->set_gain_inside(fp.region.gain_inside);
        }
        v1::Obstacles* o = c->mutable_obstacles();
        o->set_influence(t.curl.obstacles.influence);
        for (const Shape& s : t.curl.obstacles.shapes) {
          v1::Shape* so = o->add_shapes();
          so->set_kind(s.kind == ShapeKind::kSphere ? v1::SHAPE_KIND_SPHERE
                       : s.kind == ShapeKind::kBox  ? v1::SHAPE_KIND_BOX
                                                    : v1::SHAPE_KIND_PLANE);
          ToProto(s.center, so->mutable_center());
          so->set_radius(s.radius);
          ToProto(s.half_extents, so->mutable_half_extents());
          ToProto(s.normal, so->mutable_normal());
          so->set_offset(s.offset);
        }
        break;
      }
      case FieldKind::kUniform:
        out->set_kind(v1::FIELD_KIND_UNIFORM);
        ToProto(t.velocity, out->mutable_velocity());
        break;
      case FieldKind::kRotation:
        out->set_kind(v1::FIELD_KIND_ROTATION);
        ToProto(t.center, out->mutable_center());
        ToProto(t.axis, out->mutable_axis());
        out->set_rate(t.rate);
        break;
      case FieldKind::kPointVortex:
        out->set_kind(v1::FIELD_KIND_POINT_VORTEX);
        ToProto(t.center, out->mutable_center());
        ToProto(t.axis, out->mutable_axis());
        out->set_circulation(t.circulation);
        out->set_core_radius(t.core_radius);
        break;
    }
  }
}

absl::Status CheckRunState(int value, const std::string& name) {
  switch (value) {
    case v1::RUN_STATE_PAUSED:
    case v1::RUN_STATE_RUNNING:
    case v1::RUN_STATE_AS_FAST_AS_POSSIBLE:
      return absl::OkStatus();
  }
  return UnknownEnum(name, value);
}

absl::StatusOr<SimulationConfig> SimulationConfigFromProto(const v1::SessionConfig& config,
                                                           const ServerLimits& limits,
                                                           RunSettings* run) {
  SimulationConfig c = DefaultSimulationConfig();
  EDDY_ASSIGN_OR_RETURN(c.field, FieldFromProto(config.field(), "config.field."));
  ParticleParams& p = c.particles;
  if (config.has_particle_count()) {
    p.count = config.particle_count();
    EDDY_RETURN_IF_ERROR(
        CheckIntRange("config.particle_count", p.count, 1, kMaxParticlesPerSystem));
  }
  if (p.count > limits.max_particles) {
    return LimitExceeded("config.particle_count", p.count, limits.max_particles, "max_particles");
  }
  const v1::Emitter& e = config.emitter();
  switch (e.kind()) {
    case v1::EMITTER_KIND_UNSPECIFIED:
    case v1::EMITTER_KIND_BOX:
      p.emitter.kind = EmitterKind::kBox;
      break;
    case v1::EMITTER_KIND_SPHERE:
      p.emitter.kind = EmitterKind::kSphere;
      break;
    case v1::EMITTER_KIND_DISK:
      p.emitter.kind = EmitterKind::kDisk;
      break;
    case v1::EMITTER_KIND_LINE:
      p.emitter.kind = EmitterKind::kLine;
      break;
    case v1::EMITTER_KIND_GRID:
      p.emitter.kind = EmitterKind::kGrid;
      break;
    default:
      return UnknownEnum("config.emitter.kind", e.kind());
  }
  p.emitter.center = FromProto(e.center());
  if (e.has_half_extents()) p.emitter.half_extents = FromProto(e.half_extents());
  if (e.has_radius()) p.emitter.radius = e.radius();
  if (IsSet(e.normal())) p.emitter.normal = FromProto(e.normal());
  if (e.has_start()) p.emitter.start = FromProto(e.start());
  if (e.has_end()) p.emitter.end = FromProto(e.end());
  if (e.has_seed()) p.emitter.seed = e.seed();
  switch (config.dynamics()) {
    case v1::DYNAMICS_UNSPECIFIED:
    case v1::DYNAMICS_ADVECTION:
      p.dynamics = Dynamics::kAdvection;
      break;
    case v1::DYNAMICS_INERTIAL:
      p.dynamics = Dynamics::kInertial;
      break;
    default:
      return UnknownEnum("config.dynamics", config.dynamics());
  }
  if (config.has_response_time()) p.response_time = config.response_time();
  p.gravity = FromProto(config.gravity());
  EDDY_ASSIGN_OR_RETURN(p.integrator, IntegratorFromProto(config.integrator(), "config.integrator",
                                                          Integrator::kRk4));
  if (config.has_dt()) {
    p.dt = config.dt();
    EDDY_RETURN_IF_ERROR(CheckRange("config.dt", p.dt, 0, 1e3, Interval::kOpenClosed));
  }
  switch (config.domain()) {
    case v1::DOMAIN_POLICY_UNSPECIFIED:
    case v1::DOMAIN_POLICY_PERIODIC:
      p.domain = DomainPolicy::kPeriodic;
      break;
    case v1::DOMAIN_POLICY_NONE:
      p.domain = DomainPolicy::kNone;
      break;
    case v1::DOMAIN_POLICY_RESPAWN:
      p.domain = DomainPolicy::kRespawn;
      break;
    default:
      return UnknownEnum("config.domain", config.domain());
  }
  if (config.has_domain_box()) {
    p.domain_min = FromProto(config.domain_box().min());
    p.domain_max = FromProto(config.domain_box().max());
  }
  if (config.has_lifetime()) p.lifetime = config.lifetime();
  if (config.has_newton_tolerance()) p.newton.tolerance = config.newton_tolerance();
  if (config.has_newton_max_iterations()) p.newton.max_iterations = config.newton_max_iterations();
  switch (config.precision()) {
    case v1::PRECISION_UNSPECIFIED:
    case v1::PRECISION_FLOAT:
      c.precision = Precision::kFloat;
      break;
    case v1::PRECISION_DOUBLE:
      c.precision = Precision::kDouble;
      break;
    default:
      return UnknownEnum("config.precision", config.precision());
  }
  EDDY_RETURN_IF_ERROR(ValidateParticleParams(p, c.field.dimension, "config."));
  EDDY_RETURN_IF_ERROR(ValidateSimulationConfig(c));

  RunSettings r;
  if (config.run_state() != v1::RUN_STATE_UNSPECIFIED) {
    EDDY_RETURN_IF_ERROR(CheckRunState(config.run_state(), "config.run_state"));
    r.run_state = config.run_state();
  }
  if (config.has_target_rate()) {
    r.target_rate = config.target_rate();
    EDDY_RETURN_IF_ERROR(
        CheckRange("config.target_rate", r.target_rate, 0, 1e6, Interval::kOpenClosed));
  }
  if (config.has_snapshot_every()) {
    r.snapshot_every = config.snapshot_every();
    EDDY_RETURN_IF_ERROR(CheckIntRange("config.snapshot_every", r.snapshot_every, 1, 1000000));
  }
  *run = r;
  return c;
}

void ToProto(const SimulationConfig& c, const RunSettings& run, v1::SessionConfig* out) {
  out->Clear();
  ToProto(c.field, out->mutable_field());
  const ParticleParams& p = c.particles;
  out->set_particle_count(p.count);
  v1::Emitter* e = out->mutable_emitter();
  static constexpr v1::EmitterKind kEmitters[] = {v1::EMITTER_KIND_BOX, v1::EMITTER_KIND_SPHERE,
                                                  v1::EMITTER_KIND_DISK, v1::EMITTER_KIND_LINE,
                                                  v1::EMITTER_KIND_GRID};
  e->set_kind(kEmitters[static_cast<int>(p.emitter.kind)]);
  ToProto(p.emitter.center, e->mutable_center());
  ToProto(p.emitter.half_extents, e->mutable_half_extents());
  e->set_radius(p.emitter.radius);
  ToProto(p.emitter.normal, e->mutable_normal());
  ToProto(p.emitter.start, e->mutable_start());
  ToProto(p.emitter.end, e->mutable_end());
  e->set_seed(p.emitter.seed);
  out->set_dynamics(p.dynamics == Dynamics::kInertial ? v1::DYNAMICS_INERTIAL
                                                      : v1::DYNAMICS_ADVECTION);
  out->set_response_time(p.response_time);
  ToProto(p.gravity, out->mutable_gravity());
  out->set_integrator(IntegratorToProto(p.integrator));
  out->set_dt(p.dt);
  out->set_domain(p.domain == DomainPolicy::kNone      ? v1::DOMAIN_POLICY_NONE
                  : p.domain == DomainPolicy::kRespawn ? v1::DOMAIN_POLICY_RESPAWN
                                                       : v1::DOMAIN_POLICY_PERIODIC);
  ToProto(p.domain_min, out->mutable_domain_box()->mutable_min());
  ToProto(p.domain_max, out->mutable_domain_box()->mutable_max());
  out->set_lifetime(p.lifetime);
  out->set_precision(c.precision == Precision::kDouble ? v1::PRECISION_DOUBLE
                                                       : v1::PRECISION_FLOAT);
  out->set_snapshot_every(run.snapshot_every);
  out->set_newton_tolerance(p.newton.tolerance);
  out->set_newton_max_iterations(p.newton.max_iterations);
  out->set_run_state(run.run_state);
  out->set_target_rate(run.target_rate);
}

bool CallWatch::Interrupted() {
  if (reason_ != absl::StatusCode::kOk) return true;
  // A call past its deadline is also cancelled by gRPC: test the deadline
  // first so that the more specific code wins.
  if (std::chrono::system_clock::now() >= context_.deadline()) {
    reason_ = absl::StatusCode::kDeadlineExceeded;
  } else if (context_.IsCancelled()) {
    reason_ = absl::StatusCode::kCancelled;
  }
  return reason_ != absl::StatusCode::kOk;
}

absl::Status CallWatch::status(const std::string& what) const {
  switch (reason_) {
    case absl::StatusCode::kDeadlineExceeded:
      return absl::DeadlineExceededError(
          absl::StrCat(what, ": the deadline passed; stopped early"));
    case absl::StatusCode::kCancelled:
      return absl::CancelledError(absl::StrCat(what, ": the call was cancelled"));
    default:
      return absl::OkStatus();
  }
}

}  // namespace eddy::service
