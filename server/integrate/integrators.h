// ODE steppers: one step of forward Euler, backward Euler, explicit midpoint,
// classic RK4 and implicit midpoint for first-order systems y' = f(t, y),
// and of symplectic Euler and leapfrog (velocity Verlet) for second-order
// systems x'' = a(x, v, t). Header-only and allocation-free; hot loops call these
// directly and get no Status (validate with ParseIntegrator and
// CheckForceCompatible at the edge).
//
// One table, kIntegrators, holds every fact about a method (name, nominal
// order, evaluations per step, kind, explicit or implicit); the names,
// parsing and properties below read it, and the dispatchers (StepExplicit,
// StepFirstOrder, StepSecondOrder) switch over Integrator without a
// default, so a new enumerator is a -Wswitch error until it is handled.
//
// Example (a particle with drag, x'' = (u(x, t) - v) / tau + g):
//   using V3 = VecN<double, 3>;
//   auto accel = [&](const V3& x, const V3& v, double t) { return ...; };
//   auto daccel = [&](const V3& x, const V3& v, double t,
//                     MatN<double, 3>* da_dx, MatN<double, 3>* da_dv) {...};
//   // Once, at the edge:
//   absl::Status s = CheckForceCompatible(method, /*depends_on_velocity=*/true);
//   // Per step:
//   NewtonReport report;
//   StepSecondOrder(method, accel, daccel, t, &x, &v, h, NewtonOptions(), &report);

#ifndef EDDY_SERVER_INTEGRATE_INTEGRATORS_H_
#define EDDY_SERVER_INTEGRATE_INTEGRATORS_H_

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/integrate/vecn.h"
#include "server/util/check.h"

namespace eddy {

// Integrator identifies a stepping method; its properties are its row of
// kIntegrators. Names (IntegratorName) are the strings the service and CLI
// accept.
enum class Integrator {
  kForwardEuler,      // "euler"
  kBackwardEuler,     // "backward-euler"
  kMidpoint,          // "midpoint"
  kRk4,               // "rk4"
  kSymplecticEuler,   // "symplectic-euler"
  kLeapfrog,          // "leapfrog"
  kImplicitMidpoint,  // "implicit-midpoint"
};

// What a method can step.
enum class IntegratorKind {
  // Any first-order system y' = f(t, y); a second-order x'' = a(x, v, t)
  // through the system form y = (x, v).
  kFirstOrder,
  // Only the split form x'' = a (a position and a velocity): it cannot step
  // a general y' = f(t, y) such as advection x' = u(x, t).
  kSecondOrderOnly,
};

// Explicit methods evaluate f at known states; implicit ones solve for the
// new state (Newton iterations, which may fail to converge; NewtonReport).
enum class Stepping { kExplicit, kImplicit };

// IntegratorInfo: one method's facts.
struct IntegratorInfo {
  Integrator integrator;
  absl::string_view name;  // canonical name, accepted by ParseIntegrator
  // p such that the global error is O(h^p).
  int nominal_order;
  // Nominal evaluations of f (or a) per step. Leapfrog: 1 with the cached
  // acceleration (2 without). Backward Euler and implicit midpoint: 1 per
  // Newton iteration; the real count (and the Jacobian evaluations) are in
  // NewtonReport.
  int force_evaluations_per_step;
  IntegratorKind kind;
  Stepping stepping;
  // False for leapfrog: velocity Verlet's second kick would need the unknown
  // v_{k+1}, so a velocity-dependent force is refused (CheckForceCompatible)
  // rather than silently lagged.
  bool allows_velocity_dependent_force;
};

// kIntegrators: every Integrator once, in enum order (checked below and by
// IntegratorTable.CompleteAndConsistent in tests/integrate).
inline constexpr IntegratorInfo kIntegrators[] = {
    // integrator, name, order, evaluations, kind, stepping, velocity force
    // Forward Euler: y + h f(t, y).
    {Integrator::kForwardEuler, "euler", 1, 1, IntegratorKind::kFirstOrder, Stepping::kExplicit,
     true},
    // Backward Euler by Newton's method: L-stable, for stiff problems.
    {Integrator::kBackwardEuler, "backward-euler", 1, 1, IntegratorKind::kFirstOrder,
     Stepping::kImplicit, true},
    // Explicit midpoint.
    {Integrator::kMidpoint, "midpoint", 2, 2, IntegratorKind::kFirstOrder, Stepping::kExplicit,
     true},
    // Classic fourth-order Runge-Kutta.
    {Integrator::kRk4, "rk4", 4, 4, IntegratorKind::kFirstOrder, Stepping::kExplicit, true},
    // Symplectic Euler: x'' = a(x, v, t); symplectic when a ignores v.
    {Integrator::kSymplecticEuler, "symplectic-euler", 1, 1, IntegratorKind::kSecondOrderOnly,
     Stepping::kExplicit, true},
    // Leapfrog (velocity Verlet): x'' = a(x, t) only; symplectic.
    {Integrator::kLeapfrog, "leapfrog", 2, 1, IntegratorKind::kSecondOrderOnly, Stepping::kExplicit,
     false},
    // Implicit midpoint by Newton's method: symmetric, symplectic, exact on
    // quadratic invariants; area-preserving for 2D advection.
    {Integrator::kImplicitMidpoint, "implicit-midpoint", 2, 1, IntegratorKind::kFirstOrder,
     Stepping::kImplicit, true},
};

inline constexpr size_t kIntegratorCount = sizeof(kIntegrators) / sizeof(kIntegrators[0]);

namespace integrators_internal {

constexpr bool TableInEnumOrder() {
  for (size_t i = 0; i < kIntegratorCount; ++i) {
    if (static_cast<size_t>(kIntegrators[i].integrator) != i) return false;
  }
  return true;
}

constexpr std::array<Integrator, kIntegratorCount> AllIntegrators() {
  std::array<Integrator, kIntegratorCount> all{};
  for (size_t i = 0; i < kIntegratorCount; ++i) all[i] = kIntegrators[i].integrator;
  return all;
}

// The row for values outside the enum (a cast from a bad int).
inline constexpr IntegratorInfo kUnknownIntegrator = {
    Integrator::kForwardEuler,   "unknown",           0,   0,
    IntegratorKind::kFirstOrder, Stepping::kExplicit, true};

}  // namespace integrators_internal

static_assert(integrators_internal::TableInEnumOrder(),
              "kIntegrators must list every Integrator once, in enum order");

// Every Integrator, in enum order (the table's first column).
inline constexpr std::array<Integrator, kIntegratorCount> kAllIntegrators =
    integrators_internal::AllIntegrators();

// True if `integrator` is one of the enumerators (guards casts from ints).
constexpr bool IsValidIntegrator(Integrator integrator) {
  return static_cast<size_t>(integrator) < kIntegratorCount;
}

// GetIntegratorInfo: the row of kIntegrators for `integrator`. For a value
// outside the enum, a row named "unknown" with order and evaluations 0.
constexpr const IntegratorInfo& GetIntegratorInfo(Integrator integrator) {
  return IsValidIntegrator(integrator) ? kIntegrators[static_cast<size_t>(integrator)]
                                       : integrators_internal::kUnknownIntegrator;
}

// IntegratorName returns the canonical name ("euler", "backward-euler",
// "midpoint", "rk4", "symplectic-euler", "leapfrog", "implicit-midpoint"),
// or "unknown" for a value outside the enum.
constexpr absl::string_view IntegratorName(Integrator integrator) {
  return GetIntegratorInfo(integrator).name;
}

// JoinIntegratorNames: the names of the integrators i with keep(i), in
// table order, separated by ", " except for `last` before the final one
// (e.g. "euler, midpoint or rk4").
template <typename Keep>
std::string JoinIntegratorNames(Keep keep, absl::string_view last = ", ") {
  std::string out;
  absl::string_view pending;  // the name not yet appended
  bool any = false;
  for (const IntegratorInfo& info : kIntegrators) {
    if (!keep(info.integrator)) continue;
    if (any) {
      if (!out.empty()) out += ", ";
      out.append(pending.data(), pending.size());
    }
    pending = info.name;
    any = true;
  }
  if (any) {
    if (!out.empty()) out.append(last.data(), last.size());
    out.append(pending.data(), pending.size());
  }
  return out;
}

// ParseIntegrator is the inverse of IntegratorName (exact, case-sensitive).
// Unknown names give INVALID_ARGUMENT listing the accepted ones.
inline absl::StatusOr<Integrator> ParseIntegrator(absl::string_view name) {
  for (const IntegratorInfo& info : kIntegrators) {
    if (info.name == name) return info.integrator;
  }
  return absl::InvalidArgumentError(std::string("unknown integrator \"") + std::string(name) +
                                    "\"; expected one of " +
                                    JoinIntegratorNames([](Integrator) { return true; }));
}

// NominalOrder: p such that the global error is O(h^p): 1, 1, 2, 4, 1, 2,
// 2 in enum order; 0 outside the enum.
constexpr int NominalOrder(Integrator integrator) {
  return GetIntegratorInfo(integrator).nominal_order;
}

// ForceEvaluationsPerStep: the table's nominal evaluations of f (or a) per
// step (see IntegratorInfo); 0 outside the enum.
constexpr int ForceEvaluationsPerStep(Integrator integrator) {
  return GetIntegratorInfo(integrator).force_evaluations_per_step;
}

// IsSecondOrderOnly: true for symplectic Euler and leapfrog, which need the
// split form x'' = a (a position and a velocity) and cannot step a general
// first-order system y' = f(t, y) such as advection x' = u(x, t).
constexpr bool IsSecondOrderOnly(Integrator integrator) {
  return IsValidIntegrator(integrator) &&
         GetIntegratorInfo(integrator).kind == IntegratorKind::kSecondOrderOnly;
}

// FirstOrderIntegratorNames: "euler, backward-euler, midpoint, rk4 or
// implicit-midpoint", the methods that step a first-order system (for
// error messages).
inline std::string FirstOrderIntegratorNames() {
  return JoinIntegratorNames([](Integrator i) { return !IsSecondOrderOnly(i); }, " or ");
}

// IsImplicit: true for backward Euler and implicit midpoint (Newton
// iterations per step).
constexpr bool IsImplicit(Integrator integrator) {
  return IsValidIntegrator(integrator) &&
         GetIntegratorInfo(integrator).stepping == Stepping::kImplicit;
}

// IsExplicitFirstOrder: the methods StepExplicit takes (euler, midpoint,
// rk4): they step any state type with + and scalar *, such as a block of
// points.
constexpr bool IsExplicitFirstOrder(Integrator integrator) {
  return IsValidIntegrator(integrator) && !IsSecondOrderOnly(integrator) && !IsImplicit(integrator);
}

// CheckForceCompatible: FAILED_PRECONDITION for a method whose row says it
// cannot take a force that depends on velocity (leapfrog) when the force
// does; OK otherwise, including symplectic Euler, which evaluates
// a(x_{k+1}, v_k, t + h).
inline absl::Status CheckForceCompatible(Integrator integrator, bool force_depends_on_velocity) {
  if (!force_depends_on_velocity || GetIntegratorInfo(integrator).allows_velocity_dependent_force) {
    return absl::OkStatus();
  }
  return absl::FailedPreconditionError(
      std::string(IntegratorName(integrator)) +
      " requires a force independent of velocity (e.g. no drag); use " +
      JoinIntegratorNames(
          [](Integrator i) { return GetIntegratorInfo(i).allows_velocity_dependent_force; },
          " or ") +
      " for velocity-dependent forces");
}

// ---------------------------------------------------------------------------
// First-order steppers for y' = f(t, y).
//
// State is VecN<T, N> or any value type with State + State and T * State
// (e.g. double). f is callable as `State f(T t, const State& y)`. Each
// returns y(t + h).

// StepForwardEuler: y + h f(t, y). One evaluation.
template <typename F, typename T, typename State>
State StepForwardEuler(F&& f, T t, const State& y, T h) {
  return y + h * f(t, y);
}

// StepMidpoint: explicit midpoint, y + h f(t + h/2, y + (h/2) f(t, y)).
// Two evaluations (Hairer, Nørsett & Wanner, Solving ODEs I, eq. II.1.3).
template <typename F, typename T, typename State>
State StepMidpoint(F&& f, T t, const State& y, T h) {
  const T half = h / T(2);
  const State k1 = f(t, y);
  return y + h * f(t + half, y + half * k1);
}

// StepRk4: the classic fourth-order Runge-Kutta method (Kutta 1901).
// Four evaluations.
template <typename F, typename T, typename State>
State StepRk4(F&& f, T t, const State& y, T h) {
  const T half = h / T(2);
  const State k1 = f(t, y);
  const State k2 = f(t + half, y + half * k1);
  const State k3 = f(t + half, y + half * k2);
  const State k4 = f(t + h, y + h * k3);
  return y + (h / T(6)) * (k1 + T(2) * k2 + T(2) * k3 + k4);
}

// ---------------------------------------------------------------------------
// Implicit one-stage methods, solved by Newton's method with the analytic
// Jacobian J = df/dy, starting from z = y:
//   backward Euler     y1 = y + h f(t + h, y1)
//                      (I - h J(t + h, z)) dz = -(z - y - h f(t + h, z))
//   implicit midpoint  y1 = y + h f(t + h/2, (y + y1)/2)
//                      (I - (h/2) J(t + h/2, s)) dz = -(z - y - h f(t + h/2, s)),
//                      s = (y + z)/2
// then z <- z + dz, until the update is below the tolerance (NewtonOptions).

struct NewtonOptions {
  // Converged when |dz| <= tol * (1 + |z|) for the Newton update dz and the
  // updated iterate z (Euclidean norms), where tol = max(tolerance,
  // kNewtonRoundingFloor · ε of the arithmetic): an update below a few
  // roundings cannot shrink further, so float steps with the default 1e-12
  // (below float's ε = 1.2e-7) converge instead of running to the cap.
  // Typical 1e-12; in (0, 1).
  double tolerance = 1e-12;
  // Cap on Newton iterations (each costs one f and one Jacobian
  // evaluation plus an N x N solve). >= 1.
  int max_iterations = 50;
};

// What one implicit step did. Explicit steppers fill it too (through the
// dispatchers) with iterations = 0, converged = true.
struct NewtonReport {
  int iterations = 0;            // Newton updates applied
  int function_evaluations = 0;  // evaluations of f (or of a)
  int jacobian_evaluations = 0;  // evaluations of df/dy (or of da/dx, da/dv)
  bool converged = false;        // false: iteration cap, singular system or NaN
  // |z - y - h f(t_s, s(z))| (the method's residual: s(z) = z, t_s = t + h
  // for backward Euler; s(z) = (y + z)/2, t_s = t + h/2 for implicit
  // midpoint) at the last iterate at which f was evaluated (the one before
  // the final update; an upper bound in practice).
  double residual_norm = 0;
};

// See NewtonOptions::tolerance: the smallest effective tolerance, in units
// of the arithmetic's machine epsilon (float 4.8e-7, double 8.9e-16).
inline constexpr double kNewtonRoundingFloor = 4;

namespace integrators_internal {

// Where an implicit one-stage method evaluates f: at the new state
// (backward Euler) or at the mean of the old and new (implicit midpoint).
enum class ImplicitStage { kEndpoint, kMidpoint };

// SolveImplicitStage: the Newton iteration shared by the implicit methods
// (the block comment above). Stops after options.max_iterations updates at
// most; on non-convergence or a singular Newton matrix reports converged =
// false and returns the last iterate. Overwrites *report when non-null.
template <typename T, int N, typename F, typename J>
VecN<T, N> SolveImplicitStage(ImplicitStage stage, F&& f, J&& jacobian, T t, const VecN<T, N>& y,
                              T h, const NewtonOptions& options, NewtonReport* report) {
  const bool midpoint = stage == ImplicitStage::kMidpoint;
  const T ts = midpoint ? t + h / T(2) : t + h;
  // d(stage point)/dz: the Newton matrix is I - h_slope J.
  const T h_slope = midpoint ? h / T(2) : h;
  const T tolerance = std::max(T(options.tolerance),
                               T(kNewtonRoundingFloor) * std::numeric_limits<T>::epsilon());
  NewtonReport r;
  VecN<T, N> z = y;
  for (int it = 0; it < options.max_iterations; ++it) {
    const VecN<T, N> s = midpoint ? T(0.5) * (y + z) : z;
    const VecN<T, N> fs = f(ts, s);
    ++r.function_evaluations;
    const VecN<T, N> residual = z - y - h * fs;
    r.residual_norm = static_cast<double>(Norm(residual));
    const MatN<T, N> js = jacobian(ts, s);
    ++r.jacobian_evaluations;
    VecN<T, N> dz;
    if (!SolveLinear(MatN<T, N>::Identity() - h_slope * js, -residual, &dz)) break;
    z += dz;
    ++r.iterations;
    if (Norm(dz) <= tolerance * (T(1) + Norm(z))) {
      r.converged = true;
      break;
    }
  }
  if (report != nullptr) *report = r;
  return z;
}

}  // namespace integrators_internal

// StepBackwardEuler returns y(t + h) by backward Euler. `f` is callable as
// `VecN<T,N> f(T t, const VecN<T,N>& y)` and `jacobian` as
// `MatN<T,N> jacobian(T t, const VecN<T,N>& y)` with J(i, j) = ∂f_i/∂y_j.
// Stops after options.max_iterations updates at most; on non-convergence or
// a singular Newton matrix sets report->converged = false and returns the
// last iterate. `report` may be null; it is overwritten, not accumulated.
template <typename T, int N, typename F, typename J>
VecN<T, N> StepBackwardEuler(F&& f, J&& jacobian, T t, const VecN<T, N>& y, T h,
                             const NewtonOptions& options, NewtonReport* report) {
  return integrators_internal::SolveImplicitStage(integrators_internal::ImplicitStage::kEndpoint, f,
                                                  jacobian, t, y, h, options, report);
}

// StepImplicitMidpoint returns y(t + h) by the implicit midpoint rule
// y1 = y + h f(t + h/2, (y + y1)/2): order 2, symmetric (a step by h then
// by -h returns to y), symplectic, and it conserves quadratic invariants
// exactly (up to the Newton tolerance); on a linear y' = A y it is the
// Cayley transform (I - hA/2)^-1 (I + hA/2). (Hairer, Lubich & Wanner,
// Geometric Numerical Integration, 2nd ed., Sect. II.1.1, Thm. IV.2.1 and
// VI.4.1.) f, jacobian, options and report as for StepBackwardEuler.
template <typename T, int N, typename F, typename J>
VecN<T, N> StepImplicitMidpoint(F&& f, J&& jacobian, T t, const VecN<T, N>& y, T h,
                                const NewtonOptions& options, NewtonReport* report) {
  return integrators_internal::SolveImplicitStage(integrators_internal::ImplicitStage::kMidpoint, f,
                                                  jacobian, t, y, h, options, report);
}

// ---------------------------------------------------------------------------
// Second-order steppers for x'' = a(x, v, t), v = x'.
//
// State is VecN<T, N> or any value type with + and T * State.

// StepSymplecticEuler advances (*x, *v) from t to t + h:
//   x_{k+1} = x_k + h v_k
//   v_{k+1} = v_k + h a(x_{k+1}, v_k, t + h)
// `a` is callable as `State a(const State& x, const State& v, T t)`; it may
// depend on v (evaluated at v_k, so the map stays explicit; it is symplectic
// when a does not depend on v). One evaluation. (Hairer, Lubich & Wanner,
// Geometric Numerical Integration, 2nd ed., Thm. VI.3.3.)
// REQUIRES: x, v non-null.
template <typename A, typename T, typename State>
void StepSymplecticEuler(A&& a, T t, State* x, State* v, T h) {
  *x = *x + h * *v;
  *v = *v + h * a(*x, *v, t + h);
}

// StepLeapfrogCached advances (*x, *v) from t to t + h by velocity Verlet
// (kick-drift-kick; Verlet 1967, Swope et al. 1982):
//   v_half  = v_k + (h/2) a(x_k, t)
//   x_{k+1} = x_k + h v_half
//   v_{k+1} = v_half + (h/2) a(x_{k+1}, t + h)
// `a` is callable as `State a(const State& x, T t)`: it takes no velocity,
// so a velocity-dependent force cannot be passed.
// On entry *acceleration must hold a(x_k, t); on return it holds
// a(x_{k+1}, t + h), ready for the next step. One evaluation per step.
// REQUIRES: x, v, acceleration non-null; *acceleration == a(*x, t).
template <typename A, typename T, typename State>
void StepLeapfrogCached(A&& a, T t, State* x, State* v, State* acceleration, T h) {
  const T half = h / T(2);
  const State v_half = *v + half * *acceleration;
  *x = *x + h * v_half;
  *acceleration = a(*x, t + h);
  *v = v_half + half * *acceleration;
}

// StepLeapfrog: as StepLeapfrogCached without a cache: two evaluations.
// REQUIRES: x, v non-null.
template <typename A, typename T, typename State>
void StepLeapfrog(A&& a, T t, State* x, State* v, T h) {
  State acceleration = a(*x, t);
  StepLeapfrogCached(a, t, x, v, &acceleration, h);
}

// ---------------------------------------------------------------------------
// Runtime dispatchers, for callers that choose the method by enum.

// StepExplicit returns y(t + h) by an explicit first-order method (euler,
// midpoint, rk4). State is any value type with State + State and T * State
// (a VecN, a double, or a block of points stepped elementwise as in
// server/sim/particles.h), so every caller shares this one switch.
// REQUIRES: IsExplicitFirstOrder(integrator). Otherwise (an EDDY_DCHECK
// failure in checked builds) it returns y unchanged: no step.
template <typename F, typename T, typename State>
State StepExplicit(Integrator integrator, F&& f, T t, const State& y, T h) {
  EDDY_DCHECK(IsExplicitFirstOrder(integrator));
  switch (integrator) {
    case Integrator::kForwardEuler:
      return StepForwardEuler(f, t, y, h);
    case Integrator::kMidpoint:
      return StepMidpoint(f, t, y, h);
    case Integrator::kRk4:
      return StepRk4(f, t, y, h);
    case Integrator::kBackwardEuler:     // implicit: StepFirstOrder
    case Integrator::kImplicitMidpoint:  // implicit: StepFirstOrder
    case Integrator::kSymplecticEuler:   // second-order only: StepSecondOrder
    case Integrator::kLeapfrog:
      break;
  }
  return y;
}

// StepFirstOrder returns y(t + h) by `integrator`; f and jacobian as for
// StepBackwardEuler (the Jacobian is only called by the implicit methods,
// but must be callable). Fills *report (may be null) for every method:
// explicit methods report their evaluations and converged = true.
// REQUIRES: IsValidIntegrator(integrator) && !IsSecondOrderOnly(integrator).
// Otherwise (an EDDY_DCHECK failure in checked builds) it returns y
// unchanged and reports converged = false with no evaluations.
template <typename T, int N, typename F, typename J>
VecN<T, N> StepFirstOrder(Integrator integrator, F&& f, J&& jacobian, T t, const VecN<T, N>& y, T h,
                          const NewtonOptions& newton, NewtonReport* report) {
  EDDY_DCHECK(IsValidIntegrator(integrator) && !IsSecondOrderOnly(integrator));
  NewtonReport r;
  VecN<T, N> y1 = y;
  switch (integrator) {
    case Integrator::kBackwardEuler:
      return StepBackwardEuler(f, jacobian, t, y, h, newton, report);
    case Integrator::kImplicitMidpoint:
      return StepImplicitMidpoint(f, jacobian, t, y, h, newton, report);
    case Integrator::kForwardEuler:
    case Integrator::kMidpoint:
    case Integrator::kRk4:
      y1 = StepExplicit(integrator, f, t, y, h);
      r.function_evaluations = ForceEvaluationsPerStep(integrator);
      r.converged = true;
      break;
    case Integrator::kSymplecticEuler:  // not a first-order method: no step
    case Integrator::kLeapfrog:
      break;
  }
  if (report != nullptr) *report = r;
  return y1;
}

// AccelerationCache lets leapfrog evaluate the force once per step through
// StepSecondOrder. `acceleration` is a(x, t) for the current (x, t) when
// `valid`. Invalidate (valid = false) whenever x or the force changes
// outside the stepper (respawned particle, edited field).
template <typename T, int N>
struct AccelerationCache {
  VecN<T, N> acceleration;
  bool valid = false;
};

// StepSecondOrder advances (*x, *v) from t to t + h for x'' = a(x, v, t).
//   a:  `VecN<T,N> a(const VecN<T,N>& x, const VecN<T,N>& v, T t)`
//   da: `void da(const VecN<T,N>& x, const VecN<T,N>& v, T t,
//                MatN<T,N>* da_dx, MatN<T,N>* da_dv)`, writing both
//       Jacobians; only the implicit methods call it.
// euler, backward-euler, midpoint, rk4 and implicit-midpoint step the
// first-order system y = (x, v), y' = (v, a(x, v, t)) of size 2N (Jacobian
// [[0, I], [da_dx, da_dv]]); symplectic-euler and leapfrog use their
// dedicated steppers.
// Leapfrog calls a(x, 0, t) (zero velocity: the force must not depend on
// it) and, if `cache` is non-null, uses and refreshes it: one evaluation
// per step once warm, two on the first step (or always with a null cache).
// Fills *report (may be null) with this step's evaluations.
// REQUIRES: x, v non-null; IsValidIntegrator(integrator);
// CheckForceCompatible(integrator, a depends on v).ok(). Allocation-free.
template <typename T, int N, typename A, typename DA>
void StepSecondOrder(Integrator integrator, A&& a, DA&& da, T t, VecN<T, N>* x, VecN<T, N>* v, T h,
                     const NewtonOptions& newton, NewtonReport* report,
                     AccelerationCache<T, N>* cache = nullptr) {
  using V = VecN<T, N>;
  using Y = VecN<T, 2 * N>;
  EDDY_DCHECK(IsValidIntegrator(integrator));
  NewtonReport r;  // a value outside the enum: no step, converged = false
  switch (integrator) {
    case Integrator::kSymplecticEuler:
      StepSymplecticEuler(a, t, x, v, h);
      r.function_evaluations = 1;
      r.converged = true;
      break;
    case Integrator::kLeapfrog: {
      auto a_of_x = [&a](const V& xx, T tt) { return a(xx, V::Zero(), tt); };
      AccelerationCache<T, N> local;
      AccelerationCache<T, N>* c = cache != nullptr ? cache : &local;
      if (!c->valid) {
        c->acceleration = a_of_x(*x, t);
        ++r.function_evaluations;
      }
      StepLeapfrogCached(a_of_x, t, x, v, &c->acceleration, h);
      ++r.function_evaluations;
      r.converged = true;
      c->valid = true;
      break;
    }
    case Integrator::kForwardEuler:
    case Integrator::kBackwardEuler:
    case Integrator::kMidpoint:
    case Integrator::kRk4:
    case Integrator::kImplicitMidpoint: {
      auto f = [&a](T tt, const Y& y) {
        V xx, vv;
        Split<T, N, N>(y, &xx, &vv);
        return Concat(vv, a(xx, vv, tt));
      };
      auto jacobian = [&da](T tt, const Y& y) {
        V xx, vv;
        Split<T, N, N>(y, &xx, &vv);
        MatN<T, N> da_dx, da_dv;
        da(xx, vv, tt, &da_dx, &da_dv);
        MatN<T, 2 * N> j;  // [[0, I], [da_dx, da_dv]]
        for (int i = 0; i < N; ++i) {
          j(i, N + i) = T(1);
          for (int k = 0; k < N; ++k) {
            j(N + i, k) = da_dx(i, k);
            j(N + i, N + k) = da_dv(i, k);
          }
        }
        return j;
      };
      const Y y1 = StepFirstOrder(integrator, f, jacobian, t, Concat(*x, *v), h, newton, &r);
      Split<T, N, N>(y1, x, v);
      break;
    }
  }
  if (report != nullptr) *report = r;
}

}  // namespace eddy

#endif  // EDDY_SERVER_INTEGRATE_INTEGRATORS_H_
