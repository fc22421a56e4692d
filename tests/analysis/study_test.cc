#include "server/analysis/study.h"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"

namespace eddy {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const IntegratorSummary* FindSummary(const StudyResult& r, Integrator i) {
  for (const IntegratorSummary& s : r.summaries) {
    if (s.integrator == i) return &s;
  }
  return nullptr;
}

std::vector<const StudyRow*> RowsOf(const StudyResult& r, Integrator i) {
  std::vector<const StudyRow*> rows;
  for (const StudyRow& row : r.rows) {
    if (row.integrator == i) rows.push_back(&row);
  }
  return rows;
}

StudyResult MustRun(const StudyConfig& config) {
  absl::StatusOr<StudyResult> r = RunConvergenceStudy(config);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *std::move(r) : StudyResult();
}

// ABC (Arnold-Beltrami-Childress) flow with A = B = C = 1: smooth,
// nonlinear and divergence-free, with its analytic Jacobian.
void AbcFlow(double, const double x[3], double v[3], double jac[3][3]) {
  v[0] = std::sin(x[2]) + std::cos(x[1]);
  v[1] = std::sin(x[0]) + std::cos(x[2]);
  v[2] = std::sin(x[1]) + std::cos(x[0]);
  if (jac == nullptr) return;
  jac[0][0] = 0;
  jac[0][1] = -std::sin(x[1]);
  jac[0][2] = std::cos(x[2]);
  jac[1][0] = std::cos(x[0]);
  jac[1][1] = 0;
  jac[1][2] = -std::sin(x[2]);
  jac[2][0] = -std::sin(x[0]);
  jac[2][1] = std::cos(x[1]);
  jac[2][2] = 0;
}

// ---------------------------------------------------------------------------
// Observed orders.

// Steps per lap 256..2048: every method is in its asymptotic regime (h <=
// 0.025) and RK4's finest error (~6e-12) is well above the rounding floor.
// laps = 1.25, not a whole number: at multiples of π symplectic Euler's
// O(h) error cancels on this linear problem (see StudyOrders.
// SymplecticEulerSuperconvergesAtWholeLaps).
void ExpectNominalOrders(StudyProblem problem) {
  StudyConfig config;
  config.problem = problem;
  config.laps = 1.25;
  config.steps = {256, 512, 1024, 2048};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.summaries.size(), kIntegratorCount);  // all apply
  for (const IntegratorSummary& s : r.summaries) {
    EXPECT_FALSE(s.skipped) << IntegratorName(s.integrator);
    EXPECT_EQ(s.rows_used, 4) << IntegratorName(s.integrator);
    EXPECT_NEAR(s.observed_order.value_or(kNaN), NominalOrder(s.integrator), 0.15)
        << StudyProblemName(problem) << " " << IntegratorName(s.integrator);
  }
}

TEST(StudyOrders, CircleGivesNominalOrders) { ExpectNominalOrders(StudyProblem::kCircle); }
// The wide sweep of issue 14: 11 counts from 16 to 16384 per lap reach the
// coarse end where the error does not follow the trend yet (forward and
// backward Euler) and the fine end where RK4 meets rounding. The fit over
// the asymptotic rows brackets the nominal order (within 0.2 for the
// curvature left in them) with r² > 0.99.
void ExpectTrustedOrders(StudyProblem problem) {
  StudyConfig config;
  config.problem = problem;
  config.laps = 1.25;
  config.steps = GeometricSteps(16, 16384, 11).value();
  config.max_total_steps = 2'000'000;
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.summaries.size(), kIntegratorCount);  // all apply
  for (const IntegratorSummary& s : r.summaries) {
    const std::string name(IntegratorName(s.integrator));
    ASSERT_TRUE(s.observed_order.has_value()) << name;
    ASSERT_TRUE(s.order_ci_low.has_value() && s.order_ci_high.has_value()) << name;
    const int p = NominalOrder(s.integrator);
    EXPECT_LE(*s.order_ci_low - 0.2, p) << name << " " << s.note;
    EXPECT_GE(*s.order_ci_high + 0.2, p) << name << " " << s.note;
    EXPECT_LT(*s.order_ci_low, *s.observed_order) << name;
    EXPECT_GT(*s.order_ci_high, *s.observed_order) << name;
    EXPECT_GT(s.order_r2.value_or(0), 0.99) << name;
    EXPECT_GE(s.rows_used, 6) << name;
    // Regimes in sweep order (coarse to fine): pre-asymptotic, then
    // asymptotic, then round-off; rows_used counts the asymptotic ones.
    int asymptotic = 0, stage = 0;
    for (const StudyRow& row : r.rows) {
      if (row.integrator != s.integrator) continue;
      const int row_stage = row.regime == Regime::kPreAsymptotic ? 0
                            : row.regime == Regime::kAsymptotic  ? 1
                                                                 : 2;
      ASSERT_NE(row.regime, Regime::kNone) << name;
      EXPECT_GE(row_stage, stage) << name << " " << row.steps;
      stage = row_stage;
      asymptotic += row.regime == Regime::kAsymptotic;
    }
    EXPECT_EQ(asymptotic, s.rows_used) << name;
  }
  auto rows_of = [&r](Integrator integrator) {
    std::vector<StudyRow> rows;
    for (const StudyRow& row : r.rows) {
      if (row.integrator == integrator) rows.push_back(row);
    }
    return rows;
  };
  // Forward Euler's coarsest rows (16 steps a lap: h = 0.39) are off the trend.
  EXPECT_EQ(rows_of(Integrator::kForwardEuler).front().regime, Regime::kPreAsymptotic);
  // RK4's finest rows are rounding: errors near 1e-14, where h^4 alone
  // would be 1e-15.
  const std::vector<StudyRow> rk4 = rows_of(Integrator::kRk4);
  EXPECT_EQ(rk4.back().regime, Regime::kRoundoff);
  EXPECT_EQ(rk4.front().regime, Regime::kAsymptotic);
  for (const IntegratorSummary& s : r.summaries) {
    if (s.integrator == Integrator::kRk4) {
      EXPECT_NE(s.note.find("round-off row(s) dropped"), std::string::npos) << s.note;
    }
  }
}

TEST(StudyOrders, WideSweepCircleBracketsNominalOrders) {
  ExpectTrustedOrders(StudyProblem::kCircle);
}
TEST(StudyOrders, WideSweepOscillatorBracketsNominalOrders) {
  ExpectTrustedOrders(StudyProblem::kOscillator);
}

// Self-convergence needs no exact solution, yet on the problems that have
// one it must find the same orders: the two fits' intervals overlap.
void ExpectSelfMatchesExact(StudyProblem problem) {
  StudyConfig config;
  config.problem = problem;
  config.laps = 1.25;
  config.steps = GeometricSteps(16, 4096, 9).value();
  config.max_total_steps = 1'000'000;
  const StudyResult exact = MustRun(config);
  config.reference = StudyReference::kSelf;
  const StudyResult self = MustRun(config);
  EXPECT_EQ(exact.reference, StudyReference::kExact);
  EXPECT_EQ(self.reference, StudyReference::kSelf);
  ASSERT_EQ(exact.summaries.size(), self.summaries.size());
  for (size_t i = 0; i < self.summaries.size(); ++i) {
    const IntegratorSummary& e = exact.summaries[i];
    const IntegratorSummary& s = self.summaries[i];
    const std::string name(IntegratorName(s.integrator));
    ASSERT_TRUE(s.order_ci_low.has_value() && e.order_ci_low.has_value()) << name;
    EXPECT_LE(*s.order_ci_low, *e.order_ci_high) << name << ": self " << *s.observed_order
                                                 << " exact " << *e.observed_order;
    EXPECT_LE(*e.order_ci_low, *s.order_ci_high) << name << ": self " << *s.observed_order
                                                 << " exact " << *e.observed_order;
    EXPECT_GT(s.order_r2.value_or(0), 0.99) << name;
  }
}

TEST(StudySelf, CircleOrdersMatchTheExactSolutions) {
  ExpectSelfMatchesExact(StudyProblem::kCircle);
}
TEST(StudySelf, OscillatorOrdersMatchTheExactSolutions) {
  ExpectSelfMatchesExact(StudyProblem::kOscillator);
}

TEST(StudySelf, DecayRowErrorIsTheDifferenceWithTheHalfStepTwin) {
  // Forward Euler on y' = −λy: y_N = (1 − hλ)^N, so the self error of row N
  // is |(1 − λT/N)^N − (1 − λT/2N)^2N| at T, in closed form. max_error is
  // the largest such difference over the row's steps k: at t_k = kT/N the
  // twin has taken 2k steps.
  StudyConfig config;
  config.problem = StudyProblem::kDecay;
  config.decay_rate = 3;
  config.integrators = {Integrator::kForwardEuler};
  config.reference = StudyReference::kSelf;
  config.steps = {20, 40, 80};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 3u);
  for (const StudyRow& row : r.rows) {
    const double n = static_cast<double>(row.steps);
    const double a = 1 - 3.0 / n, b = 1 - 3.0 / (2 * n);
    EXPECT_NEAR(row.final_error, std::abs(std::pow(a, n) - std::pow(b, 2 * n)), 1e-15) << n;
    double max_diff = 0;
    for (int k = 1; k <= row.steps; ++k) {
      max_diff = std::max(max_diff, std::abs(std::pow(a, k) - std::pow(b, 2 * k)));
    }
    EXPECT_NEAR(row.max_error, max_diff, 1e-15) << n;
    EXPECT_FALSE(row.unstable);
  }
  EXPECT_NEAR(r.summaries[0].observed_order.value_or(kNaN), 1, 0.1);
}

TEST(StudySelf, CountsItsTwinsAgainstTheBudgetAndRefusesWrongReferences) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.integrators = {Integrator::kRk4};
  config.steps = {1000};
  // The row forward, back, timed and twice for its volume (5000) and its
  // twin (2000): 7000.
  config.max_total_steps = 6999;
  config.reference = StudyReference::kSelf;
  const absl::StatusOr<StudyResult> over = RunConvergenceStudy(config);
  EXPECT_EQ(over.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(over.status().message().find("7000"), std::string::npos) << over.status();
  config.max_total_steps = 7000;
  EXPECT_TRUE(RunConvergenceStudy(config).ok());
  config.reference = StudyReference::kFineRk4;  // the oscillator has an exact solution
  const absl::StatusOr<StudyResult> wrong = RunConvergenceStudy(config);
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(wrong.status().message().find("fine-rk4"), std::string::npos) << wrong.status();
}

// Principia's symplecticity test: over many laps a symplectic method's
// energy error oscillates and is uncorrelated with time; forward Euler's
// grows (+1), RK4's decays (−1). 10 laps at 128 steps a lap (forward Euler
// stays inside the blow-up ball: (1 + h²)^(N/2) = 2.2).
TEST(StudyGeometry, EnergyErrorIsUncorrelatedWithTimeOnlyForSymplecticMethods) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.laps = 10;
  config.steps = {1280};
  const StudyResult r = MustRun(config);
  for (const StudyRow& row : r.rows) {
    const std::string name(IntegratorName(row.integrator));
    if (row.integrator == Integrator::kImplicitMidpoint) {
      // It conserves the quadratic energy exactly: its drift is rounding
      // (and Newton's tolerance), whose correlation says nothing.
      EXPECT_LT(row.max_drift.value_or(1), 1e-11) << name;
      continue;
    }
    ASSERT_TRUE(row.energy_time_correlation.has_value()) << name;
    const double c = *row.energy_time_correlation;
    switch (row.integrator) {
      case Integrator::kSymplecticEuler:
      case Integrator::kLeapfrog:
        EXPECT_LT(std::abs(c), 0.1) << name;
        break;
      case Integrator::kForwardEuler:
      case Integrator::kMidpoint:
        EXPECT_GT(c, 0.9) << name;  // energy grows steadily
        break;
      case Integrator::kRk4:
      case Integrator::kBackwardEuler:
        EXPECT_LT(c, -0.9) << name;  // energy decays steadily
        break;
      default:
        break;
    }
  }
  // No invariant, no correlation.
  config.problem = StudyProblem::kDecay;
  config.steps = {64};
  for (const StudyRow& row : MustRun(config).rows) {
    EXPECT_FALSE(row.energy_time_correlation.has_value());
  }
}

TEST(StudyGeometry, LeapfrogAndSymplecticEulerPairsAreReversibleToRoundingRk4IsNot) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.laps = 3;
  config.steps = {192, 384};
  const StudyResult r = MustRun(config);
  for (const StudyRow& row : r.rows) {
    const std::string name(IntegratorName(row.integrator));
    ASSERT_TRUE(row.return_error.has_value()) << name;
    const double e = *row.return_error;
    if (row.integrator == Integrator::kLeapfrog ||
        row.integrator == Integrator::kSymplecticEuler) {
      // A few hundred steps each way of O(1) states: rounding, ~1e-15.
      EXPECT_LT(e, 1e-13) << name;
    } else if (row.integrator == Integrator::kImplicitMidpoint) {
      // Symmetric: back to the start up to Newton's tolerance (1e-12 a step).
      EXPECT_LT(e, 1e-9) << name;
    } else {
      // RK4 at h = 2π/64: the round trip misses by ~1e-7, far above rounding.
      EXPECT_GT(e, 1e-10) << name;
    }
  }
  // RK4's miss falls with h (a truncation effect, not rounding).
  double coarse = 0, fine = 0;
  for (const StudyRow& row : r.rows) {
    if (row.integrator != Integrator::kRk4) continue;
    (row.steps == 192 ? coarse : fine) = *row.return_error;
  }
  EXPECT_GT(coarse / fine, 16);
}

TEST(StudyGeometry, NsPerStepIsMeasuredForEveryRow) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.steps = {16, 256};
  for (const StudyRow& row : MustRun(config).rows) {
    EXPECT_GT(row.ns_per_step, 0) << IntegratorName(row.integrator);
    EXPECT_LT(row.ns_per_step, 1e8) << IntegratorName(row.integrator);
    // The timing run steps only; the row's own run also measures errors.
    EXPECT_GT(row.wall_seconds, 0);
  }
}

// Volume on the circle, in closed form: forward Euler's step map is
// sqrt(1 + h²) R, det (1 + h²); RK4's is its stability polynomial R(ih),
// det |R(ih)|² = (1 − h²/2 + h⁴/24)² + (h − h³/6)² = 1 − h⁶/72 + h⁸/576;
// implicit midpoint's is a rotation (the Cayley transform), det 1.
TEST(StudyGeometry, CircleVolumeErrorsMatchTheClosedForms) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.laps = 1.25;
  config.integrators = {Integrator::kForwardEuler, Integrator::kRk4,
                        Integrator::kImplicitMidpoint, Integrator::kLeapfrog};
  config.steps = {32, 64, 128};
  const StudyResult r = MustRun(config);
  for (const StudyRow& row : r.rows) {
    const std::string name(IntegratorName(row.integrator));
    ASSERT_TRUE(row.volume_error.has_value()) << name;
    const double h = row.h, n = static_cast<double>(row.steps);
    switch (row.integrator) {
      case Integrator::kForwardEuler: {
        const double exact = std::pow(1 + h * h, n) - 1;
        EXPECT_NEAR(*row.volume_error, exact, 1e-12 * exact) << n;
        break;
      }
      case Integrator::kRk4: {
        const double per_step = 1 - std::pow(h, 6) / 72 + std::pow(h, 8) / 576;
        const double exact = 1 - std::pow(per_step, n);
        // The N-step map's rounding: ~N ε.
        EXPECT_NEAR(*row.volume_error, exact, 1e-9 * exact + 1e-13) << n;
        break;
      }
      default:  // implicit midpoint, leapfrog: area-preserving maps
        EXPECT_LT(*row.volume_error, 1e-12) << name << " " << n;
    }
  }
  config.problem = StudyProblem::kDecay;  // no volume to keep
  config.integrators = {Integrator::kForwardEuler, Integrator::kRk4};
  for (const StudyRow& row : MustRun(config).rows) EXPECT_FALSE(row.volume_error.has_value());
}

TEST(GeometricSteps, RoundsAGeometricSequenceWithBothEnds) {
  EXPECT_EQ(GeometricSteps(16, 16384, 11).value(),
            (std::vector<int>{16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384}));
  // 12 counts: ratio 1024^(1/11) = 1.878, rounded.
  const std::vector<int> twelve = GeometricSteps(16, 16384, 12).value();
  ASSERT_EQ(twelve.size(), 12u);
  EXPECT_EQ(twelve.front(), 16);
  EXPECT_EQ(twelve.back(), 16384);
  for (size_t k = 0; k < twelve.size(); ++k) {
    EXPECT_EQ(twelve[k], std::lround(16 * std::pow(1024.0, k / 11.0))) << k;
  }
  EXPECT_EQ(GeometricSteps(1, 10'000'000, 2).value(), (std::vector<int>{1, 10'000'000}));
}

TEST(GeometricSteps, BadSweepsAreInvalidArgumentNamingTheField) {
  auto message = [](int64_t lo, int64_t hi, int64_t n) {
    const absl::StatusOr<std::vector<int>> s = GeometricSteps(lo, hi, n);
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument) << lo << " " << hi << " " << n;
    return std::string(s.status().message());
  };
  EXPECT_NE(message(0, 16, 4).find("steps_min = 0"), std::string::npos);
  EXPECT_NE(message(16, 16, 4).find("steps_max = 16"), std::string::npos);
  EXPECT_NE(message(16, 20'000'000, 4).find("steps_max"), std::string::npos);
  EXPECT_NE(message(16, 64, 1).find("steps_count = 1"), std::string::npos);
  EXPECT_NE(message(16, 64, 65).find("steps_count = 65"), std::string::npos);
  // 1..4 in 10 counts would repeat 1 and 2 after rounding.
  EXPECT_NE(message(1, 4, 10).find("would repeat"), std::string::npos);
}


TEST(StudyOrders, OscillatorGivesNominalOrders) { ExpectNominalOrders(StudyProblem::kOscillator); }

TEST(StudyOrders, SymplecticEulerSuperconvergesAtWholeLaps) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.laps = 1;
  config.integrators = {Integrator::kSymplecticEuler};
  config.steps = {256, 512, 1024, 2048};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.summaries.size(), 1u);
  EXPECT_NEAR(r.summaries[0].observed_order.value_or(kNaN), 2, 0.15);
  EXPECT_NE(r.summaries[0].note.find("multiple of pi"), std::string::npos) << r.summaries[0].note;
}

TEST(StudyOrders, FieldRk4IsFourthOrderAgainstReference) {
  StudyConfig config;
  config.problem = StudyProblem::kField;
  config.field_velocity = AbcFlow;
  config.field_start = {0.3, 0.2, 0.1};
  config.steps = {8, 16, 32, 64, 128};
  const StudyResult r = MustRun(config);
  EXPECT_EQ(r.reference_steps, 16 * 128);
  const IntegratorSummary* rk4 = FindSummary(r, Integrator::kRk4);
  ASSERT_NE(rk4, nullptr);
  EXPECT_EQ(rk4->rows_used, 5);
  EXPECT_NEAR(rk4->observed_order.value_or(kNaN), 4, 0.15);
  const IntegratorSummary* midpoint = FindSummary(r, Integrator::kMidpoint);
  ASSERT_NE(midpoint, nullptr);
  EXPECT_NEAR(midpoint->observed_order.value_or(kNaN), 2, 0.15);
  // Steps are powers of two, so every step is compared: max >= final.
  for (const StudyRow& row : r.rows) {
    EXPECT_GE(row.max_error, row.final_error);
    EXPECT_FALSE(row.drift.has_value());
    EXPECT_FALSE(row.max_drift.has_value());
    EXPECT_TRUE(row.lap_max_drift.empty());
  }
  // The ABC flow is divergence-free: RK4's volume factor is 1 + O(h^5).
  for (const StudyRow* row : RowsOf(r, Integrator::kRk4)) {
    EXPECT_NEAR(row->area_factor, 1, 10 * std::pow(row->h, 5));
  }
}

TEST(StudyOrders, FieldSkipsSecondOrderOnlyIntegratorsWithANote) {
  StudyConfig config;
  config.problem = StudyProblem::kField;
  config.field_velocity = AbcFlow;
  config.steps = {8, 16};
  const StudyResult r = MustRun(config);
  for (Integrator i : {Integrator::kSymplecticEuler, Integrator::kLeapfrog}) {
    const IntegratorSummary* s = FindSummary(r, i);
    ASSERT_NE(s, nullptr);
    EXPECT_TRUE(s->skipped);
    EXPECT_NE(s->note.find("first-order"), std::string::npos) << s->note;
    EXPECT_TRUE(RowsOf(r, i).empty());
  }
  // euler, backward-euler, midpoint, rk4 and implicit-midpoint ran.
  EXPECT_EQ(r.rows.size(), 5u * 2u);
  EXPECT_EQ(RowsOf(r, Integrator::kImplicitMidpoint).size(), 2u);

  config.integrators = {Integrator::kRk4, Integrator::kLeapfrog};
  absl::StatusOr<StudyResult> explicit_request = RunConvergenceStudy(config);
  EXPECT_EQ(explicit_request.status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(ObservedOrder, LeastSquaresSlope) {
  std::vector<double> h = {0.1, 0.05, 0.025, 0.0125};
  std::vector<double> err;
  for (double x : h) err.push_back(3 * std::pow(x, 2.5));
  EXPECT_NEAR(ObservedOrder(h, err).value_or(kNaN), 2.5, 1e-12);
  EXPECT_FALSE(ObservedOrder({0.1}, {0.01}).has_value());
  EXPECT_FALSE(ObservedOrder({0.1, 0.05}, {0.01}).has_value());
  EXPECT_FALSE(ObservedOrder({0.1, 0.05}, {0.01, 0.0}).has_value());
  EXPECT_FALSE(ObservedOrder({0.1, 0.1}, {0.01, 0.02}).has_value());
}

// ---------------------------------------------------------------------------
// Closed forms for the circle and the oscillator.

// Forward Euler multiplies (x, y) by [[1, -h], [h, 1]] = sqrt(1 + h²) R,
// so after k steps the radius is (1 + h²)^(k/2). Over 3 laps at 16 steps
// per lap that passes kBlowUpFactor: the row stops at the first such step.
TEST(StudyCircle, ForwardEulerRadiusMatchesClosedForm) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.integrators = {Integrator::kForwardEuler};
  config.laps = 3;
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), config.steps.size());
  for (const StudyRow& row : r.rows) {
    const double growth = 1 + row.h * row.h;
    const int64_t taken = row.blow_up_step.value_or(row.steps);
    ASSERT_TRUE(row.drift.has_value());
    EXPECT_NEAR((1 + *row.drift) / std::pow(growth, taken / 2.0), 1, 1e-12) << row.steps;
    EXPECT_EQ(row.force_evaluations, taken);
    // It blows up exactly when the radius first exceeds kBlowUpFactor.
    EXPECT_EQ(row.blow_up_step.has_value(), std::pow(growth, row.steps / 2.0) > kBlowUpFactor)
        << row.steps;
    if (row.blow_up_step.has_value()) {
      EXPECT_GT(std::pow(growth, taken / 2.0), kBlowUpFactor);
      EXPECT_LE(std::pow(growth, (taken - 1) / 2.0), kBlowUpFactor);
      EXPECT_TRUE(row.unstable);
    }
  }
  EXPECT_TRUE(r.rows[0].blow_up_step.has_value());   // 16 per lap: radius 31 at the end
  EXPECT_FALSE(r.rows[1].blow_up_step.has_value());  // 32 per lap: radius 5.6
}

// record_paths: every state of the row, in the problem's coordinates. On
// the circle forward Euler multiplies (x + iy) by (1 + ih) each step, so
// y_k = (1 + h²)^(k/2) (cos kθ, sin kθ), θ = atan h; symplectic Euler runs
// (q, v) = (x, −y) with q' = q + h v, v' = v − h q'; and the last state is
// the one whose error the row reports.
TEST(StudyPaths, CirclePathsFollowTheStepMapsAndEndAtTheReportedState) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.integrators = {Integrator::kForwardEuler, Integrator::kSymplecticEuler};
  config.steps = {16};
  config.laps = 3;  // forward Euler's spiral leaves the ball: radius 31 > 10
  config.record_paths = true;
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 2u);
  const StudyRow& euler = r.rows[0];
  ASSERT_TRUE(euler.blow_up_step.has_value());
  ASSERT_EQ(euler.path.size(), 2 * static_cast<size_t>(*euler.blow_up_step + 1));
  const double h = euler.h, theta = std::atan(h);
  for (size_t k = 0; 2 * k < euler.path.size(); ++k) {
    const double radius = std::pow(1 + h * h, k / 2.0);
    // k rounded products: a few ε per step, relative to the radius.
    EXPECT_NEAR(euler.path[2 * k], radius * std::cos(k * theta), 1e-13 * radius * (k + 1)) << k;
    EXPECT_NEAR(euler.path[2 * k + 1], radius * std::sin(k * theta), 1e-13 * radius * (k + 1))
        << k;
  }
  const StudyRow& symplectic = r.rows[1];
  ASSERT_EQ(symplectic.path.size(), 2 * static_cast<size_t>(symplectic.steps + 1));
  double q = 1, v = 0;
  for (size_t k = 0; 2 * k < symplectic.path.size(); ++k) {
    EXPECT_NEAR(symplectic.path[2 * k], q, 1e-13) << k;
    EXPECT_NEAR(symplectic.path[2 * k + 1], -v, 1e-13) << k;
    q += h * v;
    v -= h * q;
  }
  const size_t end = symplectic.path.size() - 2;
  const double t = r.duration;
  EXPECT_DOUBLE_EQ(std::hypot(symplectic.path[end] - std::cos(t),
                              symplectic.path[end + 1] - std::sin(t)),
                   symplectic.final_error);
  // Without record_paths, no path.
  config.record_paths = false;
  EXPECT_TRUE(MustRun(config).rows[1].path.empty());
}

TEST(StudyPaths, DecayAndFieldPathsHaveOneAndThreeCoordinates) {
  StudyConfig config;
  config.problem = StudyProblem::kDecay;
  config.decay_rate = 2;
  config.integrators = {Integrator::kForwardEuler};
  config.steps = {8};
  config.record_paths = true;
  StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows[0].path.size(), 9u);
  for (size_t k = 0; k < 9; ++k) {
    EXPECT_NEAR(r.rows[0].path[k], std::pow(1 - 2 * r.rows[0].h, k), 1e-15) << k;
  }
  config.problem = StudyProblem::kField;
  config.field_velocity = [](double, const double x[3], double v[3], double jac[3][3]) {
    v[0] = 1;  // x' = (1, 0, 0): x_k = x_0 + k h
    v[1] = v[2] = 0;
    if (jac != nullptr) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) jac[i][j] = 0;
      }
    }
    (void)x;
  };
  config.field_start = {0.5, 2, 3};
  r = MustRun(config);
  ASSERT_EQ(r.rows[0].path.size(), 27u);
  for (size_t k = 0; k < 9; ++k) {
    EXPECT_DOUBLE_EQ(r.rows[0].path[3 * k], 0.5 + k * r.rows[0].h) << k;
    EXPECT_EQ(r.rows[0].path[3 * k + 1], 2);
    EXPECT_EQ(r.rows[0].path[3 * k + 2], 3);
  }
}

TEST(StudyPaths, TooManyStatesIsInvalidArgumentBeforeAnyWork) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.integrators = {Integrator::kRk4, Integrator::kMidpoint};
  config.steps = {50'000};  // 2 × 50,001 states > 100,000
  config.record_paths = true;
  const absl::StatusOr<StudyResult> r = RunConvergenceStudy(config);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("100002 states"), std::string::npos) << r.status();
  config.steps = {49'998};  // 99,998 states: accepted
  EXPECT_TRUE(RunConvergenceStudy(config).ok());
}

// One-step area factors on x'' = -x: symplectic maps 1; forward Euler
// 1 + h²; backward Euler 1 / (1 + h²); midpoint |1 + ih - h²/2|² = 1 + h⁴/4;
// implicit midpoint |(1 + ih/2) / (1 - ih/2)|² = 1 (the Cayley transform of
// a skew matrix is a rotation).
TEST(StudyOscillator, OneStepAreaFactors) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.steps = {8, 16, 64};
  const StudyResult r = MustRun(config);
  for (const StudyRow& row : r.rows) {
    const double h2 = row.h * row.h;
    double expected = 1;
    switch (row.integrator) {
      case Integrator::kForwardEuler:
        expected = 1 + h2;
        break;
      case Integrator::kBackwardEuler:
        expected = 1 / (1 + h2);
        break;
      case Integrator::kMidpoint:
        expected = 1 + h2 * h2 / 4;
        break;
      case Integrator::kRk4: {
        const double re = 1 - h2 / 2 + h2 * h2 / 24, im = row.h - row.h * h2 / 6;
        expected = re * re + im * im;
        break;
      }
      case Integrator::kSymplecticEuler:
      case Integrator::kLeapfrog:
      case Integrator::kImplicitMidpoint:
        expected = 1;
        break;
    }
    EXPECT_NEAR(row.area_factor, expected, 1e-9)
        << IntegratorName(row.integrator) << " h=" << row.h;
  }
  // The same holds on the circle (first-order form for Euler).
  config.problem = StudyProblem::kCircle;
  config.integrators = {Integrator::kForwardEuler, Integrator::kSymplecticEuler,
                        Integrator::kImplicitMidpoint};
  const StudyResult c = MustRun(config);
  ASSERT_EQ(c.rows.size(), 9u);
  for (const StudyRow& row : c.rows) {
    const double expected = row.integrator == Integrator::kForwardEuler ? 1 + row.h * row.h : 1.0;
    EXPECT_NEAR(row.area_factor, expected, 1e-9) << IntegratorName(row.integrator);
  }
}

// Implicit midpoint on the circle and the oscillator (a linear y' = A y, A
// skew): its step is the Cayley transform (I - hA/2)^-1 (I + hA/2), a
// rotation, so the one-step area factor is exactly 1 and the radius (the
// energy) is conserved over any number of laps, to rounding and the Newton
// tolerance; backward Euler's factor 1 / (1 + h²) for contrast.
TEST(StudyOscillator, ImplicitMidpointAreaFactorIsOneAndTheInvariantIsKept) {
  for (StudyProblem problem : {StudyProblem::kCircle, StudyProblem::kOscillator}) {
    StudyConfig config;
    config.problem = problem;
    config.laps = 10;
    config.steps = {4, 16, 64, 256};
    config.integrators = {Integrator::kImplicitMidpoint, Integrator::kBackwardEuler};
    const StudyResult r = MustRun(config);
    const std::string what(StudyProblemName(problem));
    ASSERT_EQ(r.rows.size(), 8u) << what;
    for (const StudyRow* row : RowsOf(r, Integrator::kImplicitMidpoint)) {
      EXPECT_NEAR(row->area_factor, 1.0, 1e-13) << what << " h=" << row->h;
      ASSERT_TRUE(row->max_drift.has_value());
      EXPECT_LT(*row->max_drift, 1e-12) << what << " h=" << row->h;
      EXPECT_FALSE(row->unstable) << what;
    }
    for (const StudyRow* row : RowsOf(r, Integrator::kBackwardEuler)) {
      EXPECT_NEAR(row->area_factor, 1 / (1 + row->h * row->h), 1e-13) << what << " h=" << row->h;
      EXPECT_GT(row->max_drift.value_or(0), 1e-3) << what << " h=" << row->h;
    }
  }
}

// Over 10 laps symplectic Euler's energy error oscillates with a bounded
// amplitude (~h/2) while forward Euler's grows as (1 + h²)^k (to 21, below
// the blow-up bound kBlowUpFactor² on the energy ratio).
TEST(StudyOscillator, SymplecticEnergyBoundedForwardEulerGrows) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.laps = 10;       // duration 20π
  config.steps = {1280};  // 128 steps per lap
  config.integrators = {Integrator::kSymplecticEuler, Integrator::kForwardEuler};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 2u);
  const StudyRow& se = r.rows[0];
  const StudyRow& fe = r.rows[1];
  ASSERT_EQ(se.integrator, Integrator::kSymplecticEuler);
  ASSERT_EQ(se.lap_max_drift.size(), 10u);
  ASSERT_EQ(fe.lap_max_drift.size(), 10u);
  const double h = se.h;
  EXPECT_NEAR(h, 6.283185307179586 / 128, 1e-15);
  for (double lap : se.lap_max_drift) EXPECT_LE(lap, 1.1 * se.lap_max_drift[0]);
  EXPECT_LE(se.lap_max_drift[9], 1.1 * se.lap_max_drift[0]);
  EXPECT_GT(se.lap_max_drift[0], 0.1 * h);  // the bound is not vacuous
  EXPECT_LE(se.max_drift.value_or(kNaN), h);

  for (size_t i = 1; i < fe.lap_max_drift.size(); ++i) {
    EXPECT_GT(fe.lap_max_drift[i], fe.lap_max_drift[i - 1]) << "lap " << i;
  }
  ASSERT_FALSE(fe.blow_up_step.has_value());
  ASSERT_TRUE(fe.drift.has_value() && fe.max_drift.has_value());
  EXPECT_NEAR((1 + *fe.drift) / std::pow(1 + h * h, fe.steps), 1, 1e-12);
  EXPECT_NEAR(*fe.max_drift, *fe.drift, 1e-12 * *fe.drift);  // monotone: max is the last
}

TEST(StudyOscillator, ForceEvaluationCounts) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.steps = {100};
  const StudyResult r = MustRun(config);
  for (const StudyRow& row : r.rows) {
    int64_t expected = 0;
    switch (row.integrator) {
      case Integrator::kForwardEuler:
      case Integrator::kSymplecticEuler:
        expected = 100;
        break;
      case Integrator::kBackwardEuler:
      case Integrator::kImplicitMidpoint:
        expected = 200;  // linear: 2 Newton iterations (update, confirm)
        EXPECT_EQ(row.jacobian_evaluations, 200) << IntegratorName(row.integrator);
        break;
      case Integrator::kMidpoint:
        expected = 200;
        break;
      case Integrator::kRk4:
        expected = 400;
        break;
      case Integrator::kLeapfrog:
        expected = 101;  // cached acceleration + the initial evaluation
        break;
    }
    EXPECT_EQ(row.force_evaluations, expected) << IntegratorName(row.integrator);
  }
}

// ---------------------------------------------------------------------------
// Stiff decay.

TEST(StudyDecay, BackwardEulerStableWhereForwardEulerBlowsUp) {
  StudyConfig config;
  config.problem = StudyProblem::kDecay;
  config.decay_rate = 50;
  config.steps = {8, 16, 32, 64, 128};  // h λ = 6.25, 3.125, 1.56, 0.78, 0.39
  config.integrators = {Integrator::kForwardEuler, Integrator::kBackwardEuler};
  const StudyResult r = MustRun(config);
  for (const StudyRow* row : RowsOf(r, Integrator::kForwardEuler)) {
    EXPECT_EQ(row->unstable, row->h * config.decay_rate > 2) << row->h;
    EXPECT_NEAR(row->area_factor, 1 - row->h * config.decay_rate, 1e-12);
  }
  for (const StudyRow* row : RowsOf(r, Integrator::kBackwardEuler)) {
    EXPECT_FALSE(row->unstable) << row->h;
    EXPECT_EQ(row->newton_failures, 0);
    EXPECT_LT(row->max_error, 1.0);
    EXPECT_NEAR(row->area_factor, 1 / (1 + row->h * config.decay_rate), 1e-12);
  }
  const IntegratorSummary* fe = FindSummary(r, Integrator::kForwardEuler);
  const IntegratorSummary* be = FindSummary(r, Integrator::kBackwardEuler);
  ASSERT_NE(fe, nullptr);
  ASSERT_NE(be, nullptr);
  ASSERT_TRUE(fe->largest_unstable_h.has_value());
  EXPECT_DOUBLE_EQ(*fe->largest_unstable_h, 1.0 / 8);
  EXPECT_FALSE(be->largest_unstable_h.has_value());
}

TEST(StudyDecay, NewtonFailureMarksRowUnstable) {
  for (Integrator integrator : {Integrator::kBackwardEuler, Integrator::kImplicitMidpoint}) {
    StudyConfig config;
    config.problem = StudyProblem::kDecay;
    config.integrators = {integrator};
    config.newton.max_iterations = 1;  // cannot confirm convergence
    config.steps = {16};
    const StudyResult r = MustRun(config);
    ASSERT_EQ(r.rows.size(), 1u);
    EXPECT_TRUE(r.rows[0].unstable) << IntegratorName(integrator);
    EXPECT_EQ(r.rows[0].newton_failures, 16) << IntegratorName(integrator);  // every step
    const std::string& note = r.summaries[0].note;
    EXPECT_NE(note.find("Newton did not converge on 16 step(s)"), std::string::npos) << note;
  }
}

// Implicit midpoint on the stiff decay: A-stable at every λh, its one-step
// factor (1 - λh/2) / (1 + λh/2) is the area factor, and it is not
// L-stable: at λh > 2 the factor is negative (the solution oscillates).
TEST(StudyDecay, ImplicitMidpointIsAStableWithTheCayleyFactor) {
  StudyConfig config;
  config.problem = StudyProblem::kDecay;
  config.decay_rate = 50;
  config.steps = {8, 16, 32, 64, 128};  // h λ = 6.25, 3.125, 1.56, 0.78, 0.39
  config.integrators = {Integrator::kImplicitMidpoint};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 5u);
  for (const StudyRow& row : r.rows) {
    const double lh = row.h * config.decay_rate;
    const double factor = (1 - lh / 2) / (1 + lh / 2);
    EXPECT_FALSE(row.unstable) << row.h;
    EXPECT_EQ(row.newton_failures, 0);
    EXPECT_NEAR(row.area_factor, factor, 1e-12) << row.h;
    EXPECT_NEAR(row.final_error, std::abs(std::pow(factor, row.steps) - std::exp(-50.0)), 1e-12)
        << row.h;
  }
}

// ---------------------------------------------------------------------------
// Blow-up: exploding rows are unstable, stop, and report finite numbers.

// Every number of the row is finite.
void ExpectFinite(const StudyRow& row) {
  const std::string what = absl::StrCat(IntegratorName(row.integrator), " steps=", row.steps);
  EXPECT_TRUE(std::isfinite(row.h)) << what;
  EXPECT_TRUE(std::isfinite(row.final_error)) << what;
  EXPECT_TRUE(std::isfinite(row.max_error)) << what;
  EXPECT_TRUE(std::isfinite(row.drift.value_or(0))) << what;
  EXPECT_TRUE(std::isfinite(row.max_drift.value_or(0))) << what;
  for (double d : row.lap_max_drift) EXPECT_TRUE(std::isfinite(d)) << what;
  EXPECT_TRUE(std::isfinite(row.area_factor)) << what;
  EXPECT_TRUE(std::isfinite(row.wall_seconds)) << what;
}

void ExpectFinite(const StudyResult& r) {
  EXPECT_TRUE(std::isfinite(r.duration));
  for (const StudyRow& row : r.rows) ExpectFinite(row);
  for (const IntegratorSummary& s : r.summaries) {
    EXPECT_TRUE(std::isfinite(s.observed_order.value_or(0))) << IntegratorName(s.integrator);
    EXPECT_TRUE(std::isfinite(s.largest_unstable_h.value_or(0))) << IntegratorName(s.integrator);
  }
}

// The first step k at which a radius growing by `factor` per step exceeds
// kBlowUpFactor.
int64_t FirstStepAbove(double factor) {
  int64_t k = 1;
  while (std::pow(factor, static_cast<double>(k)) <= kBlowUpFactor) ++k;
  return k;
}

// Issue 9, defect 6: midpoint over 10^4 laps returned final_error = inf and
// 6.5e25 with unstable = false. Midpoint multiplies the circle's radius by
// |1 + ih - h²/2| = sqrt(1 + h⁴/4) per step, so it blows up; so does
// forward Euler (sqrt(1 + h²)). RK4, backward Euler and the symplectic
// methods (implicit midpoint among them) stay bounded at these h.
TEST(StudyBlowUp, CircleOverTenThousandLapsMarksExplodingRowsAndStaysFinite) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.steps = {16, 32};
  config.laps = 1e4;
  const StudyResult r = MustRun(config);
  ExpectFinite(r);
  ASSERT_EQ(r.rows.size(), 2 * kIntegratorCount);
  for (const StudyRow& row : r.rows) {
    const double h2 = row.h * row.h;
    switch (row.integrator) {
      case Integrator::kForwardEuler:
      case Integrator::kMidpoint: {
        const double factor =
            std::sqrt(row.integrator == Integrator::kMidpoint ? 1 + h2 * h2 / 4 : 1 + h2);
        EXPECT_TRUE(row.unstable) << IntegratorName(row.integrator) << " " << row.steps;
        ASSERT_TRUE(row.blow_up_step.has_value()) << IntegratorName(row.integrator);
        EXPECT_EQ(*row.blow_up_step, FirstStepAbove(factor)) << IntegratorName(row.integrator);
        // Measured at the blow-up step: radius just past the bound.
        ASSERT_TRUE(row.drift.has_value());
        EXPECT_GT(1 + *row.drift, kBlowUpFactor);
        EXPECT_LE(1 + *row.drift, kBlowUpFactor * factor * (1 + 1e-9));
        EXPECT_LE(row.final_error, 1 + kBlowUpFactor * factor);
        EXPECT_EQ(row.force_evaluations,
                  *row.blow_up_step * ForceEvaluationsPerStep(row.integrator));
        break;
      }
      case Integrator::kBackwardEuler:
      case Integrator::kRk4:
      case Integrator::kSymplecticEuler:
      case Integrator::kLeapfrog:
      case Integrator::kImplicitMidpoint:
        EXPECT_FALSE(row.unstable) << IntegratorName(row.integrator) << " " << row.steps;
        EXPECT_FALSE(row.blow_up_step.has_value()) << IntegratorName(row.integrator);
        EXPECT_EQ(row.steps, row.h > 0.3 ? 160'000 : 320'000);  // total over the laps
        break;
    }
  }
  const IntegratorSummary* midpoint = FindSummary(r, Integrator::kMidpoint);
  ASSERT_NE(midpoint, nullptr);
  EXPECT_FALSE(midpoint->observed_order.has_value());  // no stable rows to fit
  EXPECT_EQ(midpoint->rows_used, 0);
  ASSERT_TRUE(midpoint->largest_unstable_h.has_value());
  EXPECT_DOUBLE_EQ(*midpoint->largest_unstable_h, 6.283185307179586 / 16);
  EXPECT_NE(midpoint->note.find("2 row(s) blew up"), std::string::npos) << midpoint->note;
}

// One and ten steps over 10^6 s, the longest duration, with every
// integrator that applies; every number of the result is finite.
StudyResult RunHugeSteps(StudyProblem problem, double decay_rate = 50) {
  StudyConfig config;
  config.problem = problem;
  config.duration = 1e6;
  config.decay_rate = decay_rate;
  config.steps = {1, 10};
  const StudyResult r = MustRun(config);
  ExpectFinite(r);
  return r;
}

// The oscillator at h = 10^5 and 10^6 s: RK4's amplification is ~h⁴/24
// (4e22 at 10^6), so ten steps at 10^5 overflowed. Every explicit method
// blows up on its first step; backward Euler (|1 / (1 - ih)| < 1) and
// implicit midpoint (|(1 + ih/2) / (1 - ih/2)| = 1) do not.
TEST(StudyBlowUp, OscillatorHugeStepsBlowUpOnTheFirstStep) {
  const StudyResult r = RunHugeSteps(StudyProblem::kOscillator);
  for (const StudyRow& row : r.rows) {
    const std::string what = absl::StrCat(IntegratorName(row.integrator), " ", row.steps);
    if (row.integrator == Integrator::kBackwardEuler) {
      EXPECT_FALSE(row.blow_up_step.has_value()) << what;
      continue;
    }
    if (row.integrator == Integrator::kImplicitMidpoint) {
      EXPECT_FALSE(row.unstable) << what;
      ASSERT_TRUE(row.drift.has_value()) << what;
      EXPECT_LT(std::abs(*row.drift), 1e-12) << what;  // a rotation, however large h
      continue;
    }
    ASSERT_TRUE(row.blow_up_step.has_value()) << what;
    EXPECT_EQ(*row.blow_up_step, 1) << what;
    EXPECT_TRUE(row.unstable) << what;
  }
}

// Stiff decay with λh = 10^11 and 10^12: the explicit amplification factors
// are ~λh (euler) to ~(λh)⁴/24 (rk4) per step, so ten steps overflowed to
// inf and NaN. Now each blows up on step 1 while backward Euler is stable.
// Implicit midpoint is A-stable but not L-stable: its factor
// (1 - λh/2) / (1 + λh/2) is stable but near -1, so |y_N| stays near 1.
TEST(StudyBlowUp, DecayWithHugeLambdaHStaysFinite) {
  const StudyResult r = RunHugeSteps(StudyProblem::kDecay, /*decay_rate=*/1e6);
  for (const StudyRow& row : r.rows) {
    if (row.integrator == Integrator::kBackwardEuler) {
      EXPECT_FALSE(row.unstable) << row.steps;
      EXPECT_LT(row.final_error, 1e-10);
    } else if (row.integrator == Integrator::kImplicitMidpoint) {
      const double lh = 1e6 * row.h;
      EXPECT_FALSE(row.unstable) << row.steps;
      // |y_N - e^(-λT)| = |R|^N (e^(-10^12) is 0).
      EXPECT_NEAR(row.final_error, std::pow((lh / 2 - 1) / (lh / 2 + 1), row.steps), 1e-9)
          << row.steps;
    } else {
      ASSERT_TRUE(row.blow_up_step.has_value()) << IntegratorName(row.integrator);
      EXPECT_EQ(*row.blow_up_step, 1);
      EXPECT_GT(row.final_error, kBlowUpFactor);
    }
  }
}

// The field problem: rotation about the z axis, (−y, x, 0), from (1, 0, 0).
// The reference stays on the unit circle, at most 2 from the start, so the
// blow-up ball has radius 20; forward Euler at h = 100/8 multiplies the
// radius by sqrt(1 + h²) ≈ 12.5 per step and leaves it on step 2.
void RotationFlow(double, const double x[3], double v[3], double jac[3][3]) {
  v[0] = -x[1];
  v[1] = x[0];
  v[2] = 0;
  if (jac == nullptr) return;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) jac[i][j] = 0;
  }
  jac[0][1] = -1;
  jac[1][0] = 1;
}

TEST(StudyBlowUp, FieldPathThatLeavesTheReferenceScaleIsUnstable) {
  StudyConfig config;
  config.problem = StudyProblem::kField;
  config.field_velocity = RotationFlow;
  config.field_start = {1, 0, 0};
  config.duration = 100;
  config.steps = {8, 4096};
  config.integrators = {Integrator::kForwardEuler, Integrator::kRk4};
  const StudyResult r = MustRun(config);
  ExpectFinite(r);
  ASSERT_EQ(r.rows.size(), 4u);
  const StudyRow& coarse_euler = r.rows[0];
  ASSERT_TRUE(coarse_euler.blow_up_step.has_value());
  EXPECT_EQ(*coarse_euler.blow_up_step, 2);
  EXPECT_TRUE(coarse_euler.unstable);
  const StudyRow& fine_rk4 = r.rows[3];
  EXPECT_FALSE(fine_rk4.unstable);
  EXPECT_LT(fine_rk4.final_error, 1e-6);
}

void NanFlow(double, const double[3], double v[3], double jac[3][3]) {
  v[0] = v[1] = v[2] = std::nan("");
  if (jac != nullptr) jac[0][0] = std::nan("");
}

TEST(StudyBlowUp, FieldWhoseReferenceIsNotFiniteIsInvalidArgument) {
  StudyConfig config;
  config.problem = StudyProblem::kField;
  config.field_velocity = NanFlow;
  absl::StatusOr<StudyResult> r = RunConvergenceStudy(config);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  EXPECT_NE(r.status().message().find("field"), absl::string_view::npos) << r.status();
}

// ---------------------------------------------------------------------------
// Validation, budget, cancellation.

TEST(StudyValidation, EachBadFieldIsInvalidArgumentNamingIt) {
  struct Case {
    const char* field;
    std::function<void(StudyConfig*)> mutate;
  };
  const Case cases[] = {
      {"problem", [](StudyConfig* c) { c->problem = static_cast<StudyProblem>(9); }},
      {"integrators[0]", [](StudyConfig* c) { c->integrators = {static_cast<Integrator>(42)}; }},
      {"integrators[1]",
       [](StudyConfig* c) {
         c->integrators = {Integrator::kRk4, Integrator::kRk4};
       }},
      {"steps", [](StudyConfig* c) { c->steps.clear(); }},
      {"steps[1]",
       [](StudyConfig* c) {
         c->steps = {16, 0};
       }},
      {"steps[0]", [](StudyConfig* c) { c->steps = {10'000'001}; }},
      {"laps", [](StudyConfig* c) { c->laps = 0; }},
      {"laps", [](StudyConfig* c) { c->laps = 1e5; }},
      {"laps", [](StudyConfig* c) { c->laps = std::nan(""); }},
      {"duration", [](StudyConfig* c) { c->duration = -1; }},
      {"duration", [](StudyConfig* c) { c->duration = std::numeric_limits<double>::infinity(); }},
      {"decay_rate", [](StudyConfig* c) { c->decay_rate = 0; }},
      {"decay_rate", [](StudyConfig* c) { c->decay_rate = 2e6; }},
      {"newton.tolerance", [](StudyConfig* c) { c->newton.tolerance = 0; }},
      {"newton.max_iterations", [](StudyConfig* c) { c->newton.max_iterations = 0; }},
      {"max_total_steps", [](StudyConfig* c) { c->max_total_steps = 0; }},
      {"field_velocity", [](StudyConfig* c) { c->problem = StudyProblem::kField; }},
      {"field_start[2]",
       [](StudyConfig* c) {
         c->problem = StudyProblem::kField;
         c->field_velocity = AbcFlow;
         c->field_start[2] = std::numeric_limits<double>::infinity();
       }},
  };
  for (const Case& c : cases) {
    StudyConfig config;
    c.mutate(&config);
    absl::StatusOr<StudyResult> r = RunConvergenceStudy(config);
    ASSERT_FALSE(r.ok()) << c.field;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << c.field << r.status();
    EXPECT_NE(r.status().message().find(c.field), absl::string_view::npos)
        << c.field << ": " << r.status();
  }
  // The defaults are valid.
  EXPECT_TRUE(RunConvergenceStudy(StudyConfig()).ok());
}

TEST(StudyValidation, ExplicitSecondOrderOnlyOnDecayIsFailedPrecondition) {
  StudyConfig config;
  config.problem = StudyProblem::kDecay;
  config.integrators = {Integrator::kSymplecticEuler};
  EXPECT_EQ(RunConvergenceStudy(config).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(StudyValidation, TooManyStepsIsResourceExhaustedBeforeAnyWork) {
  int polls = 0;
  auto count_polls = [&polls]() {
    ++polls;
    return false;
  };
  StudyConfig config;
  config.steps = {10'000'000};  // 7 integrators x 10^7 > 5 x 10^7
  absl::StatusOr<StudyResult> r = RunConvergenceStudy(config, count_polls);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted) << r.status();
  EXPECT_NE(r.status().message().find("max_total_steps"), absl::string_view::npos);
  EXPECT_EQ(polls, 0);

  config.steps = {16, 32};
  // circle: (1600 + 3200) x 7 = 33600 steps, each row forward, back, timed
  // and twice for its volume: 168000.
  config.laps = 100;
  config.max_total_steps = 167'999;
  EXPECT_EQ(RunConvergenceStudy(config).status().code(), absl::StatusCode::kResourceExhausted);
  config.max_total_steps = 168'000;
  EXPECT_TRUE(RunConvergenceStudy(config).ok());
}

TEST(StudyValidation, CancelReturnsCancelled) {
  StudyConfig config;
  EXPECT_EQ(RunConvergenceStudy(config, [] { return true; }).status().code(),
            absl::StatusCode::kCancelled);
  int polls = 0;
  absl::StatusOr<StudyResult> r = RunConvergenceStudy(config, [&polls] { return ++polls > 3; });
  EXPECT_EQ(r.status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(polls, 4);  // polled between rows: stopped at the fourth
}

TEST(StudyProblemName, ParseRoundTrip) {
  for (StudyProblem p : {StudyProblem::kCircle, StudyProblem::kOscillator, StudyProblem::kDecay,
                         StudyProblem::kField}) {
    absl::StatusOr<StudyProblem> parsed = ParseStudyProblem(StudyProblemName(p));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, p);
  }
  EXPECT_EQ(ParseStudyProblem("orbit").status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace eddy
