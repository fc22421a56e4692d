// Conversions for eddy/v1/studies.proto: a RunConvergenceRequest to the
// core's StudyConfig (validated; the core checks the fields it names the
// same way as the request: steps, laps, decay_rate, duplicate integrators,
// integrators that do not apply), and a StudyResult back.

#ifndef EDDY_SERVER_SERVICE_CONVERT_STUDIES_H_
#define EDDY_SERVER_SERVICE_CONVERT_STUDIES_H_

#include <optional>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"
#include "eddy/v1/studies.pb.h"
#include "server/analysis/study.h"
#include "server/field/field_params.h"
#include "server/service/enum_table.h"
#include "server/service/limits.h"

namespace eddy::service {

inline constexpr EnumPair<v1::StudyProblem, StudyProblem> kStudyProblemTable[] = {
    {v1::STUDY_PROBLEM_CIRCLE, StudyProblem::kCircle},
    {v1::STUDY_PROBLEM_OSCILLATOR, StudyProblem::kOscillator},
    {v1::STUDY_PROBLEM_DECAY, StudyProblem::kDecay},
    {v1::STUDY_PROBLEM_FIELD, StudyProblem::kField},
};

inline constexpr EnumPair<v1::StudyReference, StudyReference> kStudyReferenceTable[] = {
    {v1::REFERENCE_EXACT, StudyReference::kExact},
    {v1::REFERENCE_FINE_RK4, StudyReference::kFineRk4},
    {v1::REFERENCE_SELF, StudyReference::kSelf},
};

inline constexpr EnumPair<v1::Regime, Regime> kRegimeTable[] = {
    {v1::REGIME_PRE_ASYMPTOTIC, Regime::kPreAsymptotic},
    {v1::REGIME_ASYMPTOTIC, Regime::kAsymptotic},
    {v1::REGIME_ROUNDOFF, Regime::kRoundoff},
};

// A checked RunConvergenceRequest: the core's config and, for the field
// problem, the field it studies, as the response reports it.
struct StudyRequest {
  StudyConfig config;
  std::optional<FieldParams> field;  // the field problem only
  double field_time = 0;             // the field's time at the study's t = 0
};

// PROBLEM_UNSPECIFIED is the circle; --max_study_steps caps the total steps.
// `session` is the session request.session_id names (its Describe), null
// when the request names none. REQUIRES: session != nullptr if and only if
// request.session_id() is not empty.
absl::StatusOr<StudyRequest> StudyRequestFromProto(const v1::RunConvergenceRequest& request,
                                                   const ServerLimits& limits,
                                                   const v1::Session* session);

// The core names its own cap (max_total_steps); the client needs the flag.
absl::Status NameStudyStepsFlag(const absl::Status& status);

void StudyResultToProto(const StudyResult& result, const StudyRequest& request,
                        v1::RunConvergenceResponse* response);

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_CONVERT_STUDIES_H_
