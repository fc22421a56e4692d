#include "server/integrate/integrators.h"

#include <cmath>
#include <iterator>

#include "gtest/gtest.h"
#include "server/integrate/vecn.h"

namespace eddy {
namespace {

using V1 = VecN<double, 1>;
using V2 = VecN<double, 2>;
using V3 = VecN<double, 3>;
using M1 = MatN<double, 1>;
using M3 = MatN<double, 3>;

// ---------------------------------------------------------------------------
// Names and properties.

TEST(IntegratorName, UnknownNameIsInvalidArgument) {
  for (absl::string_view bad : {"", "rk5", "RK4", "euler ", "verlet"}) {
    absl::StatusOr<Integrator> parsed = ParseIntegrator(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_EQ(parsed.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(parsed.status().message().find("unknown integrator"), absl::string_view::npos);
  }
}

// The expected row of each method, from the maths (DESIGN.md: orders 1, 1,
// 2, 4, 1, 2; implicit midpoint 2). A switch without default: a new enumerator does not compile
// here until its expected row is written.
IntegratorInfo ExpectedRow(Integrator i) {
  using K = IntegratorKind;
  using S = Stepping;
  switch (i) {
    case Integrator::kForwardEuler:
      return {i, "euler", 1, 1, K::kFirstOrder, S::kExplicit, true};
    case Integrator::kBackwardEuler:
      return {i, "backward-euler", 1, 1, K::kFirstOrder, S::kImplicit, true};
    case Integrator::kMidpoint:
      return {i, "midpoint", 2, 2, K::kFirstOrder, S::kExplicit, true};
    case Integrator::kRk4:
      return {i, "rk4", 4, 4, K::kFirstOrder, S::kExplicit, true};
    case Integrator::kSymplecticEuler:
      return {i, "symplectic-euler", 1, 1, K::kSecondOrderOnly, S::kExplicit, true};
    case Integrator::kLeapfrog:
      return {i, "leapfrog", 2, 1, K::kSecondOrderOnly, S::kExplicit, false};
    case Integrator::kImplicitMidpoint:
      return {i, "implicit-midpoint", 2, 1, K::kFirstOrder, S::kImplicit, true};
  }
  return {};
}

TEST(IntegratorTable, CompleteAndConsistent) {
  // Every enumerator once, in enum order: row k is enumerator k, and the
  // last enumerator is the last row.
  ASSERT_EQ(kIntegratorCount, static_cast<size_t>(Integrator::kImplicitMidpoint) + 1);
  const int orders[] = {1, 1, 2, 4, 1, 2, 2};
  for (size_t k = 0; k < kIntegratorCount; ++k) {
    const IntegratorInfo& row = kIntegrators[k];
    const Integrator i = row.integrator;
    EXPECT_EQ(static_cast<size_t>(i), k);
    EXPECT_EQ(kAllIntegrators[k], i);
    EXPECT_EQ(&GetIntegratorInfo(i), &row);
    EXPECT_TRUE(IsValidIntegrator(i));
    const IntegratorInfo expected = ExpectedRow(i);
    EXPECT_EQ(row.name, expected.name) << k;
    EXPECT_EQ(row.nominal_order, expected.nominal_order) << row.name;
    EXPECT_EQ(row.nominal_order, orders[k]) << row.name;
    EXPECT_EQ(row.force_evaluations_per_step, expected.force_evaluations_per_step) << row.name;
    EXPECT_EQ(row.kind, expected.kind) << row.name;
    EXPECT_EQ(row.stepping, expected.stepping) << row.name;
    EXPECT_EQ(row.allows_velocity_dependent_force, expected.allows_velocity_dependent_force)
        << row.name;
    // The accessors read the row; names round-trip.
    EXPECT_EQ(IntegratorName(i), row.name);
    EXPECT_EQ(NominalOrder(i), row.nominal_order);
    EXPECT_EQ(ForceEvaluationsPerStep(i), row.force_evaluations_per_step);
    EXPECT_EQ(IsSecondOrderOnly(i), row.kind == IntegratorKind::kSecondOrderOnly);
    EXPECT_EQ(IsImplicit(i), row.stepping == Stepping::kImplicit);
    EXPECT_EQ(IsExplicitFirstOrder(i), !IsSecondOrderOnly(i) && !IsImplicit(i));
    absl::StatusOr<Integrator> parsed = ParseIntegrator(row.name);
    ASSERT_TRUE(parsed.ok()) << parsed.status();
    EXPECT_EQ(*parsed, i);
  }
}

TEST(IntegratorTable, ValuesOutsideTheEnumAreUnknown) {
  for (int bad : {-1, 7, 42}) {
    const Integrator i = static_cast<Integrator>(bad);
    EXPECT_FALSE(IsValidIntegrator(i)) << bad;
    EXPECT_EQ(IntegratorName(i), "unknown");
    EXPECT_EQ(NominalOrder(i), 0);
    EXPECT_EQ(ForceEvaluationsPerStep(i), 0);
    EXPECT_FALSE(IsSecondOrderOnly(i));
    EXPECT_FALSE(IsImplicit(i));
    EXPECT_FALSE(IsExplicitFirstOrder(i));
  }
}

TEST(IntegratorTable, MessagesListTheTablesNames) {
  const absl::Status unknown = ParseIntegrator("verlet").status();
  EXPECT_NE(unknown.message().find(
                "expected one of euler, backward-euler, midpoint, rk4, symplectic-euler, leapfrog, "
                "implicit-midpoint"),
            absl::string_view::npos)
      << unknown;
  EXPECT_EQ(FirstOrderIntegratorNames(),
            "euler, backward-euler, midpoint, rk4 or implicit-midpoint");
  EXPECT_EQ(JoinIntegratorNames([](Integrator i) { return i == Integrator::kRk4; }, " or "), "rk4");
  EXPECT_EQ(JoinIntegratorNames([](Integrator) { return false; }), "");
}

TEST(CheckForceCompatible, LeapfrogWithVelocityDependentForceFails) {
  absl::Status s = CheckForceCompatible(Integrator::kLeapfrog, true);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("leapfrog requires a force independent of velocity"),
            absl::string_view::npos)
      << s;
  EXPECT_NE(s.message().find("symplectic-euler"), absl::string_view::npos) << s;
  EXPECT_TRUE(CheckForceCompatible(Integrator::kLeapfrog, false).ok());
  for (Integrator i : kAllIntegrators) {
    if (i == Integrator::kLeapfrog) continue;
    EXPECT_TRUE(CheckForceCompatible(i, true).ok()) << IntegratorName(i);
  }
}

// ---------------------------------------------------------------------------
// VecN / MatN / SolveLinear.

TEST(VecN, Arithmetic) {
  const V3 a{{1, 2, 3}};
  const V3 b{{4, -5, 6}};
  EXPECT_EQ(a + b, (V3{{5, -3, 9}}));
  EXPECT_EQ(a - b, (V3{{-3, 7, -3}}));
  EXPECT_EQ(-a, (V3{{-1, -2, -3}}));
  EXPECT_EQ(2.0 * a, (V3{{2, 4, 6}}));
  EXPECT_EQ(a / 2.0, (V3{{0.5, 1, 1.5}}));
  EXPECT_EQ(Dot(a, b), 12.0);  // 4 - 10 + 18
  EXPECT_DOUBLE_EQ(Norm(V2{{3, 4}}), 5);
  EXPECT_EQ(V3::Zero(), (V3{{0, 0, 0}}));
}

TEST(MatN, Products) {
  M3 a;
  for (int i = 0; i < 9; ++i) a.m[i] = i + 1;  // [[1,2,3],[4,5,6],[7,8,9]]
  EXPECT_EQ((a * V3{{1, 0, -1}}), (V3{{-2, -2, -2}}));
  EXPECT_EQ((a * M3::Identity()).m, a.m);
  const M3 sq = a * a;
  EXPECT_EQ(sq(0, 0), 30);   // 1*1 + 2*4 + 3*7
  EXPECT_EQ(sq(2, 1), 126);  // 7*2 + 8*5 + 9*8
  EXPECT_EQ((a + 2.0 * M3::Identity())(1, 1), 7);
}

TEST(SolveLinear, KnownSystemNeedingPivoting) {
  // a(0,0) = 0: fails without row pivoting. Solution x = (1, -2, 3).
  M3 a;
  a.m = {0, 2, 1, 1, 1, 1, 2, 1, -1};
  const V3 x_true{{1, -2, 3}};
  const V3 b = a * x_true;
  V3 x;
  ASSERT_TRUE(SolveLinear(a, b, &x));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[i], x_true[i], 1e-14);
  EXPECT_NEAR(Determinant(a), 5.0, 1e-14);  // 0*(-2) - 2*(-3) + 1*(-1)
}

TEST(SolveLinear, SingularSystemReturnsFalse) {
  M3 a;
  a.m = {1, 2, 3, 2, 4, 6, 1, 0, 1};  // row 1 = 2 * row 0
  V3 x{{7, 7, 7}};
  EXPECT_FALSE(SolveLinear(a, V3{{1, 2, 3}}, &x));
  EXPECT_EQ(x, (V3{{7, 7, 7}}));  // untouched
  EXPECT_FALSE(SolveLinear(M3::Zero(), V3{{1, 0, 0}}, &x));
  EXPECT_EQ(Determinant(a), 0.0);
}

// ---------------------------------------------------------------------------
// One-step local errors against closed forms.

// y' = y from y = 1: each explicit method is a truncated Taylor series of
// e^h, so one step equals the polynomial and the local error is
// ~h^{p+1}/(p+1)!.
TEST(LocalError, ExplicitMethodsOnExponentialMatchTaylorPolynomials) {
  auto f = [](double, const V1& y) { return y; };
  for (double h : {0.1, 0.05, 0.025}) {
    const V1 y0{{1.0}};
    EXPECT_NEAR(StepForwardEuler(f, 0.0, y0, h)[0], 1 + h, 1e-15);
    EXPECT_NEAR(StepMidpoint(f, 0.0, y0, h)[0], 1 + h + h * h / 2, 1e-15);
    EXPECT_NEAR(StepRk4(f, 0.0, y0, h)[0], 1 + h + h * h / 2 + h * h * h / 6 + h * h * h * h / 24,
                1e-15);
    const double e = std::exp(h);
    EXPECT_NEAR((e - StepForwardEuler(f, 0.0, y0, h)[0]) / (h * h / 2), 1, h);
    EXPECT_NEAR((e - StepMidpoint(f, 0.0, y0, h)[0]) / (h * h * h / 6), 1, h);
    EXPECT_NEAR((e - StepRk4(f, 0.0, y0, h)[0]) / (h * h * h * h * h / 120), 1, h);
  }
}

// Nonlinear and time-dependent: y' = -y^2 + t, checked against a
// high-accuracy reference (RK4 with 1000 substeps). Halving h must divide
// the local error by 2^{p+1}.
TEST(LocalError, HalvingStepDividesLocalErrorByTwoToOrderPlusOne) {
  auto f = [](double t, const double& y) { return -y * y + t; };
  auto reference = [&](double h) {
    double y = 1.0;
    const int n = 1000;
    for (int i = 0; i < n; ++i) y = StepRk4(f, i * (h / n), y, h / n);
    return y;
  };
  const double h = 0.01;
  auto order_of = [&](auto step) {
    const double e1 = std::abs(step(h) - reference(h));
    const double e2 = std::abs(step(h / 2) - reference(h / 2));
    return std::log2(e1 / e2) - 1;  // local error ~ h^{p+1}
  };
  EXPECT_NEAR(order_of([&](double k) { return StepForwardEuler(f, 0.0, 1.0, k); }), 1, 0.1);
  EXPECT_NEAR(order_of([&](double k) { return StepMidpoint(f, 0.0, 1.0, k); }), 2, 0.1);
  EXPECT_NEAR(order_of([&](double k) { return StepRk4(f, 0.0, 1.0, k); }), 4, 0.1);
}

// x'' = -x from (x, v) = (1, 0): exact (cos h, -sin h).
TEST(LocalError, SymplecticEulerAndLeapfrogClosedForms) {
  for (double h : {0.1, 0.01}) {
    V1 x{{1.0}}, v{{0.0}};
    StepSymplecticEuler([](const V1& xx, const V1&, double) { return -xx; }, 0.0, &x, &v, h);
    EXPECT_DOUBLE_EQ(x[0], 1.0);  // x1 = x0 + h v0
    EXPECT_DOUBLE_EQ(v[0], -h);   // v1 = v0 - h x1
    // Local errors: |x| h^2/2, |v| h^3/6.
    EXPECT_NEAR((x[0] - std::cos(h)) / (h * h / 2), 1, h);

    x = V1{{1.0}};
    v = V1{{0.0}};
    StepLeapfrog([](const V1& xx, double) { return -xx; }, 0.0, &x, &v, h);
    EXPECT_NEAR(x[0], 1 - h * h / 2, 1e-16);
    EXPECT_NEAR(v[0], -h + h * h * h / 4, 1e-16);
    // Local errors: x: h^4/24, v: h^3/12.
    EXPECT_NEAR((std::cos(h) - x[0]) / (h * h * h * h / 24), 1, h);
    EXPECT_NEAR((v[0] + std::sin(h)) / (h * h * h / 12), 1, h);
  }
}

TEST(Leapfrog, CachedVariantUsesOneEvaluationPerStepAndMatches) {
  int evaluations = 0;
  auto a = [&evaluations](const V2& x, double t) {
    ++evaluations;
    return V2{{-x[0] * (1 + 0.1 * t), -std::sin(x[1])}};
  };
  V2 x1{{1, 0.5}}, v1{{0, 0.2}}, x2 = x1, v2 = v1;
  const double h = 0.01;
  V2 acc = a(x2, 0.0);
  evaluations = 0;
  for (int k = 0; k < 100; ++k) StepLeapfrogCached(a, k * h, &x2, &v2, &acc, h);
  EXPECT_EQ(evaluations, 100);
  for (int k = 0; k < 100; ++k) StepLeapfrog(a, k * h, &x1, &v1, h);
  EXPECT_EQ(x1, x2);
  EXPECT_EQ(v1, v2);
}

// ---------------------------------------------------------------------------
// Backward Euler.

TEST(BackwardEuler, LinearDecayClosedForm) {
  const double lambda = 50, h = 0.1;
  auto f = [&](double, const V1& y) { return -lambda * y; };
  auto j = [&](double, const V1&) { return M1{{-lambda}}; };
  NewtonReport report;
  const V1 y1 = StepBackwardEuler(f, j, 0.0, V1{{1.0}}, h, NewtonOptions(), &report);
  EXPECT_NEAR(y1[0], 1 / (1 + h * lambda), 1e-15);
  EXPECT_TRUE(report.converged);
  // Linear: the first update is exact; the second confirms it.
  EXPECT_EQ(report.iterations, 2);
  EXPECT_EQ(report.function_evaluations, 2);
  EXPECT_EQ(report.jacobian_evaluations, 2);
}

TEST(BackwardEuler, NewtonConvergesOnNonlinearProblem) {
  // y' = -y^3, y = 1, h = 0.5: y1 solves z + 0.5 z^3 = 1.
  auto f = [](double, const V1& y) { return V1{{-y[0] * y[0] * y[0]}}; };
  auto j = [](double, const V1& y) { return M1{{-3 * y[0] * y[0]}}; };
  NewtonReport report;
  const V1 z = StepBackwardEuler(f, j, 0.0, V1{{1.0}}, 0.5, NewtonOptions(), &report);
  EXPECT_TRUE(report.converged);
  EXPECT_NEAR(z[0] + 0.5 * z[0] * z[0] * z[0], 1.0, 1e-15);
  EXPECT_GE(report.iterations, 3);   // nonlinear: more than the linear 2
  EXPECT_LE(report.iterations, 10);  // quadratic convergence
  EXPECT_EQ(report.function_evaluations, report.iterations);
  EXPECT_LT(report.residual_norm, 1e-6);
}

TEST(BackwardEuler, ReportsNonConvergenceWithOneIteration) {
  // y' = -y^3 from y = 10 with h = 1 (root near 2.0): one Newton step from
  // z = 10 lands far from the root.
  auto f = [](double, const V1& y) { return V1{{-y[0] * y[0] * y[0]}}; };
  auto j = [](double, const V1& y) { return M1{{-3 * y[0] * y[0]}}; };
  NewtonOptions options;
  options.max_iterations = 1;
  NewtonReport report;
  const V1 z = StepBackwardEuler(f, j, 0.0, V1{{10.0}}, 1.0, options, &report);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.iterations, 1);
  EXPECT_EQ(report.function_evaluations, 1);
  EXPECT_GT(std::abs(z[0] + z[0] * z[0] * z[0] - 10.0), 1.0);  // not the root
  EXPECT_TRUE(std::isfinite(z[0]));
}

TEST(BackwardEuler, TerminatesWhenNewtonDiverges) {
  // With h = 1, y = 0: G(z) = z - h f(z) = atan(z - 5). Newton on atan from
  // |z - 5| > 1.39 overshoots with growing amplitude and never converges.
  auto f = [](double, const V1& y) { return V1{{y[0] - std::atan(y[0] - 5)}}; };
  auto j = [](double, const V1& y) {
    const double d = y[0] - 5;
    return M1{{1 - 1 / (1 + d * d)}};
  };
  NewtonOptions options;
  options.max_iterations = 20;
  NewtonReport report;
  StepBackwardEuler(f, j, 0.0, V1{{0.0}}, 1.0, options, &report);
  EXPECT_FALSE(report.converged);
  EXPECT_LE(report.iterations, 20);
  EXPECT_LE(report.function_evaluations, 20);
}

TEST(BackwardEuler, SingularNewtonMatrixReturnsInput) {
  // f = y with h = 1: I - h J = 0.
  auto f = [](double, const V1& y) { return y; };
  auto j = [](double, const V1&) { return M1::Identity(); };
  NewtonReport report;
  const V1 z = StepBackwardEuler(f, j, 0.0, V1{{3.0}}, 1.0, NewtonOptions(), &report);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.iterations, 0);
  EXPECT_EQ(z[0], 3.0);
}

// ---------------------------------------------------------------------------
// Implicit midpoint.

using M2 = MatN<double, 2>;

// The cellular flow of stream function psi = sin x sin y (Taylor-Green in
// 2D): u = (dpsi/dy, -dpsi/dx) = (sin x cos y, -cos x sin y), divergence-
// free and nonlinear. Advection by it is Hamiltonian with H = psi and
// (x, y) conjugate, so a symplectic map of it preserves area.
V2 CellularFlow(double, const V2& p) {
  return V2{{std::sin(p[0]) * std::cos(p[1]), -std::cos(p[0]) * std::sin(p[1])}};
}
M2 CellularFlowJacobian(double, const V2& p) {
  const double sx = std::sin(p[0]), cx = std::cos(p[0]);
  const double sy = std::sin(p[1]), cy = std::cos(p[1]);
  return M2{{cx * cy, -sx * sy, sx * sy, -cx * cy}};
}

// det of the one-step map's Jacobian at p, by central differences with
// step delta (truncation O(delta^2), rounding O(eps / delta)).
template <typename Step>
double OneStepMapDeterminant(Step step, const V2& p, double delta) {
  M2 jacobian;
  for (int j = 0; j < 2; ++j) {
    V2 plus = p, minus = p;
    plus[j] += delta;
    minus[j] -= delta;
    const V2 a = step(plus), b = step(minus);
    for (int i = 0; i < 2; ++i) jacobian(i, j) = (a[i] - b[i]) / (2 * delta);
  }
  return Determinant(jacobian);
}

TEST(ImplicitMidpoint, LinearDecayClosedForm) {
  // y' = lambda y: y1 = (1 + h lambda / 2) / (1 - h lambda / 2) y.
  for (double lambda : {-50.0, -1.0, 0.5}) {
    const double h = 0.1;
    auto f = [&](double, const V1& y) { return lambda * y; };
    auto j = [&](double, const V1&) { return M1{{lambda}}; };
    NewtonReport report;
    const V1 y1 = StepImplicitMidpoint(f, j, 0.0, V1{{2.0}}, h, NewtonOptions(), &report);
    const double exact = (1 + h * lambda / 2) / (1 - h * lambda / 2) * 2.0;
    EXPECT_NEAR(y1[0], exact, 4e-16 * std::abs(exact)) << lambda;
    EXPECT_TRUE(report.converged);
    // Linear: the first update is exact; the second confirms it.
    EXPECT_EQ(report.iterations, 2);
    EXPECT_EQ(report.function_evaluations, 2);
    EXPECT_EQ(report.jacobian_evaluations, 2);
  }
}

// The Newton tolerance has a floor of a few ε of the arithmetic: float
// steps of a nonlinear problem converge with the default 1e-12 (below
// float's ε) instead of running to the cap; in double the tolerance the
// caller asks for still decides.
TEST(NewtonTolerance, FloatStepsConvergeWithTheDefaultTolerance) {
  using F2 = VecN<float, 2>;
  auto f = [](float, const F2& y) { return F2{{-y[1] - y[0] * y[0] * y[0], y[0]}}; };
  auto j = [](float, const F2& y) { return MatN<float, 2>{{-3 * y[0] * y[0], -1, 1, 0}}; };
  for (Integrator method : {Integrator::kBackwardEuler, Integrator::kImplicitMidpoint}) {
    F2 y{{0.8f, -0.3f}};
    for (int step = 0; step < 200; ++step) {
      NewtonReport report;
      y = StepFirstOrder(method, f, j, 0.0f, y, 0.05f, NewtonOptions(), &report);
      ASSERT_TRUE(report.converged) << IntegratorName(method) << " step " << step;
      EXPECT_LT(report.iterations, 10) << IntegratorName(method);
    }
  }
  // Double: 1e-12 takes more iterations than 1e-3 (the floor, 8.9e-16, is
  // below both).
  auto fd = [](double, const V2& y) { return V2{{-y[1] - y[0] * y[0] * y[0], y[0]}}; };
  auto jd = [](double, const V2& y) { return M2{{-3 * y[0] * y[0], -1, 1, 0}}; };
  NewtonOptions loose;
  loose.tolerance = 1e-3;
  NewtonReport tight_report, loose_report;
  StepFirstOrder(Integrator::kBackwardEuler, fd, jd, 0.0, V2{{0.8, -0.3}}, 0.3, NewtonOptions(),
                 &tight_report);
  StepFirstOrder(Integrator::kBackwardEuler, fd, jd, 0.0, V2{{0.8, -0.3}}, 0.3, loose,
                 &loose_report);
  EXPECT_TRUE(tight_report.converged);
  EXPECT_GT(tight_report.iterations, loose_report.iterations);
}

TEST(ImplicitMidpoint, RotationIsTheCayleyTransform) {
  // y' = A y, A = [[0, -1], [1, 0]]: y1 = (I - hA/2)^-1 (I + hA/2) y, a
  // rotation by 2 atan(h/2) with cos = (1 - h^2/4) / (1 + h^2/4) and
  // sin = h / (1 + h^2/4).
  auto f = [](double, const V2& y) { return V2{{-y[1], y[0]}}; };
  auto j = [](double, const V2&) { return M2{{0, -1, 1, 0}}; };
  const double h = 0.3, d = 1 + h * h / 4;
  const double c = (1 - h * h / 4) / d, s = h / d;
  const V2 y{{0.6, -0.8}};
  NewtonReport report;
  const V2 y1 = StepImplicitMidpoint(f, j, 0.0, y, h, NewtonOptions(), &report);
  EXPECT_TRUE(report.converged);
  EXPECT_NEAR(y1[0], c * y[0] - s * y[1], 1e-15);
  EXPECT_NEAR(y1[1], s * y[0] + c * y[1], 1e-15);
}

TEST(ImplicitMidpoint, ConservesOscillatorEnergyOverManySteps) {
  // q' = p, p' = -q: E = (q^2 + p^2) / 2 is a quadratic invariant, which
  // implicit midpoint conserves exactly; what is left is Newton's tolerance
  // and rounding. Backward Euler, for contrast, loses a factor 1 / (1 + h^2)
  // of it per step.
  auto f = [](double, const V2& y) { return V2{{y[1], -y[0]}}; };
  auto j = [](double, const V2&) { return M2{{0, 1, -1, 0}}; };
  const double h = 0.1;
  const int steps = 20000;  // ~318 periods
  V2 im{{1.0, 0.0}}, be = im;
  double max_drift = 0;
  for (int k = 0; k < steps; ++k) {
    NewtonReport report;
    im = StepImplicitMidpoint(f, j, k * h, im, h, NewtonOptions(), &report);
    ASSERT_TRUE(report.converged) << k;
    be = StepBackwardEuler(f, j, k * h, be, h, NewtonOptions(), nullptr);
    max_drift = std::max(max_drift, std::abs(Dot(im, im) / 2 - 0.5) / 0.5);
  }
  EXPECT_LT(max_drift, 1e-11);
  EXPECT_GT(std::abs(Dot(be, be) / 2 - 0.5), 0.1);
}

TEST(ImplicitMidpoint, ConservesRigidBodyCasimirAndEnergy) {
  // Euler's free rigid body m' = m x (I^-1 m), nonlinear, with two quadratic
  // invariants: |m|^2 and the energy m . I^-1 m (Hairer, Lubich & Wanner,
  // GNI, Sect. IV.1.4). Implicit midpoint conserves both (Thm. IV.2.1).
  const double inv_i[3] = {1 / 2.0, 1 / 1.0, 1 / (2.0 / 3.0)};
  auto f = [&](double, const V3& m) {
    const V3 w{{inv_i[0] * m[0], inv_i[1] * m[1], inv_i[2] * m[2]}};
    return V3{{m[1] * w[2] - m[2] * w[1], m[2] * w[0] - m[0] * w[2], m[0] * w[1] - m[1] * w[0]}};
  };
  auto j = [&](double, const V3& m) {
    const double a = inv_i[0], b = inv_i[1], c = inv_i[2];
    return M3{{0, (c - b) * m[2], (c - b) * m[1],  //
               (a - c) * m[2], 0, (a - c) * m[0],  //
               (b - a) * m[1], (b - a) * m[0], 0}};
  };
  auto casimir = [](const V3& m) { return Dot(m, m); };
  auto energy = [&](const V3& m) {
    return inv_i[0] * m[0] * m[0] + inv_i[1] * m[1] * m[1] + inv_i[2] * m[2] * m[2];
  };
  V3 m{{std::cos(1.1), 0.0, std::sin(1.1)}}, rk = m;
  const double c0 = casimir(m), e0 = energy(m), h = 0.1;
  double im_drift = 0, rk_drift = 0;
  for (int k = 0; k < 5000; ++k) {
    NewtonReport report;
    m = StepImplicitMidpoint(f, j, k * h, m, h, NewtonOptions(), &report);
    ASSERT_TRUE(report.converged) << k;
    rk = StepRk4(f, k * h, rk, h);
    im_drift = std::max({im_drift, std::abs(casimir(m) - c0), std::abs(energy(m) - e0)});
    rk_drift = std::max({rk_drift, std::abs(casimir(rk) - c0), std::abs(energy(rk) - e0)});
  }
  EXPECT_LT(im_drift, 1e-11);
  EXPECT_GT(rk_drift, 1e3 * im_drift);  // RK4 conserves neither exactly
}

TEST(ImplicitMidpoint, SecondOrderByStepHalving) {
  // y' = cos(t) y (non-autonomous: the stage time t + h/2 matters),
  // y = exp(sin t). Halving h divides the error at t = 2 by 2^2.
  auto f = [](double t, const V1& y) { return std::cos(t) * y; };
  auto j = [](double t, const V1&) { return M1{{std::cos(t)}}; };
  auto error = [&](int n) {
    const double h = 2.0 / n;
    V1 y{{1.0}};
    for (int k = 0; k < n; ++k)
      y = StepImplicitMidpoint(f, j, k * h, y, h, NewtonOptions(), nullptr);
    return std::abs(y[0] - std::exp(std::sin(2.0)));
  };
  double previous = error(20);
  for (int n = 40; n <= 320; n *= 2) {
    const double e = error(n);
    EXPECT_NEAR(previous / e, 4.0, 0.1) << n;
    previous = e;
  }
}

TEST(ImplicitMidpoint, ForwardThenBackwardReturnsToStart) {
  // Symmetric: Phi_{-h} o Phi_h = id, here on the nonlinear, time-dependent
  // y' = (-y1^3 + sin t, y0 - y1); what is left is Newton's tolerance.
  // RK4, not symmetric, misses by O(h^5).
  auto f = [](double t, const V2& y) {
    return V2{{-y[1] * y[1] * y[1] + std::sin(t), y[0] - y[1]}};
  };
  auto j = [](double, const V2& y) { return M2{{0, -3 * y[1] * y[1], 1, -1}}; };
  const V2 y0{{0.7, -1.2}};
  const double t = 0.4, h = 0.2;
  const V2 y1 = StepImplicitMidpoint(f, j, t, y0, h, NewtonOptions(), nullptr);
  NewtonReport report;
  const V2 back = StepImplicitMidpoint(f, j, t + h, y1, -h, NewtonOptions(), &report);
  EXPECT_TRUE(report.converged);
  EXPECT_LT(Norm(back - y0), 1e-12 * (1 + Norm(y0)));
  const V2 rk_back = StepRk4(f, t + h, StepRk4(f, t, y0, h), -h);
  EXPECT_GT(Norm(rk_back - y0), 1e-6);
}

TEST(ImplicitMidpoint, PreservesAreaInADivergenceFreeField) {
  // 2D advection by a stream function is Hamiltonian: the exact flow and
  // the (symplectic) implicit midpoint map have det = 1; RK4's one-step map
  // has det 1 + O(h^5). Measured by central differences of the step map
  // (delta = 1e-5: truncation O(h^2 delta^2) and rounding O(eps / delta),
  // both ~1e-11) at points where the flow's strain is large.
  NewtonOptions newton;
  newton.tolerance = 1e-12;
  const double delta = 1e-5;
  auto worst_area_errors = [&](double h, double* im_error, double* rk_error) {
    *im_error = *rk_error = 0;
    for (const V2& p : {V2{{0.3, 0.4}}, V2{{1.2, -0.7}}, V2{{-2.0, 2.5}}, V2{{0.05, 1.5}}}) {
      auto im = [&](const V2& y) {
        NewtonReport report;
        const V2 y1 =
            StepImplicitMidpoint(CellularFlow, CellularFlowJacobian, 0.0, y, h, newton, &report);
        EXPECT_TRUE(report.converged);
        return y1;
      };
      auto rk = [&](const V2& y) { return StepRk4(CellularFlow, 0.0, y, h); };
      *im_error = std::max(*im_error, std::abs(OneStepMapDeterminant(im, p, delta) - 1));
      *rk_error = std::max(*rk_error, std::abs(OneStepMapDeterminant(rk, p, delta) - 1));
    }
  };
  double im_coarse, rk_coarse, im_fine, rk_fine;
  worst_area_errors(0.4, &im_coarse, &rk_coarse);
  worst_area_errors(0.2, &im_fine, &rk_fine);
  EXPECT_LT(im_coarse, 1e-9);               // measured 7e-12
  EXPECT_LT(im_fine, 1e-9);                 // measured 2e-11
  EXPECT_GT(rk_fine, 1e-6);                 // measured 2.6e-6 (8.3e-5 at h = 0.4)
  EXPECT_NEAR(rk_coarse / rk_fine, 32, 8);  // O(h^5): halving h divides it by 2^5
}

TEST(ImplicitMidpoint, ReportsNonConvergenceWithOneIteration) {
  // y' = -y^3 from y = 10 with h = 1: z solves z - 10 + (10 + z)^3 / 8 = 0
  // (root near -5.06); one Newton step from z = 10 lands near 3.4.
  auto f = [](double, const V1& y) { return V1{{-y[0] * y[0] * y[0]}}; };
  auto j = [](double, const V1& y) { return M1{{-3 * y[0] * y[0]}}; };
  NewtonOptions options;
  options.max_iterations = 1;
  NewtonReport report;
  const V1 z = StepImplicitMidpoint(f, j, 0.0, V1{{10.0}}, 1.0, options, &report);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.iterations, 1);
  EXPECT_EQ(report.function_evaluations, 1);
  EXPECT_EQ(report.jacobian_evaluations, 1);
  const double s = (10.0 + z[0]) / 2;
  EXPECT_GT(std::abs(z[0] - 10.0 + s * s * s), 1.0);  // not the root
  EXPECT_TRUE(std::isfinite(z[0]));
  // With the default cap it converges to the root.
  const V1 root = StepImplicitMidpoint(f, j, 0.0, V1{{10.0}}, 1.0, NewtonOptions(), &report);
  EXPECT_TRUE(report.converged);
  const double sr = (10.0 + root[0]) / 2;
  EXPECT_NEAR(root[0] - 10.0 + sr * sr * sr, 0.0, 1e-12);
}

// ---------------------------------------------------------------------------
// Dispatchers.

// Each explicit method runs its own stepper (none falls back to another),
// on a VecN and on a plain double alike: the particle system steps blocks
// of points through the same switch.
TEST(StepExplicit, EachMethodRunsItsOwnStepper) {
  auto f = [](double t, const V2& y) { return V2{{-y[1] + t, y[0]}}; };
  auto g = [](double t, double x) { return -2 * x + t; };
  const V2 y{{1.0, 0.5}};
  const double t = 0.1, h = 0.2;
  struct Case {
    Integrator integrator;
    V2 vector_step;
    double scalar_step;
  };
  const Case cases[] = {
      {Integrator::kForwardEuler, StepForwardEuler(f, t, y, h), StepForwardEuler(g, t, 1.0, h)},
      {Integrator::kMidpoint, StepMidpoint(f, t, y, h), StepMidpoint(g, t, 1.0, h)},
      {Integrator::kRk4, StepRk4(f, t, y, h), StepRk4(g, t, 1.0, h)},
  };
  size_t explicit_methods = 0;
  for (const IntegratorInfo& info : kIntegrators) {
    explicit_methods += IsExplicitFirstOrder(info.integrator) ? 1 : 0;
  }
  EXPECT_EQ(explicit_methods, std::size(cases));
  for (size_t k = 0; k < std::size(cases); ++k) {
    const Case& c = cases[k];
    const absl::string_view name = IntegratorName(c.integrator);
    ASSERT_TRUE(IsExplicitFirstOrder(c.integrator)) << name;
    EXPECT_EQ(StepExplicit(c.integrator, f, t, y, h), c.vector_step) << name;
    EXPECT_EQ(StepExplicit(c.integrator, g, t, 1.0, h), c.scalar_step) << name;
    NewtonReport report;
    auto no_jacobian = [](double, const V2&) { return MatN<double, 2>(); };
    EXPECT_EQ(StepFirstOrder(c.integrator, f, no_jacobian, t, y, h, NewtonOptions(), &report),
              c.vector_step)
        << name;
    EXPECT_TRUE(report.converged);
    EXPECT_EQ(report.function_evaluations, ForceEvaluationsPerStep(c.integrator)) << name;
    for (size_t other = 0; other < k; ++other) {
      EXPECT_FALSE(c.vector_step == cases[other].vector_step) << name;
    }
  }
}

// Calling a dispatcher with a method it does not take breaks a REQUIRES:
// a checked build stops with the failed condition; otherwise the call has
// a defined result (no step; StepFirstOrder reports converged = false).
TEST(StepExplicitDeathTest, MethodsOutsideTheDispatcherAreACheckedContract) {
  auto g = [](double, double x) { return -x; };
  auto f = [](double, const V1& y) { return -1.0 * y; };
  auto j = [](double, const V1&) { return M1{{-1.0}}; };
  auto step_explicit = [&](Integrator i) { return StepExplicit(i, g, 0.0, 1.0, 0.1); };
  auto step_first_order = [&](Integrator i, NewtonReport* report) {
    return StepFirstOrder(i, f, j, 0.0, V1{{1.0}}, 0.1, NewtonOptions(), report);
  };
#if EDDY_DCHECK_IS_ON
  EXPECT_DEATH(step_explicit(Integrator::kBackwardEuler), "IsExplicitFirstOrder");
  EXPECT_DEATH(step_explicit(Integrator::kImplicitMidpoint), "IsExplicitFirstOrder");
  EXPECT_DEATH(step_explicit(Integrator::kLeapfrog), "IsExplicitFirstOrder");
  EXPECT_DEATH(step_first_order(Integrator::kSymplecticEuler, nullptr), "IsSecondOrderOnly");
#else
  EXPECT_EQ(step_explicit(Integrator::kBackwardEuler), 1.0);
  NewtonReport report;
  report.converged = true;
  EXPECT_EQ(step_first_order(Integrator::kSymplecticEuler, &report), V1{{1.0}});
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.function_evaluations, 0);
#endif
}

TEST(StepSecondOrder, FirstOrderMethodsMatchSystemForm) {
  // x'' = -x - 0.5 v (damped) in 1D, stepped through the dispatcher and
  // directly as the system (x, v)' = (v, -x - 0.5 v).
  auto a = [](const V1& x, const V1& v, double) { return -x - 0.5 * v; };
  auto da = [](const V1&, const V1&, double, M1* dx, M1* dv) {
    *dx = M1{{-1.0}};
    *dv = M1{{-0.5}};
  };
  auto f = [](double, const V2& y) { return V2{{y[1], -y[0] - 0.5 * y[1]}}; };
  auto j = [](double, const V2&) { return MatN<double, 2>{{0, 1, -1, -0.5}}; };
  for (Integrator i : {Integrator::kForwardEuler, Integrator::kBackwardEuler, Integrator::kMidpoint,
                       Integrator::kRk4, Integrator::kImplicitMidpoint}) {
    V1 x{{1.0}}, v{{0.3}};
    NewtonReport r2;
    StepSecondOrder(i, a, da, 0.0, &x, &v, 0.1, NewtonOptions(), &r2);
    NewtonReport r1;
    const V2 y = StepFirstOrder(i, f, j, 0.0, V2{{1.0, 0.3}}, 0.1, NewtonOptions(), &r1);
    EXPECT_EQ(x[0], y[0]) << IntegratorName(i);
    EXPECT_EQ(v[0], y[1]) << IntegratorName(i);
    EXPECT_EQ(r1.function_evaluations, r2.function_evaluations) << IntegratorName(i);
    EXPECT_TRUE(r2.converged);
  }
  // Backward Euler closed form for the undamped oscillator:
  // x1 = (x + h v) / (1 + h^2), v1 = (v - h x) / (1 + h^2).
  auto a0 = [](const V1& x, const V1&, double) { return -x; };
  auto da0 = [](const V1&, const V1&, double, M1* dx, M1* dv) {
    *dx = M1{{-1.0}};
    *dv = M1{{0.0}};
  };
  V1 x{{1.0}}, v{{0.3}};
  const double h = 0.1;
  StepSecondOrder(Integrator::kBackwardEuler, a0, da0, 0.0, &x, &v, h, NewtonOptions(), nullptr);
  EXPECT_NEAR(x[0], (1.0 + h * 0.3) / (1 + h * h), 1e-15);
  EXPECT_NEAR(v[0], (0.3 - h * 1.0) / (1 + h * h), 1e-15);
  // Implicit midpoint's, the Cayley transform of [[0, 1], [-1, 0]]:
  // x1 = ((1 - h^2/4) x + h v) / (1 + h^2/4), v1 = ((1 - h^2/4) v - h x) / (1 + h^2/4).
  x = V1{{1.0}};
  v = V1{{0.3}};
  NewtonReport report;
  StepSecondOrder(Integrator::kImplicitMidpoint, a0, da0, 0.0, &x, &v, h, NewtonOptions(), &report);
  const double c = 1 - h * h / 4, d = 1 + h * h / 4;
  EXPECT_NEAR(x[0], (c * 1.0 + h * 0.3) / d, 1e-15);
  EXPECT_NEAR(v[0], (c * 0.3 - h * 1.0) / d, 1e-15);
  EXPECT_TRUE(report.converged);
  EXPECT_EQ(report.jacobian_evaluations, report.function_evaluations);
  EXPECT_GE(report.jacobian_evaluations, 1);
}

// StepFirstOrder runs each implicit method's own stepper (the same bits),
// with its Newton report.
TEST(StepFirstOrder, ImplicitMethodsRunTheirOwnSteppers) {
  auto f = [](double t, const V2& y) { return V2{{-y[1] * y[1] * y[1] + t, y[0]}}; };
  auto j = [](double, const V2& y) { return MatN<double, 2>{{0, -3 * y[1] * y[1], 1, 0}}; };
  const V2 y{{1.0, 0.5}};
  const double t = 0.1, h = 0.2;
  NewtonReport be_direct, be, im_direct, im;
  const V2 be_step = StepBackwardEuler(f, j, t, y, h, NewtonOptions(), &be_direct);
  const V2 im_step = StepImplicitMidpoint(f, j, t, y, h, NewtonOptions(), &im_direct);
  EXPECT_FALSE(be_step == im_step);
  EXPECT_EQ(StepFirstOrder(Integrator::kBackwardEuler, f, j, t, y, h, NewtonOptions(), &be),
            be_step);
  EXPECT_EQ(StepFirstOrder(Integrator::kImplicitMidpoint, f, j, t, y, h, NewtonOptions(), &im),
            im_step);
  EXPECT_EQ(be.iterations, be_direct.iterations);
  EXPECT_EQ(im.iterations, im_direct.iterations);
  EXPECT_EQ(im.function_evaluations, im_direct.function_evaluations);
  EXPECT_EQ(im.jacobian_evaluations, im_direct.jacobian_evaluations);
  EXPECT_TRUE(im.converged);
}

TEST(StepSecondOrder, SymplecticEulerEvaluatesDragAtOldVelocity) {
  // a = -v (pure drag): v1 = v0 - h v0, x1 = x0 + h v0.
  auto a = [](const V3&, const V3& v, double) { return -v; };
  auto da = [](const V3&, const V3&, double, M3* dx, M3* dv) {
    *dx = M3::Zero();
    *dv = -1.0 * M3::Identity();
  };
  V3 x{{0, 0, 0}}, v{{1, 2, 3}};
  NewtonReport r;
  StepSecondOrder(Integrator::kSymplecticEuler, a, da, 0.0, &x, &v, 0.5, NewtonOptions(), &r);
  EXPECT_EQ(x, (V3{{0.5, 1, 1.5}}));
  EXPECT_EQ(v, (V3{{0.5, 1, 1.5}}));
  EXPECT_EQ(r.function_evaluations, 1);
}

TEST(StepSecondOrder, LeapfrogCacheGivesOneEvaluationPerStep) {
  int evaluations = 0;
  auto a = [&evaluations](const V3& x, const V3&, double) {
    ++evaluations;
    return V3{{-x[0], -4 * x[1], 0.0}};
  };
  auto da = [](const V3&, const V3&, double, M3*, M3*) {};
  V3 x{{1, 1, 0}}, v{{0, 0, 1}}, xr = x, vr = v;
  AccelerationCache<double, 3> cache;
  int reported = 0;
  for (int k = 0; k < 10; ++k) {
    NewtonReport r;
    StepSecondOrder(Integrator::kLeapfrog, a, da, k * 0.1, &x, &v, 0.1, NewtonOptions(), &r,
                    &cache);
    reported += r.function_evaluations;
  }
  EXPECT_EQ(evaluations, 11);  // one warm-up, then one per step
  EXPECT_EQ(reported, 11);
  auto a_x = [](const V3& xx, double) { return V3{{-xx[0], -4 * xx[1], 0.0}}; };
  for (int k = 0; k < 10; ++k) StepLeapfrog(a_x, k * 0.1, &xr, &vr, 0.1);
  EXPECT_EQ(x, xr);
  EXPECT_EQ(v, vr);
}

}  // namespace
}  // namespace eddy
