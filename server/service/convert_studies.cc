#include "server/service/convert_studies.h"

#include <array>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/analysis/field_study.h"
#include "server/service/convert_types.h"
#include "server/service/request_checks.h"
#include "server/util/status.h"

namespace eddy::service {

namespace {

// The field problem's field, start and time: from field_spec, the session,
// or the original curl-noise `field` (studies.proto has the rules).
absl::Status FieldFromRequest(const v1::RunConvergenceRequest& request,
                              const v1::Session* session, StudyRequest* out) {
  StudyConfig& config = out->config;
  const int ways = request.has_field() + request.has_field_spec() + (session != nullptr);
  if (ways > 1) {
    return absl::InvalidArgumentError(
        "field, field_spec and session_id are three ways to give the field problem's field; "
        "use one");
  }
  if (config.problem != StudyProblem::kField) {
    // `field` and `field_start` were always ignored by the other problems.
    for (const auto& [name, set] :
         {std::pair<const char*, bool>{"field_spec", request.has_field_spec()},
          {"session_id", session != nullptr},
          {"field_time", request.has_field_time()}}) {
      if (set) {
        return absl::InvalidArgumentError(
            absl::StrCat(name, " applies to problem STUDY_PROBLEM_FIELD only"));
      }
    }
    return absl::OkStatus();
  }
  FieldParams field;
  std::array<double, 3> start = {0, 0, 0};
  double time = 0;
  if (session != nullptr) {
    EDDY_ASSIGN_OR_RETURN(field, FieldFromProto(session->config().field(), "session field."));
    const v1::Box& box = session->config().domain_box();
    start = {(box.min().x() + box.max().x()) / 2, (box.min().y() + box.max().y()) / 2,
             field.dimension == 2 ? 0 : (box.min().z() + box.max().z()) / 2};
    time = session->time();
  } else if (request.has_field_spec()) {
    EDDY_ASSIGN_OR_RETURN(field, FieldFromProto(request.field_spec(), "field_spec."));
  } else {
    EDDY_ASSIGN_OR_RETURN(const CurlNoiseParams noise,
                          CurlNoiseFromProto(request.field(), 3, "field."));
    field.dimension = 3;
    field.terms = {FieldTerm::CurlNoise(noise)};
  }
  if (request.has_field_start()) {
    const v1::Vec3& s = request.field_start();
    EDDY_RETURN_IF_ERROR(CheckRange("field_start.x", s.x(), -1e6, 1e6));
    EDDY_RETURN_IF_ERROR(CheckRange("field_start.y", s.y(), -1e6, 1e6));
    EDDY_RETURN_IF_ERROR(CheckRange("field_start.z", s.z(), -1e6, 1e6));
    start = FromProto(s);
  }
  if (field.dimension == 2 && start[2] != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "field_start.z = ", start[2], " must be 0 for a 2D field (it is studied in its plane)"));
  }
  if (request.has_field_time()) time = request.field_time();
  EDDY_RETURN_IF_ERROR(UseField(field, &config, time));
  config.field_start = start;
  out->field = std::move(field);
  out->field_time = time;
  return absl::OkStatus();
}

}  // namespace

// Fields whose request names differ from the core's are checked here; the
// rest (steps, laps, decay_rate, duplicate integrators, integrators that do
// not apply) by RunConvergenceStudy, whose names are the request's.
absl::StatusOr<StudyRequest> StudyRequestFromProto(const v1::RunConvergenceRequest& request,
                                                   const ServerLimits& limits,
                                                   const v1::Session* session) {
  EDDY_RETURN_IF_ERROR(CheckFiniteNumbers(request, ""));
  StudyRequest out;
  StudyConfig& config = out.config;
  EDDY_ASSIGN_OR_RETURN(config.problem, EnumFromProto(kStudyProblemTable, request.problem(),
                                                      "problem", StudyProblem::kCircle));
  for (int i = 0; i < request.integrators_size(); ++i) {
    const std::string name = absl::StrCat("integrators[", i, "]");
    if (request.integrators(i) == v1::INTEGRATOR_UNSPECIFIED) {
      return absl::InvalidArgumentError(absl::StrCat(
          name,
          " = INTEGRATOR_UNSPECIFIED is not allowed; name an integrator (an empty list "
          "runs all that apply)"));
    }
    EDDY_ASSIGN_OR_RETURN(const Integrator integrator,
                          IntegratorFromProto(request.integrators(i), name, Integrator::kRk4));
    config.integrators.push_back(integrator);
  }
  const bool geometric =
      request.has_steps_min() || request.has_steps_max() || request.has_steps_count();
  if (geometric) {
    if (request.steps_size() > 0) {
      return absl::InvalidArgumentError(
          "steps and steps_min/steps_max/steps_count are two ways to give the step counts; "
          "use one");
    }
    if (!request.has_steps_min() || !request.has_steps_max() || !request.has_steps_count()) {
      return absl::InvalidArgumentError(
          "a geometric sweep needs all of steps_min, steps_max and steps_count");
    }
    EDDY_ASSIGN_OR_RETURN(config.steps, GeometricSteps(request.steps_min(), request.steps_max(),
                                                       request.steps_count()));
  } else if (request.steps_size() > 0) {
    config.steps.assign(request.steps().begin(), request.steps().end());
  }
  if (request.has_laps()) config.laps = request.laps();
  if (request.has_duration()) {
    EDDY_RETURN_IF_ERROR(CheckRange("duration", request.duration(), 0, 1e6, Interval::kOpenClosed));
    config.duration = request.duration();
  }
  if (request.has_decay_rate()) config.decay_rate = request.decay_rate();
  if (request.has_newton_tolerance()) {
    EDDY_RETURN_IF_ERROR(
        CheckRange("newton_tolerance", request.newton_tolerance(), 0, 1, Interval::kOpen));
    config.newton.tolerance = request.newton_tolerance();
  }
  if (request.has_newton_max_iterations()) {
    EDDY_RETURN_IF_ERROR(
        CheckIntRange("newton_max_iterations", request.newton_max_iterations(), 1, 1000));
    config.newton.max_iterations = request.newton_max_iterations();
  }
  EDDY_ASSIGN_OR_RETURN(config.reference,
                        EnumFromProto(kStudyReferenceTable, request.reference(), "reference",
                                      StudyReference::kDefault));
  config.max_total_steps = limits.max_study_steps;
  config.record_paths = request.record_paths();
  EDDY_RETURN_IF_ERROR(FieldFromRequest(request, session, &out));
  return out;
}

// The core names its own cap (max_total_steps); the client needs the flag.
absl::Status NameStudyStepsFlag(const absl::Status& status) {
  if (status.code() != absl::StatusCode::kResourceExhausted) return status;
  return absl::ResourceExhaustedError(absl::StrCat(status.message(), " (eddyd --max_study_steps)"));
}

void StudyResultToProto(const StudyResult& result, const StudyRequest& request,
                        v1::RunConvergenceResponse* response) {
  if (request.field.has_value()) {
    ToProto(*request.field, response->mutable_field_spec());
    ToProto(request.config.field_start, response->mutable_field_start());
    response->set_field_time(request.field_time);
  }
  response->set_problem(EnumToProto(kStudyProblemTable, result.problem));
  response->set_duration(result.duration);
  response->set_reference_steps(result.reference_steps);
  response->set_reference(EnumToProto(kStudyReferenceTable, result.reference));
  for (const StudyRow& row : result.rows) {
    v1::StudyRow* out = response->add_rows();
    out->set_integrator(IntegratorToProto(row.integrator));
    out->set_steps(row.steps);
    out->set_h(row.h);
    out->set_force_evaluations(row.force_evaluations);
    out->set_jacobian_evaluations(row.jacobian_evaluations);
    out->set_final_error(row.final_error);
    out->set_max_error(row.max_error);
    if (row.drift.has_value()) out->set_drift(*row.drift);
    if (row.max_drift.has_value()) out->set_max_drift(*row.max_drift);
    out->set_area_factor(row.area_factor);
    out->set_wall_seconds(row.wall_seconds);
    out->set_ns_per_step(row.ns_per_step);
    if (row.energy_time_correlation.has_value()) {
      out->set_energy_time_correlation(*row.energy_time_correlation);
    }
    if (row.return_error.has_value()) out->set_return_error(*row.return_error);
    if (row.volume_error.has_value()) out->set_volume_error(*row.volume_error);
    out->set_unstable(row.unstable);
    out->set_newton_failures(row.newton_failures);
    if (row.blow_up_step.has_value()) out->set_blow_up_step(*row.blow_up_step);
    out->mutable_path()->Add(row.path.begin(), row.path.end());
    // kNone (an unstable row) is the proto's REGIME_UNSPECIFIED.
    out->set_regime(row.regime == Regime::kNone ? v1::REGIME_UNSPECIFIED
                                                : EnumToProto(kRegimeTable, row.regime));
  }
  for (const IntegratorSummary& summary : result.summaries) {
    v1::IntegratorSummary* out = response->add_summaries();
    out->set_integrator(IntegratorToProto(summary.integrator));
    out->set_skipped(summary.skipped);
    if (summary.observed_order.has_value()) out->set_observed_order(*summary.observed_order);
    out->set_rows_used(summary.rows_used);
    if (summary.order_ci_low.has_value()) out->set_order_ci_low(*summary.order_ci_low);
    if (summary.order_ci_high.has_value()) out->set_order_ci_high(*summary.order_ci_high);
    if (summary.order_r2.has_value()) out->set_order_r2(*summary.order_r2);
    if (summary.largest_unstable_h.has_value()) {
      out->set_largest_unstable_h(*summary.largest_unstable_h);
    }
    out->set_note(summary.note);
    out->set_nominal_order(NominalOrder(summary.integrator));
  }
}

}  // namespace eddy::service
