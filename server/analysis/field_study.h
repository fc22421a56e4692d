// The field convergence problem (StudyProblem::kField) with real eddy
// fields: adapters from a VelocityField<double, 3> to the study's
// FieldVelocityFn (velocity plus the row-major analytic Jacobian).
//
// Example:
//   StudyConfig config;
//   CurlNoiseParams noise;
//   noise.fbm.frequency = 0.5;
//   EDDY_RETURN_IF_ERROR(UseCurlNoiseField(noise, &config));
//   config.field_start = {0.1, 0.2, 0.3};
//   absl::StatusOr<StudyResult> r = RunConvergenceStudy(config);

#ifndef EDDY_SERVER_ANALYSIS_FIELD_STUDY_H_
#define EDDY_SERVER_ANALYSIS_FIELD_STUDY_H_

#include <memory>

#include "absl/status/status.h"
#include "server/analysis/study.h"
#include "server/field/curl.h"
#include "server/field/field.h"
#include "server/field/field_params.h"

namespace eddy {

// FieldVelocityFn over `field` (shared: the function keeps it alive, so the
// config may outlive the caller's pointer). Writes v = field.Velocity(x, t)
// and, when jac is non-null, jac[i][j] = ∂v_i/∂x_j from VelocityJacobian
// (the transpose of GLM's column-major layout).
// REQUIRES: field != nullptr.
FieldVelocityFn MakeFieldVelocityFn(std::shared_ptr<const VelocityField<double, 3>> field);

// UseCurlNoiseField sets config->problem = kField and config->field_velocity
// to a CurlNoise3<double>(params) with its exact (Jet2) Jacobian. Other
// config fields are unchanged. INVALID_ARGUMENT (naming "field.curl..."
// fields) if params are invalid for 3D; *config is then unchanged.
// REQUIRES: config != nullptr.
absl::Status UseCurlNoiseField(const CurlNoiseParams& params, StudyConfig* config);

// UseField: the same for any 3D field description (e.g. curl noise plus a
// uniform wind). INVALID_ARGUMENT ("field...") if params are invalid or
// params.dimension != 3.
// REQUIRES: config != nullptr.
absl::Status UseField(const FieldParams& params, StudyConfig* config);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_FIELD_STUDY_H_
