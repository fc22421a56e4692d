// eddy converge: an integrator convergence study, as a table and
// optionally a log-log plot (SVG or PNG). Reads as flags -> request -> call
// -> plot and tables.

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/cli/commands.h"
#include "client/cli/field_flags.h"
#include "client/cli/output.h"
#include "client/cli/parse.h"
#include "client/render/plot.h"
#include "eddy/v1/studies.grpc.pb.h"

namespace eddy::cli {
namespace {

std::string PlotTitle(const v1::RunConvergenceResponse& r, const v1::RunConvergenceRequest& q) {
  switch (r.problem()) {
    case v1::STUDY_PROBLEM_CIRCLE:
      return absl::StrFormat("circle orbit, %g lap%s", q.has_laps() ? q.laps() : 1.0,
                             q.has_laps() && q.laps() != 1 ? "s" : "");
    case v1::STUDY_PROBLEM_OSCILLATOR:
      return absl::StrFormat("harmonic oscillator, T = %.3g s", r.duration());
    case v1::STUDY_PROBLEM_DECAY:
      return absl::StrFormat("stiff decay, lambda = %g /s, T = %.3g s",
                             q.has_decay_rate() ? q.decay_rate() : 50.0, r.duration());
    case v1::STUDY_PROBLEM_FIELD:
      return absl::StrFormat("particle in %s, T = %.3g s", DescribeField(r.field_spec()),
                             r.duration());
    default:
      return ProblemName(r.problem());
  }
}

struct ConvergeFlags {
  std::string problem = "circle";
  std::string integrators;
  std::string steps;
  int32_t steps_min = 0, steps_max = 0, steps_count = 0;
  double laps = 1, duration = 1, decay_rate = 50;
  FieldFlags field;
  std::string session;
  double field_time = 0;
  std::string start = "0,0,0";
  double newton_tolerance = 1e-10;
  int32_t newton_max_iterations = 20;
  std::string reference;
  std::string plot_path;
  std::string plot_work_path;
  std::string work_axis = "seconds";
  std::string plot_paths_path;
  int32_t panel_size = 440;
};

void AddConvergeFlags(FlagSet& flags, ConvergeFlags* f) {
  flags.AddString("problem", &f->problem, "circle, oscillator, decay or field", "PROBLEM");
  flags.AddString("integrators", &f->integrators,
                  "comma-separated: euler, backward-euler, midpoint, rk4, symplectic-euler, "
                  "leapfrog, implicit-midpoint",
                  "A,B,...", "all that apply to the problem");
  flags.AddString("steps", &f->steps, "steps per lap/duration, comma-separated", "N,N,...",
                  "16,32,64,128,256");
  flags.AddInt("steps-min", &f->steps_min,
               "a geometric sweep instead of --steps: --steps-count counts from --steps-min to "
               "--steps-max, ends included (e.g. 16, 16384, 11)",
               "N");
  flags.AddInt("steps-max", &f->steps_max, "the sweep's largest count", "N");
  flags.AddInt("steps-count", &f->steps_count, "the sweep's number of counts", "N");
  flags.AddDouble("laps", &f->laps, "circle, oscillator: laps of 2 pi", "LAPS");
  flags.AddDouble("duration", &f->duration, "oscillator, decay, field: simulated seconds",
                  "SECONDS", "problem default");
  flags.AddDouble("decay-rate", &f->decay_rate, "decay: lambda", "PER_SECOND");
  AddFieldFlags(flags, &f->field);
  flags.AddString("session", &f->session,
                  "field problem: study this live session's field as it is now (a copy; the "
                  "session is not touched), from its current time",
                  "ID");
  flags.AddDouble("field-time", &f->field_time,
                  "field problem: the field's time at the start (time-dependent fields)", "SECONDS",
                  "0, or the session's time");
  flags.AddString("start", &f->start,
                  "field problem: start position (2D: z must be 0)", "X,Y,Z",
                  "the origin, or the centre of the session's domain box");
  flags.AddDouble("newton-tolerance", &f->newton_tolerance,
                  "backward-euler and implicit-midpoint Newton tolerance", "TOL", "server default");
  flags.AddInt("newton-max-iterations", &f->newton_max_iterations,
               "backward-euler and implicit-midpoint Newton iteration cap", "N", "server default");
  flags.AddString("reference", &f->reference,
                  "what errors are measured against: exact (circle, oscillator, decay), fine-rk4 "
                  "(field) or self (each row against the same integrator at half its step: "
                  "self-convergence, no reference solution needed)",
                  "REF", "the problem's own");
  flags.AddString("plot", &f->plot_path, "also draw FILE.svg or FILE.png", "FILE");
  flags.AddString("plot-work", &f->plot_work_path,
                  "also draw the work-precision curves (final error against --work-axis, "
                  "log-log, one line per integrator) to FILE.svg or FILE.png",
                  "FILE");
  flags.AddString("plot-paths", &f->plot_paths_path,
                  "also record each row's states and draw them to FILE.svg or FILE.png, one "
                  "panel per row titled with its integrator and steps and annotated with its "
                  "one-step area factor: the phase plane (circle "
                  "x-y and oscillator x-v, the exact orbit dashed), the field's x-y projection, "
                  "decay's y against t",
                  "FILE");
  flags.AddInt("panel-size", &f->panel_size, "--plot-paths: pixels per square panel, [160, 2000]",
               "PX");
  flags.AddString("work-axis", &f->work_axis,
                  "the work of --plot-work: seconds (steps x the row's ns/step) or evaluations "
                  "(of f)",
                  "AXIS");
}

// --integrators and --steps into the request.
absl::Status AddIntegratorsAndSteps(const FlagSet& flags, const ConvergeFlags& f,
                                    v1::RunConvergenceRequest* request) {
  for (absl::string_view name : absl::StrSplit(f.integrators, ',', absl::SkipEmpty())) {
    absl::StatusOr<v1::Integrator> i = ParseIntegrator("integrators", std::string(name));
    if (!i.ok()) return i.status();
    request->add_integrators(*i);
  }
  // The sweep's rules (all three, not with --steps, no repeats) are the
  // server's: it names the request fields.
  if (flags.IsSet("steps-min")) request->set_steps_min(f.steps_min);
  if (flags.IsSet("steps-max")) request->set_steps_max(f.steps_max);
  if (flags.IsSet("steps-count")) request->set_steps_count(f.steps_count);
  if (!flags.IsSet("steps")) return absl::OkStatus();
  absl::StatusOr<std::vector<int64_t>> steps = ParseIntegers("steps", f.steps);
  if (!steps.ok()) return steps.status();
  for (int64_t n : *steps) {
    if (n < 1 || n > 10'000'000) {
      return absl::InvalidArgumentError(absl::StrCat("--steps: ", n, " is outside [1, 1e7]"));
    }
    request->add_steps(static_cast<int32_t>(n));
  }
  return absl::OkStatus();
}

// Every flag given into the request; unset ones stay unset (server defaults).
absl::Status BuildConvergenceRequest(const FlagSet& flags, const ConvergeFlags& f,
                                     v1::RunConvergenceRequest* request) {
  for (const auto& [flag, path] : {std::pair<const char*, const std::string&>{"plot", f.plot_path},
                                    {"plot-work", f.plot_work_path},
                                    {"plot-paths", f.plot_paths_path}}) {
    const std::string ext = Extension(path);
    if (!path.empty() && ext != "svg" && ext != "png") {
      return absl::InvalidArgumentError(
          absl::StrCat("--", flag, ": '", path, "' must end in .svg or .png"));
    }
  }
  if (f.panel_size < 160 || f.panel_size > 2000) {
    return absl::InvalidArgumentError(
        absl::StrCat("--panel-size must be in [160, 2000], got ", f.panel_size));
  }
  if (f.work_axis != "seconds" && f.work_axis != "evaluations") {
    return absl::InvalidArgumentError(absl::StrCat(
        "--work-axis: '", f.work_axis, "' is not seconds or evaluations"));
  }
  absl::StatusOr<v1::StudyProblem> problem = ParseProblem("problem", f.problem);
  if (!problem.ok()) return problem.status();
  request->set_problem(*problem);
  if (absl::Status s = AddIntegratorsAndSteps(flags, f, request); !s.ok()) return s;
  if (flags.IsSet("laps")) request->set_laps(f.laps);
  if (flags.IsSet("duration")) request->set_duration(f.duration);
  if (flags.IsSet("decay-rate")) request->set_decay_rate(f.decay_rate);
  const bool field = *problem == v1::STUDY_PROBLEM_FIELD;
  for (const auto& [set, what] :
       {std::pair<bool, const char*>{AnyFieldFlagSet(flags),
                                     "the field flags (--field, --octaves, ...) apply"},
        {flags.IsSet("session"), "--session applies"},
        {flags.IsSet("field-time"), "--field-time applies"},
        {flags.IsSet("start"), "--start applies"}}) {
    if (set && !field) return absl::InvalidArgumentError(absl::StrCat(what, " to --problem field only"));
  }
  if (flags.IsSet("session")) {
    if (AnyFieldFlagSet(flags)) {
      return absl::InvalidArgumentError(
          "--session studies the session's own field; drop the field flags");
    }
    request->set_session_id(f.session);
  } else if (AnyFieldFlagSet(flags)) {
    if (absl::Status s = BuildField(flags, f.field, request->mutable_field_spec()); !s.ok()) {
      return s;
    }
  }
  if (flags.IsSet("field-time")) request->set_field_time(f.field_time);
  if (flags.IsSet("start")) {
    absl::StatusOr<v1::Vec3> start = ParseVec3("start", f.start);
    if (!start.ok()) return start.status();
    *request->mutable_field_start() = *start;
  }
  if (flags.IsSet("reference")) {
    static constexpr std::pair<const char*, v1::StudyReference> kReferences[] = {
        {"exact", v1::REFERENCE_EXACT},
        {"fine-rk4", v1::REFERENCE_FINE_RK4},
        {"self", v1::REFERENCE_SELF}};
    bool known = false;
    for (const auto& [name, value] : kReferences) {
      if (f.reference == name) {
        request->set_reference(value);
        known = true;
      }
    }
    if (!known) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--reference: unknown reference \"", f.reference, "\"; expected exact, fine-rk4 or self"));
    }
  }
  if (!f.plot_paths_path.empty()) request->set_record_paths(true);
  if (flags.IsSet("newton-tolerance")) request->set_newton_tolerance(f.newton_tolerance);
  if (flags.IsSet("newton-max-iterations")) {
    request->set_newton_max_iterations(f.newton_max_iterations);
  }
  return absl::OkStatus();
}

// log10 final error against log10 h, one curve per integrator that ran,
// named with its observed order; rows the fit left out (pre-asymptotic,
// round-off, unstable) are open rings.
render::Plot ConvergencePlot(const v1::RunConvergenceRequest& request,
                                   const v1::RunConvergenceResponse& response) {
  render::Plot plot;
  plot.title = PlotTitle(response, request);
  plot.x_label = "log10 h (s)";
  plot.y_label = response.reference() == v1::REFERENCE_SELF ? "log10 |y(h) - y(h/2)| at T"
                                                            : "log10 final error";
  for (const v1::IntegratorSummary& summary : response.summaries()) {
    if (summary.skipped()) continue;
    render::PlotSeries series;
    series.name = IntegratorName(summary.integrator());
    if (summary.has_observed_order()) {
      series.name += absl::StrFormat(" (%.2f)", summary.observed_order());
    }
    for (const v1::StudyRow& row : response.rows()) {
      if (row.integrator() != summary.integrator()) continue;
      series.x.push_back(row.h());
      series.y.push_back(row.final_error());
      series.hollow.push_back(row.regime() != v1::REGIME_ASYMPTOTIC);
    }
    plot.series.push_back(std::move(series));
  }
  return plot;
}

// "pre-asymptotic", "asymptotic", "round-off", "-" (unclassified).
std::string RegimeLabel(v1::Regime regime) {
  switch (regime) {
    case v1::REGIME_PRE_ASYMPTOTIC:
      return "pre-asymptotic";
    case v1::REGIME_ASYMPTOTIC:
      return "asymptotic";
    case v1::REGIME_ROUNDOFF:
      return "round-off";
    default:
      return "-";
  }
}

// Work-precision (DiffEqDevTools' WorkPrecisionSet): final error against
// the row's work, log-log, one curve per integrator; the rows left out of
// the order fit as open rings.
render::Plot WorkPrecisionPlot(const v1::RunConvergenceRequest& request,
                                     const v1::RunConvergenceResponse& response, bool seconds) {
  render::Plot plot = ConvergencePlot(request, response);
  plot.title = "work-precision: " + plot.title;
  plot.x_label = seconds ? "log10 time (s): steps x ns/step" : "log10 evaluations of f";
  plot.reference_slopes.clear();  // error falls as work^-p: no common anchor
  size_t s = 0;
  for (const v1::IntegratorSummary& summary : response.summaries()) {
    if (summary.skipped()) continue;
    size_t k = 0;
    for (const v1::StudyRow& row : response.rows()) {
      if (row.integrator() != summary.integrator()) continue;
      plot.series[s].x[k++] = seconds ? 1e-9 * row.ns_per_step() * static_cast<double>(row.steps())
                                      : static_cast<double>(row.force_evaluations());
    }
    ++s;
  }
  return plot;
}

// Numbers per state in StudyRow.path: circle (x, y), oscillator (x, v),
// decay (y), field (x, y, z).
int StateSize(v1::StudyProblem problem) {
  switch (problem) {
    case v1::STUDY_PROBLEM_DECAY:
      return 1;
    case v1::STUDY_PROBLEM_FIELD:
      return 3;
    default:
      return 2;
  }
}

// "16 steps/lap" (circle, oscillator: the laps are in the grid's title) or
// "64 steps" (the others).
std::string StepsText(const v1::RunConvergenceRequest& request, const v1::StudyRow& row) {
  const v1::StudyProblem p = request.problem();
  if (p != v1::STUDY_PROBLEM_CIRCLE && p != v1::STUDY_PROBLEM_OSCILLATOR) {
    return absl::StrCat(row.steps(), " steps");
  }
  const double laps = request.has_laps() ? request.laps() : 1.0;
  return absl::StrFormat("%.0f steps/lap", static_cast<double>(row.steps()) / laps);
}

// Each row's recorded states, one panel per row titled with its integrator
// and steps and annotated with its one-step area factor: the phase plane on
// equal axes (circle x-y, oscillator x-v, with the exact unit-circle orbit
// dashed), the field's x-y projection, or decay's y against t.
render::PlotGrid PathsPlot(const v1::RunConvergenceRequest& request,
                           const v1::RunConvergenceResponse& response, int panel_size) {
  const v1::StudyProblem problem = response.problem();
  const int d = StateSize(problem);
  const bool orbit = problem == v1::STUDY_PROBLEM_CIRCLE || problem == v1::STUDY_PROBLEM_OSCILLATOR;
  render::PlotGrid grid;
  grid.title = PlotTitle(response, request);
  grid.panel_width = grid.panel_height = panel_size;
  grid.columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(response.rows_size()))));
  for (const v1::StudyRow& row : response.rows()) {
    render::Plot panel;
    panel.axes = render::PlotAxes::kLinear;
    panel.legend = false;
    panel.equal_aspect = problem != v1::STUDY_PROBLEM_DECAY;
    panel.title = absl::StrCat(IntegratorName(row.integrator()), ", ", StepsText(request, row));
    panel.subtitle = absl::StrFormat("area factor %.4f%s", row.area_factor(),
                                     row.unstable() ? ", unstable" : "");
    panel.x_label = problem == v1::STUDY_PROBLEM_DECAY ? "t (s)" : "x";
    panel.y_label = problem == v1::STUDY_PROBLEM_OSCILLATOR ? "v" : "y";
    if (orbit) {
      render::PlotSeries exact{"exact orbit", {}, {}, {}};
      exact.dashed = true;
      for (int k = 0; k <= 128; ++k) {
        exact.x.push_back(std::cos(2 * M_PI * k / 128));
        exact.y.push_back(std::sin(2 * M_PI * k / 128));
      }
      panel.series.push_back(std::move(exact));
    }
    render::PlotSeries path{IntegratorName(row.integrator()), {}, {}, {}};
    // Dots mark the steps while they can be told apart.
    path.dots = row.path_size() / d <= 64;
    for (int k = 0; (k + 1) * d <= row.path_size(); ++k) {
      path.x.push_back(d == 1 ? k * row.h() : row.path(k * d));
      path.y.push_back(d == 1 ? row.path(k) : row.path(k * d + 1));
    }
    panel.series.push_back(std::move(path));
    grid.panels.push_back(std::move(panel));
  }
  return grid;
}

// One row per (integrator, steps).
void PrintRows(std::ostream& out, const v1::RunConvergenceResponse& response) {
  Table rows;
  rows.AddRow({"INTEGRATOR", "STEPS", "H(s)", "F EVALS", "NS/STEP", "FINAL ERROR", "DRIFT",
               "E-T CORR", "RETURN", "VOLUME", "AREA FACTOR", "UNSTABLE", "REGIME"});
  for (const v1::StudyRow& row : response.rows()) {
    rows.AddRow({IntegratorName(row.integrator()), absl::StrCat(row.steps()), FormatNumber(row.h()),
                 absl::StrCat(row.force_evaluations()), absl::StrFormat("%.1f", row.ns_per_step()),
                 FormatScientific(row.final_error()),
                 row.has_drift() ? FormatScientific(row.drift()) : "-",
                 row.has_energy_time_correlation()
                     ? absl::StrFormat("%+.3f", row.energy_time_correlation())
                     : "-",
                 row.has_return_error() ? absl::StrFormat("%.1e", row.return_error()) : "-",
                 row.has_volume_error() ? absl::StrFormat("%.1e", row.volume_error()) : "-",
                 absl::StrFormat("%.6f", row.area_factor()), row.unstable() ? "yes" : "no",
                 RegimeLabel(row.regime())});
  }
  rows.Print(out);
}

// One row per integrator: observed against nominal order.
void PrintOrders(std::ostream& out, const v1::RunConvergenceResponse& response) {
  Table orders;
  orders.AddRow({"INTEGRATOR", "OBSERVED", "95% CI", "R2", "NOMINAL", "ROWS", "NOTE"});
  for (const v1::IntegratorSummary& s : response.summaries()) {
    std::string note = s.note();
    if (s.has_largest_unstable_h()) {
      note = absl::StrCat(note.empty() ? "" : note + "; ",
                          absl::StrFormat("largest unstable h = %.4g s", s.largest_unstable_h()));
    }
    orders.AddRow({IntegratorName(s.integrator()),
                   s.skipped()              ? "skipped"
                   : s.has_observed_order() ? FormatNumber(s.observed_order(), 3)
                                            : "-",
                   s.has_order_ci_low() ? absl::StrFormat("[%.3f, %.3f]", s.order_ci_low(),
                                                          s.order_ci_high())
                                        : "-",
                   s.has_order_r2() ? absl::StrFormat("%.4f", s.order_r2()) : "-",
                   absl::StrCat(s.nominal_order()), absl::StrCat(s.rows_used()), note});
  }
  orders.Print(out);
}

void PrintStudy(std::ostream& out, const v1::RunConvergenceRequest& request,
                const v1::RunConvergenceResponse& response) {
  out << PlotTitle(response, request) << ": " << FormatNumber(response.duration()) << " s per row";
  if (response.problem() == v1::STUDY_PROBLEM_FIELD) {
    out << " from " << Vec3Text(response.field_start());
    if (!request.session_id().empty() || response.field_time() != 0) {
      out << " at t = " << FormatNumber(response.field_time()) << " s";
    }
    if (!request.session_id().empty()) out << " (session " << request.session_id() << ")";
  }
  if (response.reference() == v1::REFERENCE_SELF) {
    out << ", self-convergence (each row against its integrator at half the step)";
  } else if (response.reference_steps() > 0) {
    out << ", reference RK4 with " << response.reference_steps() << " steps";
  }
  out << "\n\n";
  PrintRows(out, response);
  out << "\nobserved orders\n";
  PrintOrders(out, response);
}

}  // namespace

int RunConverge(CommandContext& ctx, const Args& args) {
  ConvergeFlags f;
  FlagSet flags("eddy converge [flags]",
                "Runs integrators over step sizes on a problem with a known answer and prints\n"
                "per-row errors, drift, one-step area factor and regime (pre-asymptotic,\n"
                "asymptotic, round-off), then each integrator's observed order (the\n"
                "least-squares slope of log error on log h over the asymptotic rows, with its\n"
                "95% confidence interval and r2) against its nominal order. --plot draws\n"
                "log10 error against log10 h, the rows left out of the fit as open rings.");
  AddConvergeFlags(flags, &f);
  if (int code = ctx.ParseFlagsOnly(flags, args); code >= 0) return code;
  v1::RunConvergenceRequest request;
  if (absl::Status s = BuildConvergenceRequest(flags, f, &request); !s.ok()) {
    return ctx.UsageError(flags, s);
  }

  v1::RunConvergenceResponse response;
  // A session's field is read where the session lives (its owner).
  auto stub = v1::Studies::NewStub(request.session_id().empty()
                                       ? ctx.Channel()
                                       : ctx.SessionChannel(request.session_id()));
  grpc::Status status = ctx.CallWithProgress(
      "running study", *stub, &v1::Studies::Stub::RunConvergence, request, &response);
  if (!status.ok()) return ctx.RpcError(status);

  if (!f.plot_path.empty()) {
    if (absl::Status s = WritePlotFile(f.plot_path, ConvergencePlot(request, response)); !s.ok()) {
      return ctx.Failure(s);
    }
  }
  if (!f.plot_work_path.empty()) {
    const render::Plot work =
        WorkPrecisionPlot(request, response, /*seconds=*/f.work_axis == "seconds");
    if (absl::Status s = WritePlotFile(f.plot_work_path, work); !s.ok()) return ctx.Failure(s);
  }
  if (!f.plot_paths_path.empty()) {
    if (absl::Status s =
            WritePlotFile(f.plot_paths_path, PathsPlot(request, response, f.panel_size));
        !s.ok()) {
      return ctx.Failure(s);
    }
  }
  if (ctx.json()) {
    ctx.PrintJson(response);
    return kExitOk;
  }
  PrintStudy(ctx.out(), request, response);
  if (!f.plot_path.empty()) ctx.out() << "\nwrote " << f.plot_path << "\n";
  if (!f.plot_work_path.empty()) ctx.out() << "wrote " << f.plot_work_path << "\n";
  if (!f.plot_paths_path.empty()) ctx.out() << "wrote " << f.plot_paths_path << "\n";
  return kExitOk;
}

}  // namespace eddy::cli
