#include "server/analysis/study.h"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace eddy {
namespace {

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
  ASSERT_EQ(r.summaries.size(), 6u);
  for (const IntegratorSummary& s : r.summaries) {
    EXPECT_FALSE(s.skipped) << IntegratorName(s.integrator);
    EXPECT_EQ(s.rows_used, 4) << IntegratorName(s.integrator);
    EXPECT_NEAR(s.observed_order, NominalOrder(s.integrator), 0.15)
        << StudyProblemName(problem) << " " << IntegratorName(s.integrator);
  }
}

TEST(StudyOrders, CircleGivesNominalOrders) { ExpectNominalOrders(StudyProblem::kCircle); }

TEST(StudyOrders, OscillatorGivesNominalOrders) { ExpectNominalOrders(StudyProblem::kOscillator); }

TEST(StudyOrders, SymplecticEulerSuperconvergesAtWholeLaps) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.laps = 1;
  config.integrators = {Integrator::kSymplecticEuler};
  config.steps = {256, 512, 1024, 2048};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.summaries.size(), 1u);
  EXPECT_NEAR(r.summaries[0].observed_order, 2, 0.15);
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
  EXPECT_NEAR(rk4->observed_order, 4, 0.15);
  const IntegratorSummary* midpoint = FindSummary(r, Integrator::kMidpoint);
  ASSERT_NE(midpoint, nullptr);
  EXPECT_NEAR(midpoint->observed_order, 2, 0.15);
  // Steps are powers of two, so every step is compared: max >= final.
  for (const StudyRow& row : r.rows) {
    EXPECT_GE(row.max_error, row.final_error);
    EXPECT_TRUE(std::isnan(row.drift));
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
  EXPECT_EQ(r.rows.size(), 4u * 2u);

  config.integrators = {Integrator::kRk4, Integrator::kLeapfrog};
  absl::StatusOr<StudyResult> explicit_request = RunConvergenceStudy(config);
  EXPECT_EQ(explicit_request.status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(ObservedOrder, LeastSquaresSlope) {
  std::vector<double> h = {0.1, 0.05, 0.025, 0.0125};
  std::vector<double> err;
  for (double x : h) err.push_back(3 * std::pow(x, 2.5));
  EXPECT_NEAR(ObservedOrder(h, err), 2.5, 1e-12);
  EXPECT_TRUE(std::isnan(ObservedOrder({0.1}, {0.01})));
  EXPECT_TRUE(std::isnan(ObservedOrder({0.1, 0.05}, {0.01})));
  EXPECT_TRUE(std::isnan(ObservedOrder({0.1, 0.05}, {0.01, 0.0})));
  EXPECT_TRUE(std::isnan(ObservedOrder({0.1, 0.1}, {0.01, 0.02})));
}

// ---------------------------------------------------------------------------
// Closed forms for the circle and the oscillator.

// Forward Euler multiplies (x, y) by [[1, -h], [h, 1]] = sqrt(1 + h²) R.
TEST(StudyCircle, ForwardEulerRadiusMatchesClosedForm) {
  StudyConfig config;
  config.problem = StudyProblem::kCircle;
  config.integrators = {Integrator::kForwardEuler};
  config.laps = 3;
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), config.steps.size());
  for (const StudyRow& row : r.rows) {
    const double expected = std::pow(1 + row.h * row.h, row.steps / 2.0);
    EXPECT_NEAR((1 + row.drift) / expected, 1, 1e-12) << row.steps;
    EXPECT_EQ(row.force_evaluations, row.steps);
  }
}

// One-step area factors on x'' = -x: symplectic maps 1; forward Euler
// 1 + h²; backward Euler 1 / (1 + h²); midpoint |1 + ih - h²/2|² = 1 + h⁴/4.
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
        expected = 1;
        break;
    }
    EXPECT_NEAR(row.area_factor, expected, 1e-9)
        << IntegratorName(row.integrator) << " h=" << row.h;
  }
  // The same holds on the circle (first-order form for Euler).
  config.problem = StudyProblem::kCircle;
  config.integrators = {Integrator::kForwardEuler, Integrator::kSymplecticEuler};
  const StudyResult c = MustRun(config);
  for (const StudyRow& row : c.rows) {
    const double expected = row.integrator == Integrator::kForwardEuler ? 1 + row.h * row.h : 1.0;
    EXPECT_NEAR(row.area_factor, expected, 1e-9) << IntegratorName(row.integrator);
  }
}

// Over 10 laps symplectic Euler's energy error oscillates with a bounded
// amplitude (~h/2) while forward Euler's grows as (1 + h²)^k.
TEST(StudyOscillator, SymplecticEnergyBoundedForwardEulerGrows) {
  StudyConfig config;
  config.problem = StudyProblem::kOscillator;
  config.laps = 10;      // duration 20π
  config.steps = {640};  // 64 steps per lap
  config.integrators = {Integrator::kSymplecticEuler, Integrator::kForwardEuler};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 2u);
  const StudyRow& se = r.rows[0];
  const StudyRow& fe = r.rows[1];
  ASSERT_EQ(se.integrator, Integrator::kSymplecticEuler);
  ASSERT_EQ(se.lap_max_drift.size(), 10u);
  ASSERT_EQ(fe.lap_max_drift.size(), 10u);
  const double h = se.h;
  EXPECT_NEAR(h, 6.283185307179586 / 64, 1e-15);
  for (double lap : se.lap_max_drift) EXPECT_LE(lap, 1.1 * se.lap_max_drift[0]);
  EXPECT_LE(se.lap_max_drift[9], 1.1 * se.lap_max_drift[0]);
  EXPECT_GT(se.lap_max_drift[0], 0.1 * h);  // the bound is not vacuous
  EXPECT_LE(se.max_drift, h);

  for (size_t i = 1; i < fe.lap_max_drift.size(); ++i) {
    EXPECT_GT(fe.lap_max_drift[i], fe.lap_max_drift[i - 1]) << "lap " << i;
  }
  EXPECT_NEAR((1 + fe.drift) / std::pow(1 + h * h, fe.steps), 1, 1e-12);
  EXPECT_NEAR(fe.max_drift, fe.drift, 1e-12 * fe.drift);  // monotone: max is the last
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
        expected = 200;  // linear: 2 Newton iterations (update, confirm)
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
  StudyConfig config;
  config.problem = StudyProblem::kDecay;
  config.integrators = {Integrator::kBackwardEuler};
  config.newton.max_iterations = 1;  // cannot confirm convergence
  config.steps = {16};
  const StudyResult r = MustRun(config);
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_TRUE(r.rows[0].unstable);
  EXPECT_GT(r.rows[0].newton_failures, 0);
  EXPECT_NE(r.summaries[0].note.find("Newton"), std::string::npos);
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
  config.steps = {10'000'000};  // 6 integrators x 10^7 > 5 x 10^7
  absl::StatusOr<StudyResult> r = RunConvergenceStudy(config, count_polls);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted) << r.status();
  EXPECT_NE(r.status().message().find("max_total_steps"), absl::string_view::npos);
  EXPECT_EQ(polls, 0);

  config.steps = {16, 32};
  config.laps = 100;  // circle: (1600 + 3200) x 6 = 28800 steps
  config.max_total_steps = 28'799;
  EXPECT_EQ(RunConvergenceStudy(config).status().code(), absl::StatusCode::kResourceExhausted);
  config.max_total_steps = 28'800;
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
