#include "server/analysis/field_study.h"

#include <cmath>
#include <limits>
#include <memory>

#include "gtest/gtest.h"
#include "server/field/analytic.h"

namespace eddy {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const IntegratorSummary* FindSummary(const StudyResult& r, Integrator i) {
  for (const IntegratorSummary& s : r.summaries) {
    if (s.integrator == i) return &s;
  }
  return nullptr;
}

// Perlin noise is C2 (quintic fade), so curl-noise velocity is only C1: its
// second derivative jumps across lattice faces. A fixed-step RK4 path that
// crosses a face makes an O(h^3)-or-worse local error there, so RK4's
// observed order is 4 only while the smooth O(h^4) error dominates (coarse
// steps, few crossings) and falls towards 3 and below at fine steps. The
// tests pin both regimes.

// Smooth and slow: 2 octaves from f_0 = 0.5, a path of ~1 unit in 1 s.
CurlNoiseParams SmoothNoise() {
  CurlNoiseParams p;
  p.seed = 11;
  p.fbm.octaves = 2;
  p.fbm.frequency = 0.5;
  return p;
}

// One octave at f = 1: band 0 has its lattice faces on the integers.
CurlNoiseParams OneOctave() {
  CurlNoiseParams p;
  p.seed = 11;
  p.fbm.octaves = 1;
  p.fbm.frequency = 1;
  return p;
}

StudyResult MustRun(const StudyConfig& config) {
  absl::StatusOr<StudyResult> r = RunConvergenceStudy(config);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *std::move(r) : StudyResult();
}

TEST(FieldStudy, CurlNoiseFieldGivesNominalOrders) {
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(SmoothNoise(), &config).ok());
  EXPECT_EQ(config.problem, StudyProblem::kField);
  config.field_start = {0.1, 0.2, 0.3};
  config.duration = 1;
  // h = 1/16 .. 1/128: asymptotic for every method (RK4's error falls by
  // ~16 per halving, 3e-5 to 9e-9), before face crossings take over.
  config.steps = {16, 32, 64, 128};
  const StudyResult r = MustRun(config);
  const IntegratorSummary* rk4 = FindSummary(r, Integrator::kRk4);
  const IntegratorSummary* midpoint = FindSummary(r, Integrator::kMidpoint);
  const IntegratorSummary* euler = FindSummary(r, Integrator::kForwardEuler);
  const IntegratorSummary* backward = FindSummary(r, Integrator::kBackwardEuler);
  ASSERT_NE(rk4, nullptr);
  ASSERT_NE(midpoint, nullptr);
  ASSERT_NE(euler, nullptr);
  ASSERT_NE(backward, nullptr);
  EXPECT_EQ(rk4->rows_used, 4);
  EXPECT_NEAR(rk4->observed_order.value_or(kNaN), 4, 0.3);
  EXPECT_NEAR(midpoint->observed_order.value_or(kNaN), 2, 0.2);
  EXPECT_NEAR(euler->observed_order.value_or(kNaN), 1, 0.15);
  // Backward Euler's Newton iteration uses the analytic Jacobian.
  EXPECT_NEAR(backward->observed_order.value_or(kNaN), 1, 0.15);
  for (const StudyRow& row : r.rows) {
    EXPECT_FALSE(row.unstable) << IntegratorName(row.integrator) << " " << row.steps;
    EXPECT_EQ(row.newton_failures, 0);
    // Divergence-free flow: the exact flow map preserves volume, and the
    // higher-order step maps do so to O(h^3).
    if (row.integrator == Integrator::kRk4 || row.integrator == Integrator::kMidpoint) {
      EXPECT_NEAR(row.area_factor, 1, 1e-2) << IntegratorName(row.integrator) << " " << row.steps;
    }
  }
}

TEST(FieldStudy, Rk4KeepsOrderFourInsideOneLatticeCell) {
  // From the centre of a cell for 0.2 s the path stays inside it, where the
  // noise is a polynomial: order 4 down to errors of 1e-12.
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(OneOctave(), &config).ok());
  config.integrators = {Integrator::kRk4};
  config.field_start = {0.5, 0.5, 0.5};
  config.duration = 0.2;
  config.steps = {8, 16, 32, 64, 128};
  const StudyResult r = MustRun(config);
  EXPECT_NEAR(r.summaries[0].observed_order.value_or(kNaN), 4, 0.1);
}

TEST(FieldStudy, Rk4LosesOrderFourAcrossLatticeFaces) {
  // For 3 s the same field carries the particle across several faces; at
  // these fine steps the crossings dominate (measured slope ~2), far below 4.
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(OneOctave(), &config).ok());
  config.integrators = {Integrator::kRk4};
  config.field_start = {0.5, 0.5, 0.5};
  config.duration = 3;
  config.steps = {256, 512, 1024, 2048};
  const StudyResult r = MustRun(config);
  EXPECT_EQ(r.summaries[0].rows_used, 4);
  EXPECT_LT(r.summaries[0].observed_order.value_or(kNaN), 3.5);
  EXPECT_GT(r.summaries[0].observed_order.value_or(kNaN), 1.5);
}

TEST(FieldStudy, NonicFadeKeepsRk4OrderFourAcrossLatticeFaces) {
  // The same path and steps as above with the C4 interpolant: the velocity
  // is C3, face crossings no longer dominate, and RK4 is fourth order again.
  CurlNoiseParams params = OneOctave();
  params.fbm.fade = NoiseFade::kNonic;
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(params, &config).ok());
  config.integrators = {Integrator::kRk4, Integrator::kMidpoint};
  config.field_start = {0.5, 0.5, 0.5};
  config.duration = 3;
  config.steps = {256, 512, 1024, 2048};
  const StudyResult r = MustRun(config);
  EXPECT_EQ(r.summaries[0].rows_used, 4);
  EXPECT_NEAR(r.summaries[0].observed_order.value_or(kNaN), 4.0, 0.3);
  EXPECT_NEAR(r.summaries[1].observed_order.value_or(kNaN), 2.0, 0.15);
}

TEST(FieldStudy, WideSweepShowsTheQuinticFadesOrderLossAndTheNonicsOrderFour) {
  // 8 counts from 32 to 4096 over the 3 s path above. With the nonic fade
  // RK4's fit brackets 4 with r² > 0.99; with the quintic one the local
  // slopes never settle (face crossings) and the interval lies below 4.
  for (NoiseFade fade : {NoiseFade::kNonic, NoiseFade::kQuintic}) {
    CurlNoiseParams params = OneOctave();
    params.fbm.fade = fade;
    StudyConfig config;
    ASSERT_TRUE(UseCurlNoiseField(params, &config).ok());
    config.integrators = {Integrator::kRk4};
    config.field_start = {0.5, 0.5, 0.5};
    config.duration = 3;
    config.steps = GeometricSteps(32, 4096, 8).value();
    const StudyResult r = MustRun(config);
    const IntegratorSummary& s = r.summaries[0];
    ASSERT_TRUE(s.order_ci_low.has_value()) << s.note;
    if (fade == NoiseFade::kNonic) {
      EXPECT_LE(*s.order_ci_low - 0.2, 4) << s.note;
      EXPECT_GE(*s.order_ci_high + 0.2, 4) << s.note;
      EXPECT_GT(*s.order_r2, 0.99);
    } else {
      EXPECT_LT(*s.order_ci_high, 3.8) << s.note;
      EXPECT_NE(s.note.find("do not settle"), std::string::npos) << s.note;
    }
  }
}

TEST(FieldStudy, SelfConvergenceShowsRk4OrderFourWithTheNonicFadeAndTheQuinticsLoss) {
  // No reference solution: each row against RK4 at half its step. 2
  // octaves at frequency 0.5 over 3 s from (0.5, 0.5, 0.5).
  for (NoiseFade fade : {NoiseFade::kNonic, NoiseFade::kQuintic}) {
    CurlNoiseParams params;
    params.fbm.octaves = 2;
    params.fbm.frequency = 0.5;
    params.fbm.fade = fade;
    StudyConfig config;
    ASSERT_TRUE(UseCurlNoiseField(params, &config).ok());
    config.integrators = {Integrator::kRk4};
    config.reference = StudyReference::kSelf;
    config.field_start = {0.5, 0.5, 0.5};
    config.duration = 3;
    config.steps = GeometricSteps(32, 4096, 8).value();
    const StudyResult r = MustRun(config);
    EXPECT_EQ(r.reference, StudyReference::kSelf);
    EXPECT_EQ(r.reference_steps, 4096);  // RK4 at the finest count sizes the blow-up ball
    const IntegratorSummary& s = r.summaries[0];
    ASSERT_TRUE(s.order_ci_high.has_value()) << s.note;
    if (fade == NoiseFade::kNonic) {
      EXPECT_NEAR(*s.observed_order, 4, 0.3) << s.note;
      EXPECT_GT(*s.order_r2, 0.99);
    } else {
      EXPECT_LT(*s.order_ci_high, 3.8) << s.note;  // C¹ noise: C⁰ Jacobian, order lost
    }
  }
  // The field problem has no closed form.
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(OneOctave(), &config).ok());
  config.reference = StudyReference::kExact;
  EXPECT_EQ(RunConvergenceStudy(config).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(FieldStudy, CubicFadeDropsRk4TowardsOrderTwo) {
  // Perlin's 1985 fade makes noise C1, so curl-noise velocity is only C0:
  // its Jacobian jumps across lattice faces. A step that crosses a face has
  // a local error O(h^2) (the Taylor expansion breaks at v'), and the path
  // crosses a fixed number of faces whatever h, so every method of order
  // >= 2 is at best second order globally; the error constant depends on
  // where in its step each crossing falls, so the local slopes wander.
  // Measured on this path (self reference, 64..4096 steps): RK4 2.50
  // [2.03, 2.96], midpoint 1.92, Euler 1.08 (quintic: RK4 3.32; nonic 4.04).
  CurlNoiseParams params;
  params.fbm.octaves = 2;
  params.fbm.frequency = 0.5;
  params.fbm.fade = NoiseFade::kCubic;
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(params, &config).ok());
  config.integrators = {Integrator::kForwardEuler, Integrator::kMidpoint, Integrator::kRk4};
  config.reference = StudyReference::kSelf;
  config.field_start = {0.5, 0.5, 0.5};
  config.duration = 3;
  config.steps = GeometricSteps(64, 4096, 7).value();
  const StudyResult r = MustRun(config);
  const IntegratorSummary* euler = FindSummary(r, Integrator::kForwardEuler);
  const IntegratorSummary* midpoint = FindSummary(r, Integrator::kMidpoint);
  const IntegratorSummary* rk4 = FindSummary(r, Integrator::kRk4);
  ASSERT_NE(euler, nullptr);
  ASSERT_NE(midpoint, nullptr);
  ASSERT_NE(rk4, nullptr);
  ASSERT_TRUE(rk4->order_ci_high.has_value()) << rk4->note;
  // RK4: clearly below the nonic's 4 ± 0.3 (the test above) and below the
  // quintic's ~3.3; its interval excludes 4.
  EXPECT_LT(*rk4->observed_order, 3.0) << rk4->note;
  EXPECT_LT(*rk4->order_ci_high, 3.5) << rk4->note;
  EXPECT_GT(*rk4->observed_order, 1.5) << rk4->note;
  // Second and first order are what a C0 Jacobian still allows: midpoint
  // keeps about 2 (its wandering slopes widen the tolerance), Euler 1.
  EXPECT_NEAR(midpoint->observed_order.value_or(kNaN), 2, 0.4) << midpoint->note;
  EXPECT_NEAR(euler->observed_order.value_or(kNaN), 1, 0.15) << euler->note;
}

TEST(FieldStudy, Rk4VolumeErrorFallsAsH4InCurlNoise) {
  // The variational equation along the path: the discrete map's det.
  CurlNoiseParams params = OneOctave();
  params.fbm.fade = NoiseFade::kNonic;
  StudyConfig config;
  ASSERT_TRUE(UseCurlNoiseField(params, &config).ok());
  config.integrators = {Integrator::kRk4};
  config.field_start = {0.5, 0.5, 0.5};
  config.duration = 3;
  // Coarser steps are pre-asymptotic (|det − 1| changes sign near 256);
  // finer ones reach the rounding of the 12-unknown variational run.
  config.steps = {1024, 2048, 4096};
  const StudyResult r = MustRun(config);
  std::vector<double> h, err;
  for (const StudyRow& row : r.rows) {
    ASSERT_TRUE(row.volume_error.has_value());
    h.push_back(row.h);
    err.push_back(*row.volume_error);
  }
  EXPECT_NEAR(ObservedOrder(h, err).value_or(kNaN), 4, 0.3);  // measured 3.78
  EXPECT_LT(err.back(), 1e-10);
}

TEST(FieldStudy, ImplicitMidpointPreservesAreaIn2DAdvection) {
  // The cellular flow ψ = sin x sin y in the plane z = const: u = ψ_y,
  // v = −ψ_x, w = 0. The stream function is a Hamiltonian with x, y
  // conjugate, so implicit midpoint's map keeps area (to its Newton
  // tolerance); RK4's does not.
  StudyConfig config;
  config.problem = StudyProblem::kField;
  config.field_velocity = [](double, const double x[3], double v[3], double jac[3][3]) {
    const double sx = std::sin(x[0]), cx = std::cos(x[0]), sy = std::sin(x[1]),
                 cy = std::cos(x[1]);
    v[0] = sx * cy;
    v[1] = -cx * sy;
    v[2] = 0;
    if (jac != nullptr) {
      const double j[3][3] = {{cx * cy, -sx * sy, 0}, {sx * sy, -cx * cy, 0}, {0, 0, 0}};
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) jac[r][c] = j[r][c];
      }
    }
  };
  config.field_start = {0.3, 0.9, 0};
  config.duration = 4;
  config.steps = {16, 32, 64};
  config.integrators = {Integrator::kImplicitMidpoint, Integrator::kRk4};
  config.newton.tolerance = 1e-12;
  const StudyResult r = MustRun(config);
  for (const StudyRow& row : r.rows) {
    ASSERT_TRUE(row.volume_error.has_value());
    if (row.integrator == Integrator::kImplicitMidpoint) {
      EXPECT_LT(*row.volume_error, 1e-9) << row.steps;
    } else {
      EXPECT_GT(*row.volume_error, 1e-8) << row.steps;  // RK4 at h >= 1/16
    }
  }
}

TEST(FieldStudy, JacobianIsRowMajorAndMatchesTheField) {
  const auto field = std::make_shared<const CurlNoise3<double>>(SmoothNoise());
  const FieldVelocityFn fn = MakeFieldVelocityFn(field);
  const double x[3] = {0.3, -0.7, 1.1};
  double v[3], jac[3][3];
  fn(0, x, v, jac);
  glm::dmat3 j;
  const glm::dvec3 u = field->VelocityJacobian(glm::dvec3(0.3, -0.7, 1.1), 0, &j);
  for (int row = 0; row < 3; ++row) {
    EXPECT_EQ(v[row], u[row]);
    for (int col = 0; col < 3; ++col) EXPECT_EQ(jac[row][col], j[col][row]);
  }
  double v2[3];
  fn(0, x, v2, nullptr);
  // Velocity takes the hand-written gradient kernel, VelocityJacobian the
  // Jet2 path: equal to rounding, not bit for bit.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(v2[k], v[k], 1e-14);
}

TEST(FieldStudy, JacobianOfANonSymmetricFieldIsNotTransposed) {
  // Rotation about z at rate 1: v = (−y, x, 0), so ∂v_0/∂x_1 = −1.
  const auto field =
      std::make_shared<const RotationField<double, 3>>(glm::dvec3(0), glm::dvec3(0, 0, 1), 1.0);
  const double x[3] = {1, 2, 3};
  double v[3], jac[3][3];
  MakeFieldVelocityFn(field)(0, x, v, jac);
  EXPECT_EQ(v[0], -2);
  EXPECT_EQ(jac[0][1], -1);
  EXPECT_EQ(jac[1][0], 1);
}

TEST(FieldStudy, UseFieldAcceptsSums) {
  FieldParams params;
  params.dimension = 3;
  params.terms.push_back(FieldTerm::CurlNoise(SmoothNoise()));
  params.terms.push_back(FieldTerm::Uniform({0, 0.5, 0}));
  StudyConfig config;
  ASSERT_TRUE(UseField(params, &config).ok());
  EXPECT_EQ(config.problem, StudyProblem::kField);
  // The study sees the sum: curl noise plus the wind.
  const CurlNoise3<double> noise(SmoothNoise());
  const double x[3] = {0.3, -0.7, 1.1};
  double v[3];
  config.field_velocity(0, x, v, nullptr);
  const glm::dvec3 u = noise.Velocity(glm::dvec3(0.3, -0.7, 1.1), 0);
  EXPECT_DOUBLE_EQ(v[0], u.x);
  EXPECT_DOUBLE_EQ(v[1], u.y + 0.5);
  EXPECT_DOUBLE_EQ(v[2], u.z);
  config.integrators = {Integrator::kRk4};
  config.steps = {16, 32};
  EXPECT_TRUE(RunConvergenceStudy(config).ok());

  // An out-of-range start time leaves the config as it was.
  StudyConfig untouched;
  const absl::Status s = UseField(params, &untouched, 2e9);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "field_time = 2e+09 is out of range [-1e+09, 1e+09]");
  EXPECT_EQ(untouched.problem, StudyProblem::kCircle);
  EXPECT_FALSE(untouched.field_velocity);
}

// A 2D field is the 3D field (u, v, 0) with the Jacobian's third row and
// column zero: the study's adapter writes exactly that.
// SmoothNoise with the nonic fade (C4 noise, C3 velocity), as a 2D field.
CurlNoiseParams SmoothNonicNoise() {
  CurlNoiseParams noise = SmoothNoise();
  noise.fbm.fade = NoiseFade::kNonic;
  return noise;
}
FieldParams SmoothNonic2D() {
  FieldParams params;
  params.dimension = 2;
  params.terms.push_back(FieldTerm::CurlNoise(SmoothNonicNoise()));
  return params;
}

TEST(FieldStudy, TwoDimensionalFieldIsEmbeddedWithZeroThirdRowAndColumn) {
  StudyConfig config;
  ASSERT_TRUE(UseField(SmoothNonic2D(), &config).ok());
  const CurlNoise2<double> field(SmoothNonicNoise());
  const double x[3] = {0.3, -0.7, 123.0};  // z is ignored
  double v[3], jac[3][3];
  config.field_velocity(0, x, v, jac);
  glm::dmat2 j;
  const glm::dvec2 u = field.VelocityJacobian(glm::dvec2(0.3, -0.7), 0, &j);
  EXPECT_EQ(v[0], u.x);
  EXPECT_EQ(v[1], u.y);
  EXPECT_EQ(v[2], 0);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(jac[r][c], r < 2 && c < 2 ? j[c][r] : 0) << r << "," << c;
    }
  }
}

// The rigid rotation v = ω (−y, x) in 2D, through UseField: its exact flow
// is a rotation, and each method's N-step map has a closed-form
// determinant. Forward Euler's step is [[1, −ωh], [ωh, 1]]: det 1 + (ωh)²;
// RK4's step multiplies by R(iωh) = 1 + z + z²/2 + z³/6 + z⁴/24, so det =
// |R|² = 1 − (ωh)⁶/72 + (ωh)⁸/576; implicit midpoint's Cayley map keeps it
// at 1. So the 2D study's volume_error is the 2D map's, not a 3D artefact.
TEST(FieldStudy, TwoDimensionalRotationHasTheClosedFormVolumeErrors) {
  const double omega = 1.5, duration = 2;
  FieldParams params;
  params.dimension = 2;
  params.terms.push_back(FieldTerm::Rotation({0, 0, 0}, omega));
  StudyConfig config;
  ASSERT_TRUE(UseField(params, &config).ok());
  config.field_start = {1, 0, 0};
  config.duration = duration;
  config.steps = {32, 64, 128, 256};
  config.integrators = {Integrator::kForwardEuler, Integrator::kRk4, Integrator::kImplicitMidpoint};
  config.newton.tolerance = 1e-13;
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 12u);
  for (const StudyRow& row : r.rows) {
    ASSERT_TRUE(row.volume_error.has_value());
    const double x = omega * row.h;
    const double n = static_cast<double>(row.steps);
    switch (row.integrator) {
      case Integrator::kForwardEuler:
        // Relative to the value: the product of N factors carries ~N ε.
        EXPECT_NEAR(*row.volume_error, std::pow(1 + x * x, n) - 1,
                    1e-12 * std::pow(1 + x * x, n)) << row.steps;
        break;
      case Integrator::kRk4: {
        const double det = std::pow(1 - std::pow(x, 6) / 72 + std::pow(x, 8) / 576, n);
        // |det − 1| is ~1e-8 to 1e-13 here; rounding in the Y chain adds
        // about N·ε ≈ 6e-14 at most.
        EXPECT_NEAR(*row.volume_error, 1 - det, 1e-13 + 1e-6 * (1 - det)) << row.steps;
        break;
      }
      default:
        EXPECT_LT(*row.volume_error, 1e-11) << row.steps;  // Newton tolerance 1e-13, N steps
    }
  }
  // The orders are the methods' own (errors against the fine RK4 path).
  EXPECT_NEAR(FindSummary(r, Integrator::kForwardEuler)->observed_order.value_or(kNaN), 1, 0.1);
  EXPECT_NEAR(FindSummary(r, Integrator::kRk4)->observed_order.value_or(kNaN), 4, 0.1);
  EXPECT_NEAR(FindSummary(r, Integrator::kImplicitMidpoint)->observed_order.value_or(kNaN), 2, 0.1);
}

// A true 2D study in 2D curl noise with the nonic fade (C4 noise, C3
// velocity): self-convergence shows RK4's fourth order, as in 3D.
TEST(FieldStudy, TwoDimensionalCurlNoiseSelfConvergenceShowsRk4OrderFour) {
  StudyConfig config;
  ASSERT_TRUE(UseField(SmoothNonic2D(), &config).ok());
  config.field_start = {0.1, 0.2, 0};
  config.reference = StudyReference::kSelf;
  config.steps = {16, 32, 64, 128, 256};
  config.integrators = {Integrator::kMidpoint, Integrator::kRk4};
  const StudyResult r = MustRun(config);
  EXPECT_NEAR(FindSummary(r, Integrator::kMidpoint)->observed_order.value_or(kNaN), 2, 0.3);
  EXPECT_NEAR(FindSummary(r, Integrator::kRk4)->observed_order.value_or(kNaN), 4, 0.3);
  for (const StudyRow& row : r.rows) {
    ASSERT_TRUE(row.volume_error.has_value());  // curl noise is divergence-free
  }
}

// The field's clock starts at start_time: a time-dependent field is
// evaluated at start_time + t.
TEST(FieldStudy, StartTimeShiftsTheFieldsClock) {
  CurlNoiseParams noise = SmoothNoise();
  noise.time_scale = 0.5;
  FieldParams params;
  params.dimension = 3;
  params.terms.push_back(FieldTerm::CurlNoise(noise));
  StudyConfig config;
  ASSERT_TRUE(UseField(params, &config, /*start_time=*/7.25).ok());
  const CurlNoise3<double> field(noise);
  const double x[3] = {0.3, -0.7, 1.1};
  double v[3];
  config.field_velocity(0.5, x, v, nullptr);
  const glm::dvec3 u = field.Velocity(glm::dvec3(0.3, -0.7, 1.1), 7.75);
  EXPECT_EQ(v[0], u.x);
  EXPECT_EQ(v[1], u.y);
  EXPECT_EQ(v[2], u.z);
  const glm::dvec3 at_zero = field.Velocity(glm::dvec3(0.3, -0.7, 1.1), 0.5);
  EXPECT_NE(v[0], at_zero.x);  // the shift matters for this field
}

// A field whose flow does not keep volume gets no volume_error.
TEST(FieldStudy, FieldThatIsNotDivergenceFreeHasNoVolumeError) {
  StudyConfig config;
  config.problem = StudyProblem::kField;
  config.field_velocity = [](double, const double x[3], double v[3], double jac[3][3]) {
    for (int k = 0; k < 3; ++k) v[k] = -x[k];  // a sink: det DΦ = e^{−3t}
    if (jac != nullptr) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) jac[r][c] = r == c ? -1 : 0;
      }
    }
  };
  config.field_divergence_free = false;
  config.field_start = {1, 0, 0};
  config.steps = {16, 32};
  config.integrators = {Integrator::kRk4};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 2u);
  for (const StudyRow& row : r.rows) {
    EXPECT_FALSE(row.volume_error.has_value());
    EXPECT_TRUE(row.return_error.has_value());  // the rest is measured as before
  }
}

TEST(FieldStudy, RejectsInvalidNoiseAndLeavesConfigUnchanged) {
  CurlNoiseParams p = SmoothNoise();
  p.fbm.frequency = -1;
  StudyConfig config;
  const absl::Status s = UseCurlNoiseField(p, &config);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "field.curl.fbm.frequency = -1 is out of range (0, 10000]");
  EXPECT_EQ(config.problem, StudyProblem::kCircle);
  EXPECT_FALSE(config.field_velocity);
}


// Bridson's obstacle ramp 15/8 r − 10/8 r³ + 3/8 r⁵ is C² at the edge of
// the influence band (r''' jumps from 15 to 0), so even with the nonic
// fade the velocity is only C¹ there: a path that crosses the band's edge
// loses RK4's fourth order, as the quintic fade does everywhere. The same
// field and path without the sphere keeps it. (README, "Numerics".)
TEST(FieldStudy, ObstacleRampLimitsRk4WhereThePathCrossesItsBand) {
  auto study = [](bool sphere) {
    CurlNoiseParams noise;
    noise.seed = 0;
    noise.fbm.octaves = 2;
    noise.fbm.frequency = 0.5;
    noise.fbm.fade = NoiseFade::kNonic;
    if (sphere) {
      Shape s;
      s.kind = ShapeKind::kSphere;
      s.center = {1, 0.5, 0.5};
      s.radius = 0.3;
      noise.obstacles.shapes.push_back(s);
    }
    FieldParams params;
    params.dimension = 3;
    params.terms.push_back(FieldTerm::CurlNoise(noise));
    params.terms.push_back(FieldTerm::Uniform({0.3, 0, 0}));
    StudyConfig config;
    EXPECT_TRUE(UseField(params, &config).ok());
    config.field_start = {0.5, 0.5, 0.5};  // 0.2 from the sphere: inside its band
    config.duration = 3;
    config.reference = StudyReference::kSelf;
    config.steps = {32, 64, 128, 256, 512, 1024, 2048, 4096};
    config.integrators = {Integrator::kRk4};
    return MustRun(config).summaries[0];
  };
  const IntegratorSummary smooth = study(false), with_sphere = study(true);
  EXPECT_NEAR(smooth.observed_order.value_or(kNaN), 4, 0.3);  // measured 3.98
  EXPECT_LT(with_sphere.observed_order.value_or(kNaN), 3.6);  // measured 3.28 [2.89, 3.67]
  EXPECT_LT(with_sphere.order_ci_high.value_or(kNaN), smooth.order_ci_low.value_or(kNaN));
}

}  // namespace
}  // namespace eddy
