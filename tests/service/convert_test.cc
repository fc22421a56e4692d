// The service's conversions, without a server: defaults, enum tables, the
// finite-number rule, and the response-size estimates.

#include <cmath>
#include <limits>
#include <string>

#include "eddy/v1/fields.pb.h"
#include "eddy/v1/sessions.pb.h"
#include "gtest/gtest.h"
#include "server/service/convert_fields.h"
#include "server/service/convert_sessions.h"
#include "server/service/convert_studies.h"
#include "server/service/convert_types.h"
#include "server/service/request_checks.h"

namespace eddy::service {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------
// Defaults: one source.

TEST(ConvertSessions, EmptyConfigIsExactlyTheDocumentedDefaults) {
  RunSettings run;
  const absl::StatusOr<SimulationConfig> c =
      SimulationConfigFromProto(v1::SessionConfig(), ServerLimits(), &run);
  ASSERT_TRUE(c.ok()) << c.status();
  // The same config as the core's default, field by field (through the
  // proto, which carries every field).
  v1::SessionConfig from_request, from_core;
  ToProto(*c, run, &from_request);
  ToProto(DefaultSimulationConfig(), RunSettings(), &from_core);
  EXPECT_EQ(from_request.SerializeAsString(), from_core.SerializeAsString());
  // ... and that default is what sessions.proto documents.
  const ParticleParams& p = c->particles;
  EXPECT_EQ(p.count, 4096);
  EXPECT_EQ(p.integrator, Integrator::kRk4);
  EXPECT_EQ(p.dt, 0.01);
  EXPECT_EQ(p.domain, DomainPolicy::kPeriodic);
  EXPECT_EQ(p.domain_min, (std::array<double, 3>{-2, -2, -2}));
  EXPECT_EQ(p.domain_max, (std::array<double, 3>{2, 2, 2}));
  EXPECT_EQ(p.emitter.kind, EmitterKind::kBox);
  EXPECT_EQ(p.emitter.half_extents, (std::array<double, 3>{1, 1, 1}));
  EXPECT_EQ(p.dynamics, Dynamics::kAdvection);
  EXPECT_EQ(c->precision, Precision::kFloat);
  ASSERT_EQ(c->field.dimension, 3);
  ASSERT_EQ(c->field.terms.size(), 1u);
  EXPECT_EQ(c->field.terms[0].kind, FieldKind::kCurlNoise);
  EXPECT_EQ(c->field.terms[0].curl.fbm.octaves, 4);
  EXPECT_EQ(c->field.terms[0].curl.fbm.frequency, kDefaultFieldFrequency);
  EXPECT_EQ(kDefaultFieldFrequency, 0.5);
  EXPECT_EQ(run.run_state, v1::RUN_STATE_RUNNING);
  EXPECT_EQ(run.target_rate, 60);
  EXPECT_EQ(run.snapshot_every, 1);
}

TEST(ConvertTypes, EmptyFieldSpecIsTheDefaultFieldInEitherDimension) {
  for (int d : {2, 3}) {
    v1::FieldSpec spec;
    spec.set_dimension(d);
    const absl::StatusOr<FieldParams> f = FieldFromProto(spec, "field.");
    ASSERT_TRUE(f.ok()) << f.status();
    v1::FieldSpec a, b;
    ToProto(*f, &a);
    ToProto(DefaultFieldParams(d), &b);
    EXPECT_EQ(a.SerializeAsString(), b.SerializeAsString());
  }
  // An FbmSpec's own unset frequency is FbmParams' default, 1.
  const absl::StatusOr<FbmParams> fbm = FbmFromProto(v1::FbmSpec(), "fbm.");
  ASSERT_TRUE(fbm.ok());
  EXPECT_EQ(fbm->frequency, 1);
}

TEST(ConvertTypes, NoiseVectorTermAndCubicFadeRoundTrip) {
  // A noise vector term takes its parameters from `curl`, like a curl-noise
  // term; the fade is carried both ways.
  v1::FieldSpec spec;
  spec.set_dimension(2);
  v1::FieldTerm* t = spec.add_terms();
  t->set_kind(v1::FIELD_KIND_NOISE_VECTOR);
  t->mutable_curl()->set_seed(17);
  t->mutable_curl()->set_time_scale(3);
  t->mutable_curl()->mutable_fbm()->set_octaves(2);
  t->mutable_curl()->mutable_fbm()->set_fade(v1::NOISE_FADE_CUBIC);
  v1::Shape* shape = t->mutable_curl()->mutable_obstacles()->add_shapes();
  shape->set_kind(v1::SHAPE_KIND_SPHERE);
  shape->set_radius(0.5);
  const absl::StatusOr<FieldParams> f = FieldFromProto(spec, "field.");
  ASSERT_TRUE(f.ok()) << f.status();
  ASSERT_EQ(f->terms.size(), 1u);
  EXPECT_EQ(f->terms[0].kind, FieldKind::kNoiseVector);
  EXPECT_EQ(f->terms[0].curl.seed, 17u);
  EXPECT_EQ(f->terms[0].curl.time_scale, 3);
  EXPECT_EQ(f->terms[0].curl.fbm.octaves, 2);
  EXPECT_EQ(f->terms[0].curl.fbm.fade, NoiseFade::kCubic);
  ASSERT_EQ(f->terms[0].curl.obstacles.shapes.size(), 1u);
  EXPECT_FALSE(IsDivergenceFree(*f));
  v1::FieldSpec back;
  ToProto(*f, &back);
  EXPECT_EQ(back.terms(0).kind(), v1::FIELD_KIND_NOISE_VECTOR);
  EXPECT_EQ(back.terms(0).curl().fbm().fade(), v1::NOISE_FADE_CUBIC);
  const absl::StatusOr<FieldParams> again = FieldFromProto(back, "field.");
  ASSERT_TRUE(again.ok()) << again.status();
  v1::FieldSpec twice;
  ToProto(*again, &twice);
  EXPECT_EQ(twice.SerializeAsString(), back.SerializeAsString());
  // Bad noise parameters of the term are named under `curl`.
  t->mutable_curl()->mutable_fbm()->set_fade(static_cast<v1::NoiseFade>(9));
  const absl::Status bad = FieldFromProto(spec, "field.").status();
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find("field.terms[0].curl.fbm.fade = 9"), std::string::npos) << bad;
}

TEST(ConvertFields, EmptyLicRequestUsesTheCoreDefaultsAndIsCheap) {
  const absl::StatusOr<LicQuery> q = LicQueryFromProto(v1::RenderLicRequest(), ServerLimits());
  ASSERT_TRUE(q.ok()) << q.status();
  const LicParams defaults;
  EXPECT_EQ(q->params.width, defaults.width);
  EXPECT_EQ(q->params.height, defaults.height);
  EXPECT_EQ(q->params.half_length, defaults.half_length);
  EXPECT_EQ(q->params.step, defaults.step);
  EXPECT_EQ(q->params.min, defaults.min);
  // Issue 9, defect 9: the empty request took 59 CPU-s (512^2 pixels, 80
  // steps each). Now 256^2 * 20 steps.
  EXPECT_EQ(LicSteps(q->params), 256 * 256 * 20);
}

TEST(ConvertFields, AShortLicLengthWithoutAStepTakesOneStep) {
  v1::RenderLicRequest request;
  request.set_length(0.25);
  const absl::StatusOr<LicQuery> q = LicQueryFromProto(request, ServerLimits());
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_EQ(q->params.step, 0.25);
  request.set_step(0.5);  // given and longer than the length: refused, naming it
  EXPECT_NE(LicQueryFromProto(request, ServerLimits()).status().message().find("step = 0.5"),
            std::string::npos);
}

TEST(ConvertFields, LicOverMaxLicStepsIsRejectedBeforeWork) {
  v1::RenderLicRequest request;
  request.set_width(4096);
  request.set_height(4096);
  request.set_length(100);
  ServerLimits limits;
  limits.max_samples = int64_t{1} << 30;
  limits.max_message_bytes = 1 << 30;
  const absl::StatusOr<LicQuery> q = LicQueryFromProto(request, limits);
  EXPECT_EQ(q.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(q.status().message().find("--max_lic_steps"), std::string::npos) << q.status();
}

// ---------------------------------------------------------------------------
// Enum tables: every proto value but UNSPECIFIED once, both ways.

template <typename Proto, typename Core, size_t N>
void ExpectCompleteTable(const EnumPair<Proto, Core> (&table)[N],
                         const google::protobuf::EnumDescriptor* descriptor) {
  SCOPED_TRACE(descriptor->full_name());
  ASSERT_EQ(static_cast<int>(N), descriptor->value_count() - 1);
  for (int i = 0; i < descriptor->value_count(); ++i) {
    const int number = descriptor->value(i)->number();
    if (number == 0) continue;
    const absl::StatusOr<Core> core = EnumFromProto(table, number, "x", std::nullopt);
    ASSERT_TRUE(core.ok()) << descriptor->value(i)->name();
    EXPECT_EQ(static_cast<int>(EnumToProto(table, *core)), number);
  }
  for (size_t i = 0; i < N; ++i) {
    for (size_t j = i + 1; j < N; ++j) EXPECT_NE(table[i].core, table[j].core);
  }
  const absl::StatusOr<Core> unknown = EnumFromProto(table, 999, "x", std::nullopt);
  EXPECT_EQ(unknown.status().message(), "x = 999 is not a known value");
  const absl::StatusOr<Core> unset = EnumFromProto(table, 0, "x", std::nullopt);
  EXPECT_EQ(unset.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(EnumTable, EveryTableCoversItsProtoEnum) {
  ExpectCompleteTable(kIntegratorTable, v1::Integrator_descriptor());
  ExpectCompleteTable(kPrecisionTable, v1::Precision_descriptor());
  ExpectCompleteTable(kSpectrumTable, v1::Spectrum_descriptor());
  ExpectCompleteTable(kNoiseFadeTable, v1::NoiseFade_descriptor());
  ExpectCompleteTable(kShapeKindTable, v1::ShapeKind_descriptor());
  ExpectCompleteTable(kFieldKindTable, v1::FieldKind_descriptor());
  ExpectCompleteTable(kDynamicsTable, v1::Dynamics_descriptor());
  ExpectCompleteTable(kEmitterKindTable, v1::EmitterKind_descriptor());
  ExpectCompleteTable(kDomainPolicyTable, v1::DomainPolicy_descriptor());
  ExpectCompleteTable(kNoiseKindTable, v1::NoiseKind_descriptor());
  ExpectCompleteTable(kLicKernelTable, v1::LicKernel_descriptor());
  ExpectCompleteTable(kStudyProblemTable, v1::StudyProblem_descriptor());
  ExpectCompleteTable(kStudyReferenceTable, v1::StudyReference_descriptor());
  ExpectCompleteTable(kRegimeTable, v1::Regime_descriptor());
}

// ---------------------------------------------------------------------------
// Issue 9, defect 2: non-finite numbers in fields the chosen kind does not
// use were stored and echoed. Every one is INVALID_ARGUMENT naming it.

// A sphere obstacle of a new curl-noise term of `config`.
v1::Shape* AddSphereObstacle(v1::SessionConfig* config) {
  v1::FieldTerm* t = config->mutable_field()->add_terms();
  t->set_kind(v1::FIELD_KIND_CURL_NOISE);
  v1::Shape* s = t->mutable_curl()->mutable_obstacles()->add_shapes();
  s->set_kind(v1::SHAPE_KIND_SPHERE);
  s->set_radius(0.5);
  return s;
}

absl::Status ConfigStatus(const v1::SessionConfig& config) {
  RunSettings run;
  return SimulationConfigFromProto(config, ServerLimits(), &run).status();
}

TEST(ConvertSessions, NonFiniteNumbersInUnusedFieldsAreRejectedByName) {
  struct Case {
    std::string field;
    void (*set)(v1::SessionConfig*);
  };
  const Case cases[] = {
      {"config.emitter.normal.x",
       [](v1::SessionConfig* c) {
         c->mutable_emitter()->set_kind(v1::EMITTER_KIND_SPHERE);
         c->mutable_emitter()->mutable_normal()->set_x(kNan);
       }},
      {"config.emitter.start.y",
       [](auto* c) { c->mutable_emitter()->mutable_start()->set_y(kInf); }},
      {"config.emitter.end.z", [](auto* c) { c->mutable_emitter()->mutable_end()->set_z(-kInf); }},
      {"config.emitter.half_extents.x",
       [](v1::SessionConfig* c) {
         c->mutable_emitter()->set_kind(v1::EMITTER_KIND_LINE);
         c->mutable_emitter()->mutable_half_extents()->set_x(kNan);
       }},
      {"config.field.terms[0].curl.obstacles.shapes[0].half_extents.y",
       [](v1::SessionConfig* c) { AddSphereObstacle(c)->mutable_half_extents()->set_y(kNan); }},
      {"config.field.terms[0].curl.obstacles.shapes[0].offset",
       [](v1::SessionConfig* c) { AddSphereObstacle(c)->set_offset(kInf); }},
      {"config.field.terms[0].curl.fbm.exponent",
       [](v1::SessionConfig* c) {
         v1::FieldTerm* t = c->mutable_field()->add_terms();
         t->set_kind(v1::FIELD_KIND_CURL_NOISE);
         t->mutable_curl()->mutable_fbm()->set_spectrum(v1::SPECTRUM_GAIN);
         t->mutable_curl()->mutable_fbm()->set_exponent(kNan);
       }},
      {"config.field.terms[0].curl.fbm.region.radius",
       [](v1::SessionConfig* c) {
         v1::FieldTerm* t = c->mutable_field()->add_terms();
         t->set_kind(v1::FIELD_KIND_CURL_NOISE);
         t->mutable_curl()->mutable_fbm()->mutable_region()->set_radius(kNan);  // not enabled
       }},
      {"config.field.terms[0].curl.fbm.band_weights[1]",
       [](v1::SessionConfig* c) {
         v1::FieldTerm* t = c->mutable_field()->add_terms();
         t->set_kind(v1::FIELD_KIND_CURL_NOISE);
         for (double w : {1.0, kNan, 1.0, 1.0})
           t->mutable_curl()->mutable_fbm()->add_band_weights(w);
       }},
      {"config.field.terms[0].curl.time_scale",
       [](v1::SessionConfig* c) {
         v1::FieldTerm* t = c->mutable_field()->add_terms();
         t->set_kind(v1::FIELD_KIND_UNIFORM);  // curl unused by a uniform term
         t->mutable_curl()->set_time_scale(kNan);
       }},
      {"config.gravity.x", [](auto* c) { c->mutable_gravity()->set_x(kNan); }},  // advection
      {"config.response_time", [](auto* c) { c->set_response_time(kInf); }},     // advection
      {"config.field.terms[0].velocity.z",
       [](v1::SessionConfig* c) {
         c->mutable_field()->set_dimension(2);  // z of a 2D vector
         v1::FieldTerm* t = c->mutable_field()->add_terms();
         t->set_kind(v1::FIELD_KIND_UNIFORM);
         t->mutable_velocity()->set_z(kNan);
       }},
      {"config.domain_box.min.z",
       [](v1::SessionConfig* c) {
         c->mutable_field()->set_dimension(2);
         c->mutable_domain_box()->mutable_min()->set_x(-1);
         c->mutable_domain_box()->mutable_min()->set_z(kNan);
       }},
  };
  for (const Case& c : cases) {
    v1::SessionConfig config;
    c.set(&config);
    const absl::Status s = ConfigStatus(config);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.field << ": " << s;
    EXPECT_NE(s.message().find(c.field + " = "), std::string::npos) << c.field << ": " << s;
    EXPECT_NE(s.message().find("must be finite"), std::string::npos) << s;
  }
}

TEST(RequestChecks, FiniteNumbersPassAndRepeatedFieldsAreIndexed) {
  v1::SampleNoiseRequest request;
  request.mutable_points()->set_dimension(3);
  for (double x : {0.0, 1e300, -1e300}) request.mutable_points()->add_coords(x);
  EXPECT_TRUE(CheckFiniteNumbers(request, "").ok());
  request.mutable_points()->add_coords(kNan);
  EXPECT_EQ(CheckFiniteNumbers(request, "").message(), "points.coords[3] = nan must be finite");
}

// ---------------------------------------------------------------------------
// Issue 9, defect 1: a subnormal time_scale passed and made velocity NaN.

TEST(ConvertTypes, TimeScaleIsZeroOrAtLeastTheDocumentedMinimum) {
  auto status = [](double tau) {
    v1::CurlNoiseSpec spec;
    spec.set_time_scale(tau);
    return CurlNoiseFromProto(spec, 3, "curl.").status();
  };
  EXPECT_TRUE(status(0).ok());
  EXPECT_TRUE(status(kMinTimeScale).ok());
  EXPECT_TRUE(status(kMaxTimeScale).ok());
  for (double bad : {5e-324, 1e-300, std::nextafter(kMinTimeScale, 0.0), -1e-3, 2e6}) {
    const absl::Status s = status(bad);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find("curl.time_scale"), std::string::npos) << s;
  }
}

// ---------------------------------------------------------------------------
// Issue 9, defect 5: the size check ignored protobuf's framing, so a
// 2048 x 2048 2D velocity grid passed, worked 1.2 CPU-s, then failed to send.

TEST(ConvertFields, ResponseSizeEstimatesBoundTheEncodedSizeFromAbove) {
  for (int64_t count : {1, 2, 15, 16, 127, 128, 1000, 16384, 100000}) {
    for (int d : {2, 3, 4}) {
      v1::SampleVelocityResponse r;
      r.set_dimension(d);
      r.set_count(count);
      for (int k = 0; k < d; ++k) r.add_grid_counts(4294967295u);
      for (int64_t i = 0; i < count * d; ++i) r.add_velocities(1.0);
      for (int64_t i = 0; i < count * d * d; ++i) r.add_jacobians(1.0);
      for (int64_t i = 0; i < count; ++i) r.add_divergence(1.0);
      const int64_t actual = static_cast<int64_t>(r.ByteSizeLong());
      const int64_t estimate = EncodedSampleResponseBytes(count, 3, d + d * d + 1);
      EXPECT_GE(estimate, actual) << count << " samples, " << d << "D";
      EXPECT_LE(estimate, actual + 64) << "not needlessly pessimistic";
    }
    v1::RenderLicResponse lic;
    lic.set_width(4294967295u);
    lic.set_height(4294967295u);
    lic.set_gray(std::string(count, 'x'));
    lic.set_speed(std::string(4 * count, 'x'));
    lic.set_max_speed(1);
    EXPECT_GE(EncodedLicResponseBytes(count), static_cast<int64_t>(lic.ByteSizeLong()));
  }
}

TEST(ConvertFields, VelocityGridJustOverTheMessageLimitIsRejectedBeforeWork) {
  v1::SampleVelocityRequest request;
  request.mutable_field()->set_dimension(2);
  for (int k = 0; k < 2; ++k) {
    request.mutable_grid()->add_counts(2048);
    request.mutable_grid()->add_min(0);
    request.mutable_grid()->add_max(1);
  }
  // 2048^2 * 2 doubles = exactly 64 MiB of payload: over the 64 MiB limit
  // once framed.
  const absl::StatusOr<VelocityQuery> q = VelocityQueryFromProto(request, ServerLimits());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(q.status().message().find("--max_message_bytes"), std::string::npos) << q.status();
}

// ---------------------------------------------------------------------------
// Issue 9, defect 3: client strings in status messages are bounded.

TEST(RequestChecks, SessionIdsAreBoundedAndQuotedShort) {
  EXPECT_TRUE(CheckSessionId("s-0123456789ab", "id").ok());
  EXPECT_TRUE(CheckSessionId(std::string(kMaxSessionIdBytes, 'a'), "id").ok());
  EXPECT_EQ(CheckSessionId(std::string(kMaxSessionIdBytes + 1, 'a'), "id").code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(CheckSessionId("", "id").code(), absl::StatusCode::kInvalidArgument);
  const std::string quoted = QuoteClientString(std::string(10000, 'a'));
  EXPECT_LT(quoted.size(), 100u);
  EXPECT_NE(quoted.find("(10000 bytes)"), std::string::npos) << quoted;
  EXPECT_EQ(QuoteClientString("a\nb"), "\"a\\nb\"");
}

}  // namespace
}  // namespace eddy::service
