// The field convergence problem (StudyProblem::kField) with real eddy
// fields: adapters from a VelocityField<double, 2 or 3> to the study's
// FieldVelocityFn (velocity plus the row-major analytic Jacobian).
//
// A 2D field u(x, y) is studied as the 3D field (u_x, u_y, 0) with the
// Jacobian's third row and column 0. Its z component never changes (every
// integrator adds h·0), the 3D errors are the 2D ones, and the variational
// matrix keeps Y_zz = 1, Y_zi = Y_iz = 0, so det(D Φ) is the 2D map's.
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
// config may outlive the caller's pointer). Writes v = field.Velocity(x,
// start_time + t) and, when jac is non-null, jac[i][j] = ∂v_i/∂x_j from
// VelocityJacobian (the transpose of GLM's column-major layout). The study's
// time t runs from 0, so `start_time` is when in the field's life it starts.
// REQUIRES: field != nullptr.
FieldVelocityFn MakeFieldVelocityFn(std::shared_ptr<const VelocityField<double, 3>> field,
                                    double start_time = 0);
// The same for a 2D field, embedded as described above (x[2] is ignored).
FieldVelocityFn MakeFieldVelocityFn(std::shared_ptr<const VelocityField<double, 2>> field,
                                    double start_time = 0);

// UseCurlNoiseField sets config->problem = kField and config->field_velocity
// to a CurlNoise3<double>(params) with its exact (Jet2) Jacobian. Other
// config fields are unchanged. INVALID_ARGUMENT (naming "field.curl..."
// fields) if params are invalid for 3D; *config is then unchanged.
// REQUIRES: config != nullptr.
absl::Status UseCurlNoiseField(const CurlNoiseParams& params, StudyConfig* config);

// UseField: the same for any field description, 2D or 3D (e.g. curl noise
// with obstacles plus a uniform wind), starting at the field's time
// `start_time` (seconds, |t| <= 1e9). Also sets
// config->field_divergence_free. INVALID_ARGUMENT ("field...", or
// "field_time") if params are invalid; *config is then unchanged.
// REQUIRES: config != nullptr.
absl::Status UseField(const FieldParams& params, StudyConfig* config, double start_time = 0);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_FIELD_STUDY_H_
