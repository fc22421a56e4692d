#include "server/analysis/study.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "server/integrate/integrators.h"
#include "server/integrate/vecn.h"
#include "server/util/check.h"
#include "server/util/status.h"

namespace eddy {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kPi = kTwoPi / 2;
constexpr int kMaxStepsPerRow = 10'000'000;
constexpr int kMaxStepEntries = 64;
// The kField reference uses this many times the finest row's step count.
constexpr int64_t kReferenceRefinement = 16;
// A row's step count is taken this many times: forward, back (return_error),
// the timing run (ns_per_step) and twice for volume_error (the linear
// problems' two basis runs; the field's variational run, 12 unknowns).
constexpr int64_t kPassesPerRow = 5;
// Poll should_cancel every this many steps inside a run: 4096 steps of a
// 12-octave implicit step through curl noise take ~10 ms (1 s under ASan at
// 2^16), and a poll costs ~0.1 us.
constexpr int64_t kCancelPollMask = (int64_t{1} << 12) - 1;

template <int M>
using State = VecN<double, M>;

bool Cancelled(const std::function<bool()>& should_cancel) {
  return should_cancel != nullptr && should_cancel();
}

// True if y lies outside the closed ball of the given radius around
// `centre` (the blow-up test; see kBlowUpFactor).
template <int M>
bool OutsideBall(const State<M>& y, const State<M>& centre, double radius) {
  const State<M> d = y - centre;
  return Dot(d, d) > radius * radius;
}

// ---------------------------------------------------------------------------
// The row runner, generic over the phase-space dimension M.
//
// make_stepper() returns a fresh stepper (it may hold state such as the
// leapfrog acceleration cache), callable as
//   void step(double t, State<M>* y, double h, NewtonReport* report).
// The observer provides
//   bool Compared(int64_t k)                  is step k's error measured?
//   double Error(int64_t k, double t, y)      |y_k − y(t_k)|
//   bool HasInvariant()                       is there a drift to track?
//   double Drift(y)                           signed relative drift
//   bool Blown(y)                             outside the blow-up ball
//
// A row stops at its first blown or non-finite state (StudyRow::
// blow_up_step); every value it reports comes from the finite states up to
// there, so it is finite.

template <int M, typename MakeStepper, typename MakeBack, typename Observer>
bool RunRow(Integrator integrator, int64_t n, double duration, const State<M>& y0,
            const MakeStepper& make_stepper, const MakeBack& make_back, const Observer& observer,
            double fd_delta, const std::function<bool()>& should_cancel, StudyRow* row) {
  const absl::Time start = absl::Now();
  row->integrator = integrator;
  row->steps = n;
  const double h = duration / static_cast<double>(n);
  row->h = h;

  const bool invariant = observer.HasInvariant();
  const int laps =
      invariant ? std::max(1, static_cast<int>(std::ceil(duration / kTwoPi - 1e-9))) : 0;
  int laps_reached = 0;
  std::vector<double> lap_max_drift(static_cast<size_t>(laps), 0.0);
  double max_error = 0;
  double last_error = 0;  // at the last compared state (step 0: exact)
  double max_drift = 0;
  // Sums for the drift-time correlation.
  double st = 0, sd = 0, stt = 0, sdd = 0, std_ = 0;
  int64_t taken = 0;
  auto step = make_stepper();
  State<M> y = y0;
  for (int64_t k = 1; k <= n; ++k) {
    const State<M> previous = y;
    NewtonReport report;
    step(static_cast<double>(k - 1) * h, &y, h, &report);
    row->force_evaluations += report.function_evaluations;
    row->jacobian_evaluations += report.jacobian_evaluations;
    if (!report.converged) {
      ++row->newton_failures;
      row->unstable = true;
    }
    if (!IsFinite(y)) {  // blew up within this step: keep the last finite state
      row->blow_up_step = k;
      y = previous;
      break;
    }
    const double t = k == n ? duration : static_cast<double>(k) * h;
    if (observer.Compared(k)) {
      last_error = observer.Error(k, t, y);
      max_error = std::max(max_error, last_error);
    }
    taken = k;
    if (invariant) {
      const double signed_drift = observer.Drift(y);
      st += t;
      sd += signed_drift;
      stt += t * t;
      sdd += signed_drift * signed_drift;
      std_ += t * signed_drift;
      const double drift = std::abs(signed_drift);
      max_drift = std::max(max_drift, drift);
      const int lap =
          std::min(laps - 1, static_cast<int>((static_cast<double>(k) - 0.5) * h / kTwoPi));
      lap_max_drift[static_cast<size_t>(lap)] =
          std::max(lap_max_drift[static_cast<size_t>(lap)], drift);
      laps_reached = lap + 1;
    }
    if (observer.Blown(y)) {  // measured above, then stop
      row->blow_up_step = k;
      break;
    }
    if ((k & kCancelPollMask) == 0 && Cancelled(should_cancel)) return false;
  }
  if (row->blow_up_step.has_value()) row->unstable = true;
  row->wall_seconds = absl::ToDoubleSeconds(absl::Now() - start);  // the run alone
  if (invariant && taken >= 3) {
    const double m = static_cast<double>(taken);
    const double var_t = stt - st * st / m, var_d = sdd - sd * sd / m;
    // No variation (or only rounding of it): no correlation to report.
    if (var_t > 0 && var_d > 1e-30 * m) {
      row->energy_time_correlation =
          std::clamp((std_ - st * sd / m) / std::sqrt(var_t * var_d), -1.0, 1.0);
    }
  }
  // Reversibility: back from the last state with step −h.
  if (!row->blow_up_step.has_value()) {
    auto back = make_back();
    State<M> z = y;
    for (int64_t k = n; k >= 1; --k) {
      NewtonReport ignored;
      back(static_cast<double>(k) * h, &z, -h, &ignored);
      if ((k & kCancelPollMask) == 0 && Cancelled(should_cancel)) return false;
    }
    if (IsFinite(z)) row->return_error = Norm(z - y0);
  }
  // Work: the stepping alone, the fastest of runs repeated within 0.1 ms
  // (a row of 16 steps takes ~0.2 µs: hundreds of runs; a study of 64 rows
  // x 7 integrators adds 45 ms at most).
  {
    absl::Duration best = absl::InfiniteDuration(), spent;
    State<M> sink = State<M>::Zero();
    for (int run = 0; run < 1000 && (run == 0 || spent < absl::Microseconds(100)); ++run) {
      const absl::Time begin = absl::Now();
      auto timed = make_stepper();
      State<M> x = y0;
      for (int64_t k = 1; k <= taken; ++k) {
        NewtonReport ignored;
        timed(static_cast<double>(k - 1) * h, &x, h, &ignored);
        if ((k & kCancelPollMask) == 0 && Cancelled(should_cancel)) return false;
      }
      sink = sink + x;  // keeps the run
      const absl::Duration took = absl::Now() - begin;
      best = std::min(best, took);
      spent += took;
    }
    volatile double keep = sink[0];  // the runs' result is used
    (void)keep;
    row->ns_per_step = taken > 0 ? absl::ToDoubleNanoseconds(best) / static_cast<double>(taken) : 0;
  }
  row->final_error = last_error;
  row->max_error = max_error;
  if (invariant) {
    row->drift = observer.Drift(y);
    row->max_drift = max_drift;
    lap_max_drift.resize(static_cast<size_t>(laps_reached));
    row->lap_max_drift = std::move(lap_max_drift);
  }

  // One-step area factor: det of the central-difference Jacobian of the
  // step map at y0.
  MatN<double, M> jacobian;
  for (int j = 0; j < M; ++j) {
    State<M> plus = y0, minus = y0;
    plus[j] += fd_delta;
    minus[j] -= fd_delta;
    NewtonReport ignored;
    auto step_plus = make_stepper();
    step_plus(0.0, &plus, h, &ignored);
    auto step_minus = make_stepper();
    step_minus(0.0, &minus, h, &ignored);
    for (int i = 0; i < M; ++i) jacobian(i, j) = (plus[i] - minus[i]) / (2 * fd_delta);
  }
  row->area_factor = Determinant(jacobian);
  EDDY_DCHECK(std::isfinite(row->area_factor));
  return true;
}

// ---------------------------------------------------------------------------
// Problems.

// The closed-form problems' exact solutions stay in the unit ball around 0
// (circle radius 1, oscillator |(x, v)| = sqrt(2E) = 1, decay |y| <= 1).
const double kClosedFormBlowUpRadius = kBlowUpFactor * 1.0;

// Observer for the unit circle / oscillator in phase space (q, v), with
// exact solution (cos t, −sin t). For the circle in (x, y) coordinates
// (first-order integrators) pass circle_xy = true: exact (cos t, sin t).
struct HarmonicObserver {
  bool circle_xy = false;  // state is (x, y), not (q, v)
  bool energy = false;     // drift is energy (oscillator), else radius
  bool path_from_qv = false;  // the circle run as (q, v) = (x, −y): paths show (x, y)

  void AppendPath(const State<2>& y, std::vector<double>* path) const {
    path->push_back(y[0]);
    path->push_back(path_from_qv ? -y[1] : y[1]);
  }

  bool Compared(int64_t) const { return true; }
  double Error(int64_t, double t, const State<2>& y) const {
    const double s = circle_xy ? std::sin(t) : -std::sin(t);
    return Norm(y - State<2>{{std::cos(t), s}});
  }
  bool HasInvariant() const { return true; }
  double Drift(const State<2>& y) const {
    // r0 = 1, E_0 = 1/2: radius drift |y| − 1, energy drift |y|² − 1.
    return energy ? Dot(y, y) - 1 : Norm(y) - 1;
  }
  bool Blown(const State<2>& y) const {
    return OutsideBall(y, State<2>::Zero(), kClosedFormBlowUpRadius);
  }
};

struct DecayObserver {
  double lambda;
  void AppendPath(const State<1>& y, std::vector<double>* path) const { path->push_back(y[0]); }
  bool Compared(int64_t) const { return true; }
  double Error(int64_t, double t, const State<1>& y) const {
    return std::abs(y[0] - std::exp(-lambda * t));
  }
  bool HasInvariant() const { return false; }
  double Drift(const State<1>&) const { return 0; }
  bool Blown(const State<1>& y) const {
    return OutsideBall(y, State<1>::Zero(), kClosedFormBlowUpRadius);
  }
};

// Field: compare against the reference stored at reference_points + 1
// equally spaced times; blown outside kBlowUpFactor times the reference's
// largest distance from the start.
struct FieldObserver {
  const std::vector<State<3>>* reference;
  int64_t reference_points;
  int64_t n;
  double blow_up_radius;
  bool Compared(int64_t k) const { return (k * reference_points) % n == 0; }
  double Error(int64_t k, double, const State<3>& y) const {
    return Norm(y - (*reference)[static_cast<size_t>(k * reference_points / n)]);
  }
  bool HasInvariant() const { return false; }
  double Drift(const State<3>&) const { return 0; }
  bool Blown(const State<3>& y) const { return OutsideBall(y, reference->front(), blow_up_radius); }
  void AppendPath(const State<3>& y, std::vector<double>* path) const {
    path->insert(path->end(), y.c.begin(), y.c.end());
  }
};

// Self-convergence: the row's states against its 2N-step twin's, stored
// at the row's n + 1 step times (`valid` of them: the twin stops where it
// blew up); invariant and blow-up from the problem's own observer.
template <int M, typename Inner>
struct SelfObserver {
  Inner inner;
  const std::vector<State<M>>* twin;
  int64_t valid;
  void AppendPath(const State<M>& y, std::vector<double>* path) const {
    inner.AppendPath(y, path);
  }
  bool Compared(int64_t k) const { return k < valid; }
  double Error(int64_t k, double, const State<M>& y) const {
    return Norm(y - (*twin)[static_cast<size_t>(k)]);
  }
  bool HasInvariant() const { return inner.HasInvariant(); }
  double Drift(const State<M>& y) const { return inner.Drift(y); }
  bool Blown(const State<M>& y) const { return inner.Blown(y); }
};

// How a row runs: against its 2N-step twin (kSelf), and whether it keeps
// its path (StudyConfig::record_paths).
struct RowOptions {
  bool self = false;
  bool record_path = false;
};

// The row's states y_0..y_N in the problem's coordinates (Inner::AppendPath),
// up to its last finite state inside the blow-up ball (the state a blown
// row reports); a separate run of the same steps, so the row's own timing
// is unaffected. False if cancelled.
template <int M, typename MakeStepper, typename Inner>
bool RecordPath(int64_t n, double duration, const State<M>& y0, const MakeStepper& make_stepper,
                const Inner& inner, const std::function<bool()>& should_cancel,
                std::vector<double>* path) {
  path->reserve(static_cast<size_t>((n + 1) * M));
  inner.AppendPath(y0, path);
  const double h = duration / static_cast<double>(n);
  auto step = make_stepper();
  State<M> y = y0;
  for (int64_t k = 1; k <= n; ++k) {
    NewtonReport ignored;
    step(static_cast<double>(k - 1) * h, &y, h, &ignored);
    if (!IsFinite(y)) break;
    inner.AppendPath(y, path);
    if (inner.Blown(y)) break;
    if ((k & kCancelPollMask) == 0 && Cancelled(should_cancel)) return false;
  }
  return true;
}

// Runs 2n steps and keeps every second state (n + 1 of them, the start
// first); stops at the first state that is not finite or blown. Returns
// how many states it kept, or -1 if cancelled.
template <int M, typename MakeStepper, typename Inner>
int64_t RecordTwin(int64_t n, double duration, const State<M>& y0, const MakeStepper& make_stepper,
                   const Inner& inner, const std::function<bool()>& should_cancel,
                   std::vector<State<M>>* states) {
  states->assign(static_cast<size_t>(n + 1), State<M>());
  (*states)[0] = y0;
  const int64_t fine = 2 * n;
  const double h = duration / static_cast<double>(fine);
  auto step = make_stepper();
  State<M> y = y0;
  for (int64_t k = 1; k <= fine; ++k) {
    NewtonReport ignored;
    step(static_cast<double>(k - 1) * h, &y, h, &ignored);
    if (!IsFinite(y) || inner.Blown(y)) return (k - 1) / 2 + 1;
    if (k % 2 == 0) (*states)[static_cast<size_t>(k / 2)] = y;
    if ((k & kCancelPollMask) == 0 && Cancelled(should_cancel)) return -1;
  }
  return n + 1;
}

// A row against the problem's own observer, or (self) against its twin;
// false if cancelled.
template <int M, typename MakeStepper, typename MakeBack, typename Inner>
bool RunRowWith(const RowOptions& options, Integrator integrator, int64_t n, double duration,
                const State<M>& y0, const MakeStepper& make_stepper, const MakeBack& make_back,
                const Inner& inner, double fd_delta, const std::function<bool()>& should_cancel,
                StudyRow* row) {
  if (options.record_path) {
    if (!RecordPath<M>(n, duration, y0, make_stepper, inner, should_cancel, &row->path)) {
      return false;
    }
  }
  if (!options.self) {
    return RunRow<M>(integrator, n, duration, y0, make_stepper, make_back, inner, fd_delta,
                     should_cancel, row);
  }
  std::vector<State<M>> twin;
  const int64_t valid = RecordTwin<M>(n, duration, y0, make_stepper, inner, should_cancel, &twin);
  if (valid < 0) return false;
  if (!RunRow<M>(integrator, n, duration, y0, make_stepper, make_back,
                 SelfObserver<M, Inner>{inner, &twin, valid}, fd_delta, should_cancel, row)) {
    return false;
  }
  // A twin that blew up leaves the rest of the row without a comparison.
  if (valid < n + 1) row->unstable = true;
  return true;
}

// The circle (x, y)' = (−y, x) for the first-order integrators.
State<2> CircleRhs(double, const State<2>& y) { return State<2>{{-y[1], y[0]}}; }
MatN<double, 2> CircleJacobian(double, const State<2>&) { return MatN<double, 2>{{0, -1, 1, 0}}; }

// Steppers for x'' = −x in 1D through the second-order dispatcher, on the
// phase state (x, v). With `adjoint`, symplectic Euler steps as its
// adjoint (kick, then drift), which with step −h inverts a step of the
// drift-then-kick method: the pair behind its reversibility.
auto HarmonicSecondOrderStepper(Integrator integrator, const NewtonOptions& newton,
                                bool adjoint = false) {
  return [integrator, &newton, adjoint]() {
    using V1 = VecN<double, 1>;
    return [integrator, &newton, adjoint, cache = AccelerationCache<double, 1>()](
               double t, State<2>* y, double h, NewtonReport* report) mutable {
      auto a = [](const V1& x, const V1&, double) { return -x; };
      if (adjoint && integrator == Integrator::kSymplecticEuler) {
        (*y)[1] += h * -(*y)[0];  // v += h a(x)
        (*y)[0] += h * (*y)[1];   // x += h v
        report->function_evaluations = 1;
        report->converged = true;
        return;
      }
      auto da = [](const V1&, const V1&, double, MatN<double, 1>* dx, MatN<double, 1>* dv) {
        (*dx)(0, 0) = -1;
        (*dv)(0, 0) = 0;
      };
      V1 x{{(*y)[0]}}, v{{(*y)[1]}};
      StepSecondOrder(integrator, a, da, t, &x, &v, h, newton, report, &cache);
      *y = State<2>{{x[0], v[0]}};
    };
  };
}

// Steppers for a first-order system through StepFirstOrder.
template <int M, typename F, typename J>
auto FirstOrderStepper(Integrator integrator, const NewtonOptions& newton, F f, J jac) {
  return [integrator, &newton, f, jac]() {
    return [integrator, &newton, f, jac](double t, State<M>* y, double h, NewtonReport* report) {
      *y = StepFirstOrder(integrator, f, jac, t, *y, h, newton, report);
    };
  };
}

// f(t, x) of the field problem, from its FieldVelocityFn.
auto FieldRhs(const FieldVelocityFn* field) {
  return [field](double t, const State<3>& x) {
    State<3> v;
    (*field)(t, x.c.data(), v.c.data(), nullptr);
    return v;
  };
}

// The kField reference path and the blow-up ball it defines.
struct FieldReference {
  // `points` + 1 states at times j · duration / points.
  std::vector<State<3>> states;
  // kBlowUpFactor × the largest distance of `states` from the start.
  double blow_up_radius = 0;
};

// Runs RK4 with refinement × points steps. CANCELLED if should_cancel
// fired; INVALID_ARGUMENT if the path is not finite (the field's velocity
// is not finite along it).
absl::Status ComputeFieldReference(const FieldVelocityFn& field, const State<3>& x0,
                                   double duration, int64_t points, int64_t refinement,
                                   const std::function<bool()>& should_cancel,
                                   FieldReference* out) {
  auto f = FieldRhs(&field);
  const int64_t total = points * refinement;
  const double h = duration / static_cast<double>(total);
  out->states.assign(static_cast<size_t>(points + 1), State<3>());
  out->states[0] = x0;
  State<3> x = x0;
  double extent = 0;
  for (int64_t j = 1; j <= total; ++j) {
    const double t = static_cast<double>(j - 1) * h;
    x = StepRk4(f, t, x, h);
    if (!IsFinite(x)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "field: the RK4 reference path is not finite after t = %g s (the velocity is not "
          "finite along it)",
          t));
    }
    if (j % refinement == 0) {
      out->states[static_cast<size_t>(j / refinement)] = x;
      extent = std::max(extent, Norm(x - x0));
    }
    if ((j & kCancelPollMask) == 0 && Cancelled(should_cancel)) {
      return absl::CancelledError("convergence study cancelled");
    }
  }
  out->blow_up_radius = kBlowUpFactor * extent;
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// Validation.

bool AppliesTo(Integrator integrator, StudyProblem problem) {
  return !IsSecondOrderOnly(integrator) || problem == StudyProblem::kCircle ||
         problem == StudyProblem::kOscillator;
}

bool IsValidProblem(StudyProblem p) {
  return p == StudyProblem::kCircle || p == StudyProblem::kOscillator ||
         p == StudyProblem::kDecay || p == StudyProblem::kField;
}

int64_t RowSteps(const StudyConfig& config, int steps) {
  if (config.problem == StudyProblem::kCircle) {
    return std::max<int64_t>(1, std::llround(static_cast<double>(steps) * config.laps));
  }
  return steps;
}

double Duration(const StudyConfig& config) {
  switch (config.problem) {
    case StudyProblem::kCircle:
      return kTwoPi * config.laps;
    case StudyProblem::kOscillator:
      return config.duration > 0 ? config.duration : kTwoPi * config.laps;
    case StudyProblem::kDecay:
    case StudyProblem::kField:
      return config.duration > 0 ? config.duration : 1.0;
  }
  return 1.0;
}

absl::Status Validate(const StudyConfig& config) {
  if (!IsValidProblem(config.problem)) {
    return absl::InvalidArgumentError(absl::StrCat("problem = ", static_cast<int>(config.problem),
                                                   " is not a known study problem"));
  }
  for (size_t i = 0; i < config.integrators.size(); ++i) {
    const Integrator integrator = config.integrators[i];
    if (!IsValidIntegrator(integrator)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "integrators[", i, "] = ", static_cast<int>(integrator), " is not a known integrator"));
    }
    for (size_t j = 0; j < i; ++j) {
      if (config.integrators[j] == integrator) {
        return absl::InvalidArgumentError(absl::StrCat("integrators[", i,
                                                       "] = ", IntegratorName(integrator),
                                                       " repeats integrators[", j, "]"));
      }
    }
  }
  if (config.steps.empty() || static_cast<int>(config.steps.size()) > kMaxStepEntries) {
    return absl::InvalidArgumentError(absl::StrCat("steps has ", config.steps.size(),
                                                   " entries; expected 1 to ", kMaxStepEntries));
  }
  for (size_t i = 0; i < config.steps.size(); ++i) {
    EDDY_RETURN_IF_ERROR(
        CheckIntRange(absl::StrCat("steps[", i, "]"), config.steps[i], 1, kMaxStepsPerRow));
  }
  EDDY_RETURN_IF_ERROR(CheckRange("laps", config.laps, 0, 1e4, Interval::kOpenClosed));
  EDDY_RETURN_IF_ERROR(CheckRange("duration", config.duration, 0, 1e6, Interval::kClosed));
  EDDY_RETURN_IF_ERROR(CheckRange("decay_rate", config.decay_rate, 0, 1e6, Interval::kOpenClosed));
  EDDY_RETURN_IF_ERROR(
      CheckRange("newton.tolerance", config.newton.tolerance, 0, 1, Interval::kOpen));
  EDDY_RETURN_IF_ERROR(
      CheckIntRange("newton.max_iterations", config.newton.max_iterations, 1, 1000));
  EDDY_RETURN_IF_ERROR(
      CheckIntRange("max_total_steps", config.max_total_steps, 1, 1'000'000'000'000));
  if (config.problem == StudyProblem::kField) {
    if (config.field_velocity == nullptr) {
      return absl::InvalidArgumentError(
          "field_velocity is not set; the field problem needs a velocity callable");
    }
    for (int i = 0; i < 3; ++i) {
      EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat("field_start[", i, "]"), config.field_start[i],
                                      -1e6, 1e6, Interval::kClosed));
    }
  }
  const bool field = config.problem == StudyProblem::kField;
  if ((config.reference == StudyReference::kExact && field) ||
      (config.reference == StudyReference::kFineRk4 && !field)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "reference = ", StudyReferenceName(config.reference), " does not apply to the ",
        StudyProblemName(config.problem), " problem; use ", field ? "fine-rk4" : "exact",
        " (its default) or self"));
  }
  if (config.reference != StudyReference::kDefault && config.reference != StudyReference::kExact &&
      config.reference != StudyReference::kFineRk4 && config.reference != StudyReference::kSelf) {
    return absl::InvalidArgumentError(absl::StrCat(
        "reference = ", static_cast<int>(config.reference), " is not a known study reference"));
  }
  for (Integrator integrator : config.integrators) {
    if (!AppliesTo(integrator, config.problem)) {
      return absl::FailedPreconditionError(absl::StrCat(
          IntegratorName(integrator),
          " needs a second-order system x'' = a and does not apply to "
          "the first-order ",
          StudyProblemName(config.problem), " problem; use ", FirstOrderIntegratorNames()));
    }
  }
  return absl::OkStatus();
}

StudyReference UsedReference(const StudyConfig& config) {
  if (config.reference != StudyReference::kDefault) return config.reference;
  return config.problem == StudyProblem::kField ? StudyReference::kFineRk4 : StudyReference::kExact;
}

std::vector<Integrator> Selected(const StudyConfig& config) {
  if (!config.integrators.empty()) return config.integrators;
  return std::vector<Integrator>(std::begin(kAllIntegrators), std::end(kAllIntegrators));
}

// det of the N-step map of a linear problem: the map applied to each basis
// vector (Newton-based steppers are linear up to their tolerance).
template <int M, typename MakeStepper>
double LinearMapDeterminant(const MakeStepper& make_stepper, int64_t n, double duration) {
  const double h = duration / static_cast<double>(n);
  MatN<double, M> map;
  for (int j = 0; j < M; ++j) {
    State<M> y = State<M>::Zero();
    y[j] = 1;
    auto step = make_stepper();
    for (int64_t k = 1; k <= n; ++k) {
      NewtonReport ignored;
      step(static_cast<double>(k - 1) * h, &y, h, &ignored);
    }
    for (int i = 0; i < M; ++i) map(i, j) = y[i];
  }
  return Determinant(map);
}

// det of D Φ_h^N along the field problem's path: the row's method on the
// augmented system (x, Y), x' = v(x), Y' = J(x) Y, Y(0) = I (3 + 9
// unknowns). Runge-Kutta methods commute with this linearisation, so Y_N
// is the discrete map's derivative. The implicit methods' Newton uses the
// block-diagonal part of the augmented Jacobian (the J'(x) Y coupling left
// out): the solution is the same, only its convergence is slower.
double FieldMapDeterminant(const FieldVelocityFn* field, Integrator integrator,
                           const NewtonOptions& newton, const State<3>& x0, int64_t n,
                           double duration, const std::function<bool()>& should_cancel,
                           bool* cancelled) {
  using A = State<12>;
  auto velocity_and_jacobian = [field](double t, const A& z, State<3>* v, MatN<double, 3>* j) {
    const double x[3] = {z[0], z[1], z[2]};
    double jac[3][3];
    (*field)(t, x, v->c.data(), jac);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) (*j)(r, c) = jac[r][c];
    }
  };
  auto f = [&](double t, const A& z) {
    State<3> v;
    MatN<double, 3> j;
    velocity_and_jacobian(t, z, &v, &j);
    A out;
    for (int r = 0; r < 3; ++r) {
      out[r] = v[r];
      for (int c = 0; c < 3; ++c) {  // (J Y)(r, c), Y row-major in z[3..11]
        double sum = 0;
        for (int k = 0; k < 3; ++k) sum += j(r, k) * z[3 + 3 * k + c];
        out[3 + 3 * r + c] = sum;
      }
    }
    return out;
  };
  auto jac = [&](double t, const A& z) {
    State<3> v;
    MatN<double, 3> j;
    velocity_and_jacobian(t, z, &v, &j);
    MatN<double, 12> m;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        m(r, c) = j(r, c);
        for (int col = 0; col < 3; ++col) m(3 + 3 * r + col, 3 + 3 * c + col) = j(r, c);
      }
    }
    return m;
  };
  A z = A::Zero();
  for (int i = 0; i < 3; ++i) {
    z[i] = x0[i];
    z[3 + 4 * i] = 1;  // Y = I
  }
  const double h = duration / static_cast<double>(n);
  for (int64_t k = 1; k <= n; ++k) {
    NewtonReport ignored;
    z = StepFirstOrder(integrator, f, jac, static_cast<double>(k - 1) * h, z, h, newton, &ignored);
    if ((k & kCancelPollMask) == 0 && Cancelled(should_cancel)) {
      *cancelled = true;
      return 0;
    }
  }
  MatN<double, 3> y;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) y(r, c) = z[3 + 3 * r + c];
  }
  return Determinant(y);
}

// The row's paths (forward, back, timed; self: the twin) without its
// volume; false if cancelled.
bool RunPaths(const StudyConfig& config, Integrator integrator, int64_t n, double duration,
            const FieldReference& reference, int64_t reference_points,
            const std::function<bool()>& should_cancel, StudyRow* row) {
  const NewtonOptions& newton = config.newton;
  const RowOptions options{config.reference == StudyReference::kSelf, config.record_paths};
  switch (config.problem) {
    case StudyProblem::kCircle:
      if (IsSecondOrderOnly(integrator)) {
        // q'' = −q with (q, v) = (x, −y): the same orbit, error and radius.
        return RunRowWith<2>(options, integrator, n, duration, State<2>{{1.0, 0.0}},
                             HarmonicSecondOrderStepper(integrator, newton),
                             HarmonicSecondOrderStepper(integrator, newton, /*adjoint=*/true),
                             HarmonicObserver{false, false, /*path_from_qv=*/true},
                             /*fd_delta=*/1.0, should_cancel, row);
      } else {
        return RunRowWith<2>(options, integrator, n, duration, State<2>{{1.0, 0.0}},
                             FirstOrderStepper<2>(integrator, newton, CircleRhs, CircleJacobian),
                             FirstOrderStepper<2>(integrator, newton, CircleRhs, CircleJacobian),
                             HarmonicObserver{/*circle_xy=*/true}, 1.0, should_cancel, row);
      }
    case StudyProblem::kOscillator:
      return RunRowWith<2>(options, integrator, n, duration, State<2>{{1.0, 0.0}},
                           HarmonicSecondOrderStepper(integrator, newton),
                           HarmonicSecondOrderStepper(integrator, newton, /*adjoint=*/true),
                           HarmonicObserver{/*circle_xy=*/false, /*energy=*/true}, 1.0,
                           should_cancel, row);
    case StudyProblem::kDecay: {
      const double lambda = config.decay_rate;
      auto f = [lambda](double, const State<1>& y) { return -lambda * y; };
      auto jac = [lambda](double, const State<1>&) { return MatN<double, 1>{{-lambda}}; };
      return RunRowWith<1>(options, integrator, n, duration, State<1>{{1.0}},
                           FirstOrderStepper<1>(integrator, newton, f, jac),
                           FirstOrderStepper<1>(integrator, newton, f, jac), DecayObserver{lambda},
                           1.0, should_cancel, row);
    }
    case StudyProblem::kField: {
      const FieldVelocityFn* field = &config.field_velocity;
      auto f = FieldRhs(field);
      auto jac = [field](double t, const State<3>& x) {
        State<3> v;
        double j[3][3];
        (*field)(t, x.c.data(), v.c.data(), j);
        MatN<double, 3> m;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) m(r, c) = j[r][c];
        }
        return m;
      };
      const State<3> x0{{config.field_start[0], config.field_start[1], config.field_start[2]}};
      const double delta = std::cbrt(std::numeric_limits<double>::epsilon()) * (1 + Norm(x0));
      // Self: the reference path (RK4 at the finest count) only sizes the
      // blow-up ball.
      return RunRowWith<3>(
          options, integrator, n, duration, x0, FirstOrderStepper<3>(integrator, newton, f, jac),
          FirstOrderStepper<3>(integrator, newton, f, jac),
          FieldObserver{&reference.states, reference_points, n, reference.blow_up_radius}, delta,
          should_cancel, row);
    }
  }
  return true;
}

// Runs one row of `integrator` with `n` steps; false if cancelled.
bool RunOne(const StudyConfig& config, Integrator integrator, int64_t n, double duration,
            const FieldReference& reference, int64_t reference_points,
            const std::function<bool()>& should_cancel, StudyRow* row) {
  if (!RunPaths(config, integrator, n, duration, reference, reference_points, should_cancel,
                row)) {
    return false;
  }
  if (row->blow_up_step.has_value()) return true;
  const NewtonOptions& newton = config.newton;
  double det = 1;
  switch (config.problem) {
    case StudyProblem::kCircle:
      if (!IsSecondOrderOnly(integrator)) {
        det = LinearMapDeterminant<2>(FirstOrderStepper<2>(integrator, newton, CircleRhs, CircleJacobian), n,
                                      duration);
        break;
      }
      [[fallthrough]];  // (q, v) = (x, −y): the same determinant
    case StudyProblem::kOscillator:
      det = LinearMapDeterminant<2>(HarmonicSecondOrderStepper(integrator, newton), n, duration);
      break;
    case StudyProblem::kDecay:
      return true;
    case StudyProblem::kField: {
      if (!config.field_divergence_free) return true;
      bool cancelled = false;
      const State<3> x0{{config.field_start[0], config.field_start[1], config.field_start[2]}};
      det = FieldMapDeterminant(&config.field_velocity, integrator, newton, x0, n, duration,
                                should_cancel, &cancelled);
      if (cancelled) return false;
      break;
    }
  }
  if (std::isfinite(det)) row->volume_error = std::abs(det - 1);
  return true;
}

// `scale`: the solution's size, for the rounding level (order_fit.h).
IntegratorSummary Summarize(const StudyConfig& config, double duration, Integrator integrator,
                            double scale, std::vector<StudyRow>* rows) {
  IntegratorSummary s;
  s.integrator = integrator;
  std::vector<OrderFitRow> fit_rows;
  int64_t newton_failures = 0;
  int blown_rows = 0;
  for (const StudyRow& row : *rows) {
    newton_failures += row.newton_failures;
    if (row.blow_up_step.has_value()) ++blown_rows;
    if (row.unstable && (!s.largest_unstable_h.has_value() || row.h > *s.largest_unstable_h)) {
      s.largest_unstable_h = row.h;
    }
    fit_rows.push_back({row.h, row.final_error, row.steps, !row.unstable});
  }
  const OrderFit fit = FitOrder(fit_rows, NominalOrder(integrator), scale);
  for (size_t i = 0; i < rows->size(); ++i) (*rows)[i].regime = fit.regimes[i];
  s.rows_used = fit.rows_used;
  s.observed_order = fit.order;
  s.order_ci_low = fit.ci_low;
  s.order_ci_high = fit.ci_high;
  s.order_r2 = fit.r2;
  std::vector<std::string> notes;
  if (!s.observed_order.has_value()) {
    int above = 0;
    for (Regime r : fit.regimes) above += r == Regime::kAsymptotic || r == Regime::kPreAsymptotic;
    notes.push_back(absl::StrFormat(
        "no observed order: %d stable row(s) above the round-off floor (need 2 with distinct h)",
        above));
  }
  if (!fit.note.empty()) notes.push_back(fit.note);
  if (blown_rows > 0) {
    notes.push_back(absl::StrFormat(
        "%d row(s) blew up and stopped early (the state left %g times the solution's scale or "
        "was not finite)",
        blown_rows, kBlowUpFactor));
  }
  if (newton_failures > 0) {
    notes.push_back(absl::StrCat("Newton did not converge on ", newton_failures, " step(s)"));
  }
  const double half_periods = duration / kPi;
  if (integrator == Integrator::kSymplecticEuler &&
      (config.problem == StudyProblem::kCircle || config.problem == StudyProblem::kOscillator) &&
      std::abs(half_periods - std::round(half_periods)) < 1e-9 * std::max(1.0, half_periods)) {
    notes.push_back(
        "the duration is a multiple of pi, where symplectic Euler's O(h) error (a tilt of its "
        "invariant ellipse) cancels on this linear problem: expect observed order 2; use a "
        "fractional lap count (e.g. 1.25) to see order 1");
  }
  for (size_t i = 0; i < notes.size(); ++i) {
    if (i > 0) s.note += "; ";
    s.note += notes[i];
  }
  return s;
}

}  // namespace

absl::string_view StudyReferenceName(StudyReference reference) {
  switch (reference) {
    case StudyReference::kDefault:
      return "default";
    case StudyReference::kExact:
      return "exact";
    case StudyReference::kFineRk4:
      return "fine-rk4";
    case StudyReference::kSelf:
      return "self";
  }
  return "unknown";
}

absl::string_view StudyProblemName(StudyProblem problem) {
  switch (problem) {
    case StudyProblem::kCircle:
      return "circle";
    case StudyProblem::kOscillator:
      return "oscillator";
    case StudyProblem::kDecay:
      return "decay";
    case StudyProblem::kField:
      return "field";
  }
  return "unknown";
}

absl::StatusOr<StudyProblem> ParseStudyProblem(absl::string_view name) {
  for (StudyProblem p : {StudyProblem::kCircle, StudyProblem::kOscillator, StudyProblem::kDecay,
                         StudyProblem::kField}) {
    if (StudyProblemName(p) == name) return p;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown study problem \"", name, "\"; expected one of circle, oscillator, decay, field"));
}

absl::StatusOr<std::vector<int>> GeometricSteps(int64_t min, int64_t max, int64_t count) {
  if (min < 1 || min > kMaxStepsPerRow) {
    return absl::InvalidArgumentError(
        absl::StrCat("steps_min = ", min, " is outside [1, ", kMaxStepsPerRow, "]"));
  }
  if (max <= min || max > kMaxStepsPerRow) {
    return absl::InvalidArgumentError(absl::StrCat("steps_max = ", max, " is outside (steps_min = ",
                                                   min, ", ", kMaxStepsPerRow, "]"));
  }
  if (count < 2 || count > kMaxStepEntries) {
    return absl::InvalidArgumentError(
        absl::StrCat("steps_count = ", count, " is outside [2, ", kMaxStepEntries, "]"));
  }
  std::vector<int> steps;
  const double ratio = static_cast<double>(max) / static_cast<double>(min);
  for (int64_t k = 0; k < count; ++k) {
    const double n = k == count - 1 ? static_cast<double>(max)
                                    : std::round(static_cast<double>(min) *
                                                 std::pow(ratio, static_cast<double>(k) /
                                                                     static_cast<double>(count - 1)));
    steps.push_back(static_cast<int>(n));
    if (k > 0 && steps[k] == steps[k - 1]) {
      return absl::InvalidArgumentError(absl::StrCat(
          "steps_count = ", count, " counts from ", min, " to ", max,
          " would repeat ", steps[k], " after rounding; use fewer counts or a wider range"));
    }
  }
  return steps;
}

std::optional<double> ObservedOrder(const std::vector<double>& h, const std::vector<double>& err) {
  if (h.size() != err.size()) return std::nullopt;
  std::vector<double> x, y;
  for (size_t i = 0; i < h.size(); ++i) {
    if (!(h[i] > 0) || !(err[i] > 0) || !std::isfinite(h[i]) || !std::isfinite(err[i])) {
      return std::nullopt;
    }
    x.push_back(std::log(h[i]));
    y.push_back(std::log(err[i]));
  }
  const std::optional<LineFit> fit = FitLine(x, y);
  if (!fit.has_value()) return std::nullopt;
  return fit->slope;
}

absl::StatusOr<StudyResult> RunConvergenceStudy(const StudyConfig& config,
                                                const std::function<bool()>& should_cancel) {
  EDDY_RETURN_IF_ERROR(Validate(config));
  const std::vector<Integrator> integrators = Selected(config);
  const double duration = Duration(config);

  // Budget, before any work.
  int64_t applicable = 0;
  for (Integrator i : integrators) applicable += AppliesTo(i, config.problem) ? 1 : 0;
  const StudyReference used = UsedReference(config);
  const bool self = used == StudyReference::kSelf;
  int64_t per_integrator = 0;
  int64_t finest = 0;
  for (int n : config.steps) {
    // Each row runs forward, back (reversibility), once more for its
    // timing (the repeats within 0.1 ms are bounded by time) and twice for its
    // volume; self: and its 2N-step twin.
    per_integrator += (kPassesPerRow + (self ? 2 : 0) + (config.record_paths ? 1 : 0)) *
                      RowSteps(config, n);
    finest = std::max<int64_t>(finest, n);
  }
  const int64_t refinement = self ? 1 : kReferenceRefinement;
  const int64_t reference_steps = config.problem == StudyProblem::kField ? refinement * finest : 0;
  const int64_t total = applicable * per_integrator + reference_steps;
  if (config.record_paths) {
    int64_t states = 0;
    for (int n : config.steps) states += applicable * (RowSteps(config, n) + 1);
    if (states > kMaxPathStates) {
      return absl::InvalidArgumentError(absl::StrCat(
          "record_paths: the rows' paths would hold ", states, " states (", applicable,
          " integrator(s), every step of every row, the start included); at most ",
          kMaxPathStates, ": fewer or smaller step counts"));
    }
  }
  if (total > config.max_total_steps) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "the study needs ", total, " steps (", applicable, " integrator(s) x ", per_integrator,
        self ? ": each row forward, back, timed, twice for its volume, and its twin at half the "
               "step"
             : ": each row forward, back, timed and twice for its volume",
        reference_steps > 0 ? absl::StrCat(" + reference ", reference_steps) : "",
        "), more than max_total_steps = ", config.max_total_steps));
  }

  StudyResult result;
  result.problem = config.problem;
  result.reference = used;
  result.duration = duration;
  result.reference_steps = reference_steps;

  FieldReference reference;
  double scale = 1;  // the closed-form problems' solutions have |y| <= 1
  if (config.problem == StudyProblem::kField) {
    const State<3> x0{{config.field_start[0], config.field_start[1], config.field_start[2]}};
    if (Cancelled(should_cancel)) return absl::CancelledError("convergence study cancelled");
    EDDY_RETURN_IF_ERROR(ComputeFieldReference(config.field_velocity, x0, duration, finest,
                                               refinement, should_cancel, &reference));
    // Positions round relative to their size.
    scale = std::max(1.0, Norm(x0) + reference.blow_up_radius / kBlowUpFactor);
  }

  for (Integrator integrator : integrators) {
    if (!AppliesTo(integrator, config.problem)) {
      IntegratorSummary skipped;
      skipped.integrator = integrator;
      skipped.skipped = true;
      skipped.note = absl::StrCat("skipped: ", IntegratorName(integrator),
                                  " needs a second-order system x'' = a; the ",
                                  StudyProblemName(config.problem), " problem is first-order");
      result.summaries.push_back(std::move(skipped));
      continue;
    }
    std::vector<StudyRow> rows;
    for (int n : config.steps) {
      if (Cancelled(should_cancel)) return absl::CancelledError("convergence study cancelled");
      StudyRow row;
      if (!RunOne(config, integrator, RowSteps(config, n), duration, reference, finest,
                  should_cancel, &row)) {
        return absl::CancelledError("convergence study cancelled");
      }
      rows.push_back(std::move(row));
    }
    result.summaries.push_back(Summarize(config, duration, integrator, scale, &rows));
    for (StudyRow& row : rows) result.rows.push_back(std::move(row));
  }
  return result;
}

}  // namespace eddy
