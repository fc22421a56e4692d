// Convergence studies: run integrators over a list of step counts on a
// problem with a known answer (or a fine reference) and report errors,
// invariant drift, the one-step area factor, cost and stability, plus the
// observed order per integrator. Pure computation: no I/O, no threads.
//
// Example:
//   StudyConfig config;
//   config.problem = StudyProblem::kOscillator;
//   config.integrators = {Integrator::kForwardEuler, Integrator::kLeapfrog};
//   config.steps = {256, 512, 1024, 2048};
//   absl::StatusOr<StudyResult> result = RunConvergenceStudy(config);
//   // result->summaries[1].observed_order ≈ 2
//
// Problems (all with ω = 1, so one lap / period is 2π):
//   kCircle      (x, y)' = (−y, x) from (1, 0) (r0 = 1); exact (cos t, sin t).
//                Second-order-only integrators (symplectic Euler, leapfrog)
//                run it as the oscillator q'' = −q with q = x, v = q' = −y,
//                i.e. (q, v) = (1, 0) at t = 0, and map back (x, y) = (q, −v).
//   kOscillator  x'' = −x, x(0) = 1, v(0) = 0; exact (cos t, −sin t). The
//                first-order integrators step (x, v)' = (v, −x). Error is the
//                phase-space norm |(x, v) − exact|.
//   kDecay       y' = −λ y, y(0) = 1; exact e^{−λ t}. Stiff when h λ > 2.
//   kField       x' = u(t, x) with a caller-supplied 3D velocity field,
//                against an RK4 reference with 16× the finest step count.
//
// Blow-up: a row stops at the first step whose state is not finite or lies
// outside a ball kBlowUpFactor times larger than the one the exact solution
// stays in: |y_k| > kBlowUpFactor for kCircle, kOscillator and kDecay
// (their exact solutions satisfy |y(t)| <= |y_0| = 1), and
// |x_k − x_0| > kBlowUpFactor · max_j |x_ref(t_j) − x_0| for kField. The row
// is then unstable, records the step in blow_up_step, and reports its
// errors and drift at its last finite state (the blow-up step, or the step
// before it when that state is not finite). So every number in a result is
// finite: an exploding method shows as a large error with a blow-up step,
// never as inf or NaN.
//
// Symplectic Euler and leapfrog apply to kCircle and kOscillator only.
// For kDecay and kField they are skipped with a note when `integrators` is
// empty ("all applicable"), and rejected with FAILED_PRECONDITION when
// requested explicitly.
//
// Note (a real effect, not a bug): on these linear problems symplectic
// Euler's O(h) error is a tilt of its invariant ellipse, which cancels at
// times that are multiples of π, so after whole laps its final error is
// O(h²). Use a fractional lap count (e.g. laps = 1.25) to observe order 1;
// the summary's note says when this applies.

#ifndef EDDY_SERVER_ANALYSIS_STUDY_H_
#define EDDY_SERVER_ANALYSIS_STUDY_H_

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/analysis/order_fit.h"
#include "server/integrate/integrators.h"

namespace eddy {

enum class StudyProblem { kCircle, kOscillator, kDecay, kField };

// What a row's error is measured against.
//   kDefault  the problem's own: kExact for kCircle, kOscillator, kDecay;
//             kFineRk4 for kField.
//   kExact    the closed-form solution (not for kField).
//   kFineRk4  RK4 with 16x the finest step count (kField only).
//   kSelf     self-convergence: the same integrator at half the step. Row
//             N's error is |y_N(h) − y_2N(h/2)| at the common times (every
//             step of the row), which falls like h^p with the method's own
//             p, so the observed order needs no reference solution. Each
//             row also runs its 2N-step twin (3x the steps in all).
enum class StudyReference { kDefault, kExact, kFineRk4, kSelf };

// "default", "exact", "fine-rk4", "self".
absl::string_view StudyReferenceName(StudyReference reference);

// "circle", "oscillator", "decay", "field"; "unknown" outside the enum.
absl::string_view StudyProblemName(StudyProblem problem);
// Inverse of StudyProblemName; INVALID_ARGUMENT for unknown names.
absl::StatusOr<StudyProblem> ParseStudyProblem(absl::string_view name);

// Velocity of the field problem at time t (seconds) and position x (world
// units): writes v[0..2] and, when jac is non-null, the Jacobian row-major,
// jac[i][j] = ∂v_i/∂x_j. Backward Euler needs the Jacobian; the other
// integrators pass jac = nullptr. Called from the study's thread only.
// REQUIRES: finite outputs for finite t and x (every eddy field; a study
// whose reference path is not finite is INVALID_ARGUMENT).
using FieldVelocityFn =
    std::function<void(double t, const double x[3], double v[3], double jac[3][3])>;

// StudyConfig: what to run. RunConvergenceStudy validates every field.
struct StudyConfig {
  StudyProblem problem = StudyProblem::kCircle;
  // Integrators to run, distinct; empty = all applicable to the problem.
  std::vector<Integrator> integrators;
  // Step counts: per lap for kCircle, per `duration` otherwise. Each in
  // [1, 10^7]; 1 to 64 entries. The observed order needs >= 2 distinct.
  std::vector<int> steps = {16, 32, 64, 128, 256};
  // kCircle: number of laps (period 2π), in (0, 10^4]; a row takes
  // max(1, round(steps * laps)) steps. kOscillator: default duration 2π·laps.
  double laps = 1;
  // Total simulated time for kOscillator, kDecay, kField; 0 = the problem
  // default (oscillator 2π·laps, decay 1, field 1). 0 or in (0, 10^6].
  // Ignored for kCircle.
  double duration = 0;
  // λ for kDecay, in (0, 10^6] (1/seconds).
  double decay_rate = 50;
  // Backward Euler's Newton iteration: tolerance in (0, 1),
  // max_iterations in [1, 1000].
  NewtonOptions newton;
  // Cap on the steps taken over all integrators and rows, including the
  // kField reference; in [1, 10^12]. Each row counts 5 times its steps
  // (forward, back for return_error, the timing run for ns_per_step, 2 for
  // volume_error; 7 with kSelf: its 2N-step twin). Exceeding it is RESOURCE_EXHAUSTED, before
  // any work.
  int64_t max_total_steps = 50'000'000;
  // What errors are measured against (see StudyReference). kExact with
  // kField, or kFineRk4 with another problem, is INVALID_ARGUMENT.
  StudyReference reference = StudyReference::kDefault;
  // kField only: the velocity field (required) and the start position
  // (finite, each |x_i| <= 10^6). A 2D field is studied as the 3D field
  // (u, v, 0) whose Jacobian's third row and column are 0 (field_study.h):
  // z stays at its start, and every error, determinant and return distance
  // is the 2D one.
  FieldVelocityFn field_velocity;
  std::array<double, 3> field_start = {0, 0, 0};
  // Whether the field is divergence-free, so that its exact flow keeps
  // volume and volume_error means something (false: rows leave it unset).
  bool field_divergence_free = true;
  // Also keep every row's path (StudyRow::path): one more run of its steps
  // (counted against max_total_steps). At most kMaxPathStates states over
  // all rows, else INVALID_ARGUMENT before any work.
  bool record_paths = false;
};

// The most states record_paths returns in one study (with the field's 3
// coordinates, 2.4 MB of doubles).
inline constexpr int64_t kMaxPathStates = 100'000;

// One (integrator, step count) run. Every number is finite (see Blow-up
// in the overview).
struct StudyRow {
  Integrator integrator = Integrator::kForwardEuler;
  // The row's step count N, which sets h = duration / N. kCircle: the
  // total over all laps, max(1, round(steps per lap × laps)); the other
  // problems: the requested count. A row that blew up took blow_up_step
  // of them.
  int64_t steps = 0;
  double h = 0;  // step size (seconds)
  // Real evaluations of f (or a) during the run, Newton's included; the
  // finite differences for area_factor are not counted.
  int64_t force_evaluations = 0;
  int64_t jacobian_evaluations = 0;  // backward Euler's Newton Jacobians
  // |y_N − y(T)| (Euclidean, absolute; kOscillator in phase space (x, v)).
  // kField: against the reference; kSelf: against the 2N-step run at T. A
  // row that blew up: at its last finite state on the reference grid (every
  // state for the closed-form problems and kSelf).
  double final_error = 0;
  // max over steps k of |y_k − y(t_k)|. kField: over the steps whose time
  // falls on the stored reference grid (all steps when the finest step count
  // is a multiple of this row's, as with powers of two; always the end).
  double max_error = 0;
  // Relative invariant drift at the end (or at the last finite state),
  // signed: radius (|x_N| − r0)/r0 for kCircle, energy (E_N − E_0)/E_0 with
  // E = (x² + v²)/2 for kOscillator. None for kDecay and kField (no
  // invariant).
  std::optional<double> drift;
  // max over steps of |relative drift|; none where drift is none.
  std::optional<double> max_drift;
  // max |relative drift| within each lap (period 2π) in order, for the laps
  // the row reached; step k belongs to the lap containing the middle of
  // [t_{k−1}, t_k]. Empty for kDecay and kField.
  std::vector<double> lap_max_drift;
  // det of the Jacobian of the one-step map at the initial state (phase
  // space volume factor): 1 for symplectic maps, 1 + h² for forward Euler on
  // the oscillator, the amplification factor for kDecay. Central finite
  // differences of the step map: δ = 1 for the linear problems (exact up to
  // rounding), δ = ε^{1/3}·(1 + |x0|) for kField.
  double area_factor = 0;
  double wall_seconds = 0;  // wall time of the run (absl::Now), error measures included
  // Work: nanoseconds per step of the stepping alone (no error measure),
  // the fastest of repeated runs of the row's steps (as many as fit in
  // 0.1 ms, at least one, at most 1000), for work-precision curves.
  double ns_per_step = 0;
  // Pearson correlation of the invariant's drift (oscillator: energy;
  // circle: radius) with time over the row's steps (Principia's test):
  // near 0 for a symplectic method, whose error oscillates, near +1 or −1
  // for one that gains or loses energy steadily. None for kDecay and
  // kField, and when the drift does not vary (fewer than 3 steps).
  std::optional<double> energy_time_correlation;
  // Reversibility: N steps forward, then N back with step −h (symplectic
  // Euler: its adjoint, drift then kick, the pair that inverts it); the
  // distance to the start. Rounding for leapfrog and symplectic Euler,
  // O(h^p)·T for the non-symmetric methods. None for a row that blew up.
  std::optional<double> return_error;
  // Volume: |det(D Φ_h^N) − 1| for the row's N-step map Φ_h^N, which the
  // exact flow keeps at 1 (a divergence-free field, a Hamiltonian system).
  // Circle and oscillator (linear): the map applied to the basis vectors;
  // kField: the variational equation Y' = J(x) Y (exact Jacobian) stepped
  // with the row's method beside the path, so Y_N is the discrete map's
  // own derivative. None for kDecay (its flow contracts: det = e^{−λT}),
  // for a row that blew up, and for a field that is not divergence-free
  // (config.field_divergence_free is false).
  std::optional<double> volume_error;
  // The row blew up (blow_up_step is set) or Newton failed on some step.
  bool unstable = false;
  // The first step (1-based) whose state was not finite or left the
  // blow-up ball; the row stopped there. None if it ran all its steps.
  std::optional<int64_t> blow_up_step;
  int64_t newton_failures = 0;  // steps where Newton did not converge
  // Where the row stands in its integrator's sweep (order_fit.h): only
  // kAsymptotic rows enter the observed order. kNone: unstable.
  Regime regime = Regime::kNone;
  // With StudyConfig::record_paths: the states y_0 (the start), y_1, ...
  // flattened, in the problem's coordinates: kCircle (x, y) (also for the
  // second-order integrators, which run (q, v) = (x, −y)), kOscillator
  // (x, v), kDecay (y), kField (x, y, z). A row that blew up ends at its
  // last finite state (inside the blow-up ball, or the first outside it).
  std::vector<double> path;
};

// Per-integrator outcome.
struct IntegratorSummary {
  Integrator integrator = Integrator::kForwardEuler;
  bool skipped = false;  // not applicable to the problem (see note)
  // Least-squares slope of log(final_error) on log(h) over the rows used:
  // the stable rows in the asymptotic regime (order_fit.h). None with fewer
  // than 2 such rows (distinct h), and for a skipped integrator.
  std::optional<double> observed_order;
  // The slope's 95% confidence interval (none with 2 rows) and the fit's r².
  std::optional<double> order_ci_low, order_ci_high, order_r2;
  int rows_used = 0;
  std::optional<double> largest_unstable_h;  // none if no row was unstable
  std::string note;                          // empty, or why something is skipped/unusual
};

struct StudyResult {
  StudyProblem problem = StudyProblem::kCircle;
  StudyReference reference = StudyReference::kExact;  // the one used (never kDefault)
  double duration = 0;          // simulated time of every row (seconds)
  // kFineRk4: the RK4 reference's steps; kSelf on kField: the RK4 steps
  // that size the blow-up ball (one per finest step); else 0.
  int64_t reference_steps = 0;
  // Grouped by integrator (in summaries' order), each in config.steps order.
  std::vector<StudyRow> rows;
  // One per integrator considered, in the order requested (or enum order).
  std::vector<IntegratorSummary> summaries;
};

// The blow-up ball's radius relative to the ball the exact (or reference)
// solution stays in (see Blow-up above). Forward Euler's spiral on the
// circle, radius (1 + h²)^(N/2), crosses it when N h² > 2 ln 10: within 3
// laps at 16 steps per lap, not within 10 laps at 128. A row stops there,
// far below overflow: on the closed-form problems one step of any method
// from inside the ball stays finite (below 1e48) for every accepted h and
// λ, so their reported numbers are always those of a finite state.
inline constexpr double kBlowUpFactor = 10;

// ObservedOrder: least-squares slope of log(err) on log(h). None if the
// sizes differ, fewer than 2 points, any value non-positive or non-finite,
// or all h equal.
std::optional<double> ObservedOrder(const std::vector<double>& h, const std::vector<double>& err);

// The step counts of a geometric sweep: `count` in [2, 64] counts from
// `min` to `max` (1 <= min < max <= 10^7), both included, the k-th
// round(min · (max/min)^(k/(count−1))). INVALID_ARGUMENT naming steps_min,
// steps_max or steps_count, or when rounding would repeat a count.
absl::StatusOr<std::vector<int>> GeometricSteps(int64_t min, int64_t max, int64_t count);

// RunConvergenceStudy validates `config` (INVALID_ARGUMENT naming the field,
// its value and the allowed range; FAILED_PRECONDITION for an explicitly
// requested integrator that does not apply; RESOURCE_EXHAUSTED when the
// total steps would exceed max_total_steps), then runs every row.
// INVALID_ARGUMENT ("field: ...") if the kField reference path is not
// finite.
// `should_cancel` (may be null) is polled between rows and every 65536
// steps; when it returns true the study stops with CANCELLED.
// Reentrant; calls config.field_velocity and should_cancel on the calling
// thread only. kField keeps the reference at max(steps) + 1 times (24 bytes
// each); its 16 * max(steps) steps count towards max_total_steps.
absl::StatusOr<StudyResult> RunConvergenceStudy(
    const StudyConfig& config, const std::function<bool()>& should_cancel = nullptr);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_STUDY_H_
