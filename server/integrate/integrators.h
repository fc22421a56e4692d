// ODE steppers: one step of forward Euler, backward Euler, explicit midpoint
// and classic RK4 for first-order systems y' = f(t, y), and of symplectic
// Euler and leapfrog (velocity Verlet) for second-order systems
// x'' = a(x, v, t). Header-only and allocation-free; hot loops call these
// directly and get no Status (validate with ParseIntegrator and
// CheckForceCompatible at the edge).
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
//
// Orders (global error ~ h^p): euler 1, backward-euler 1, midpoint 2,
// rk4 4, symplectic-euler 1, leapfrog 2.

#ifndef EDDY_SERVER_INTEGRATE_INTEGRATORS_H_
#define EDDY_SERVER_INTEGRATE_INTEGRATORS_H_

#include <cassert>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/integrate/vecn.h"

namespace eddy {

// Integrator identifies a stepping method. Names (IntegratorName) are the
// strings the service and CLI accept.
enum class Integrator {
  kForwardEuler,     // "euler": explicit, order 1, 1 evaluation per step
  kBackwardEuler,    // "backward-euler": implicit (Newton), order 1, L-stable
  kMidpoint,         // "midpoint": explicit midpoint, order 2, 2 evaluations
  kRk4,              // "rk4": classic Runge-Kutta, order 4, 4 evaluations
  kSymplecticEuler,  // "symplectic-euler": x'' = a only, order 1, symplectic
  kLeapfrog,         // "leapfrog": x'' = a(x, t) only, order 2, symplectic
};

// Every Integrator, in enum order.
inline constexpr Integrator kAllIntegrators[] = {
    Integrator::kForwardEuler, Integrator::kBackwardEuler,   Integrator::kMidpoint,
    Integrator::kRk4,          Integrator::kSymplecticEuler, Integrator::kLeapfrog,
};

// IntegratorName returns the canonical name ("euler", "backward-euler",
// "midpoint", "rk4", "symplectic-euler", "leapfrog"), or "unknown" for a
// value outside the enum.
inline absl::string_view IntegratorName(Integrator integrator) {
  switch (integrator) {
    case Integrator::kForwardEuler:
      return "euler";
    case Integrator::kBackwardEuler:
      return "backward-euler";
    case Integrator::kMidpoint:
      return "midpoint";
    case Integrator::kRk4:
      return "rk4";
    case Integrator::kSymplecticEuler:
      return "symplectic-euler";
    case Integrator::kLeapfrog:
      return "leapfrog";
  }
  return "unknown";
}

// True if `integrator` is one of the enumerators (guards casts from ints).
inline bool IsValidIntegrator(Integrator integrator) {
  for (Integrator i : kAllIntegrators) {
    if (i == integrator) return true;
  }
  return false;
}

// ParseIntegrator is the inverse of IntegratorName (exact, case-sensitive).
// Unknown names give INVALID_ARGUMENT listing the accepted ones.
inline absl::StatusOr<Integrator> ParseIntegrator(absl::string_view name) {
  for (Integrator i : kAllIntegrators) {
    if (IntegratorName(i) == name) return i;
  }
  return absl::InvalidArgumentError(
      std::string("unknown integrator \"") + std::string(name) +
      "\"; expected one of euler, backward-euler, midpoint, rk4, symplectic-euler, leapfrog");
}

// NominalOrder: p such that the global error is O(h^p): 1, 1, 2, 4, 1, 2.
inline int NominalOrder(Integrator integrator) {
  switch (integrator) {
    case Integrator::kForwardEuler:
    case Integrator::kBackwardEuler:
    case Integrator::kSymplecticEuler:
      return 1;
    case Integrator::kMidpoint:
    case Integrator::kLeapfrog:
      return 2;
    case Integrator::kRk4:
      return 4;
  }
  return 0;
}

// IsSecondOrderOnly: true for symplectic Euler and leapfrog, which need the
// split form x'' = a (a position and a velocity) and cannot step a general
// first-order system y' = f(t, y) such as advection x' = u(x, t).
inline bool IsSecondOrderOnly(Integrator integrator) {
  return integrator == Integrator::kSymplecticEuler || integrator == Integrator::kLeapfrog;
}

// ForceEvaluationsPerStep: nominal evaluations of f (or a) per step: euler 1,
// midpoint 2, rk4 4, symplectic-euler 1, leapfrog 1 (with the cached
// acceleration; 2 without). Backward Euler reports 1 per Newton iteration
// here; its real count (and its Jacobian evaluations) are in NewtonReport.
inline int ForceEvaluationsPerStep(Integrator integrator) {
  switch (integrator) {
    case Integrator::kForwardEuler:
    case Integrator::kBackwardEuler:
    case Integrator::kSymplecticEuler:
    case Integrator::kLeapfrog:
      return 1;
    case Integrator::kMidpoint:
      return 2;
    case Integrator::kRk4:
      return 4;
  }
  return 0;
}

// CheckForceCompatible: FAILED_PRECONDITION for leapfrog with a force that
// depends on velocity (velocity Verlet's second kick would need the unknown
// v_{k+1}; we refuse rather than silently lag the velocity). OK otherwise,
// including symplectic Euler, which evaluates a(x_{k+1}, v_k, t + h).
inline absl::Status CheckForceCompatible(Integrator integrator, bool force_depends_on_velocity) {
  if (integrator == Integrator::kLeapfrog && force_depends_on_velocity) {
    return absl::FailedPreconditionError(
        "leapfrog requires a force independent of velocity (e.g. no drag); use "
        "symplectic-euler, rk4, midpoint, euler or backward-euler for velocity-dependent "
        "forces");
  }
  return absl::OkStatus();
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
// Backward Euler: y1 = y + h f(t + h, y1), solved by Newton's method with the
// analytic Jacobian: (I - h J(t + h, z)) dz = -(z - y - h f(t + h, z)),
// z <- z + dz, starting from z = y.

struct NewtonOptions {
  // Converged when |dz| <= tolerance * (1 + |z|) for the Newton update dz
  // and the updated iterate z (Euclidean norms). Typical 1e-12; in (0, 1).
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
  // |z - y - h f(t + h, z)| at the last iterate at which f was evaluated
  // (the one before the final update; an upper bound in practice).
  double residual_norm = 0;
};

// StepBackwardEuler returns y(t + h) by backward Euler. `f` is callable as
// `VecN<T,N> f(T t, const VecN<T,N>& y)` and `jacobian` as
// `MatN<T,N> jacobian(T t, const VecN<T,N>& y)` with J(i, j) = ∂f_i/∂y_j.
// Stops after options.max_iterations updates at most; on non-convergence or
// a singular Newton matrix sets report->converged = false and returns the
// last iterate. `report` may be null; it is overwritten, not accumulated.
template <typename T, int N, typename F, typename J>
VecN<T, N> StepBackwardEuler(F&& f, J&& jacobian, T t, const VecN<T, N>& y, T h,
                             const NewtonOptions& options, NewtonReport* report) {
  NewtonReport r;
  const T t1 = t + h;
  VecN<T, N> z = y;
  for (int it = 0; it < options.max_iterations; ++it) {
    const VecN<T, N> fz = f(t1, z);
    ++r.function_evaluations;
    const VecN<T, N> residual = z - y - h * fz;
    r.residual_norm = static_cast<double>(Norm(residual));
    const MatN<T, N> jz = jacobian(t1, z);
    ++r.jacobian_evaluations;
    VecN<T, N> dz;
    if (!SolveLinear(MatN<T, N>::Identity() - h * jz, -residual, &dz)) break;
    z += dz;
    ++r.iterations;
    if (Norm(dz) <= T(options.tolerance) * (T(1) + Norm(z))) {
      r.converged = true;
      break;
    }
  }
  if (report != nullptr) *report = r;
  return z;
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

// StepFirstOrder returns y(t + h) by `integrator`; f and jacobian as for
// StepBackwardEuler (the Jacobian is only called by backward Euler, but
// must be callable). Fills *report (may be null) for every method:
// explicit methods report their evaluations and converged = true.
// REQUIRES: !IsSecondOrderOnly(integrator). (Violations assert in debug
// builds; in release they return y unchanged with converged = false.)
template <typename T, int N, typename F, typename J>
VecN<T, N> StepFirstOrder(Integrator integrator, F&& f, J&& jacobian, T t, const VecN<T, N>& y, T h,
                          const NewtonOptions& newton, NewtonReport* report) {
  NewtonReport explicit_report;
  explicit_report.converged = true;
  explicit_report.function_evaluations = ForceEvaluationsPerStep(integrator);
  VecN<T, N> y1;
  switch (integrator) {
    case Integrator::kBackwardEuler:
      return StepBackwardEuler(f, jacobian, t, y, h, newton, report);
    case Integrator::kForwardEuler:
      y1 = StepForwardEuler(f, t, y, h);
      break;
    case Integrator::kMidpoint:
      y1 = StepMidpoint(f, t, y, h);
      break;
    case Integrator::kRk4:
      y1 = StepRk4(f, t, y, h);
      break;
    case Integrator::kSymplecticEuler:
    case Integrator::kLeapfrog:
    default:
      assert(false && "StepFirstOrder: second-order-only integrator");
      explicit_report = NewtonReport();
      y1 = y;
      break;
  }
  if (report != nullptr) *report = explicit_report;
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
//       Jacobians; only backward Euler calls it.
// euler, backward-euler, midpoint and rk4 step the first-order system
// y = (x, v), y' = (v, a(x, v, t)) of size 2N (Jacobian [[0, I], [da_dx,
// da_dv]]); symplectic-euler and leapfrog use their dedicated steppers.
// Leapfrog calls a(x, 0, t) (zero velocity: the force must not depend on
// it) and, if `cache` is non-null, uses and refreshes it: one evaluation
// per step once warm, two on the first step (or always with a null cache).
// Fills *report (may be null) with this step's evaluations.
// REQUIRES: x, v non-null; CheckForceCompatible(integrator, a depends on
// v).ok(). Allocation-free.
template <typename T, int N, typename A, typename DA>
void StepSecondOrder(Integrator integrator, A&& a, DA&& da, T t, VecN<T, N>* x, VecN<T, N>* v, T h,
                     const NewtonOptions& newton, NewtonReport* report,
                     AccelerationCache<T, N>* cache = nullptr) {
  using V = VecN<T, N>;
  using Y = VecN<T, 2 * N>;
  NewtonReport r;
  r.converged = true;
  switch (integrator) {
    case Integrator::kSymplecticEuler:
      StepSymplecticEuler(a, t, x, v, h);
      r.function_evaluations = 1;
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
      c->valid = true;
      break;
    }
    case Integrator::kForwardEuler:
    case Integrator::kBackwardEuler:
    case Integrator::kMidpoint:
    case Integrator::kRk4:
    default: {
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
