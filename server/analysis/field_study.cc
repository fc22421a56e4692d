#include "server/analysis/field_study.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "server/util/status.h"

namespace eddy {

FieldVelocityFn MakeFieldVelocityFn(std::shared_ptr<const VelocityField<double, 3>> field) {
  return [field = std::move(field)](double t, const double x[3], double v[3], double jac[3][3]) {
    const glm::dvec3 p(x[0], x[1], x[2]);
    glm::dvec3 u;
    if (jac == nullptr) {
      u = field->Velocity(p, t);
    } else {
      glm::dmat3 j;
      u = field->VelocityJacobian(p, t, &j);
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) jac[row][col] = j[col][row];
      }
    }
    for (int k = 0; k < 3; ++k) v[k] = u[k];
  };
}

absl::Status UseCurlNoiseField(const CurlNoiseParams& params, StudyConfig* config) {
  EDDY_RETURN_IF_ERROR(ValidateCurlNoiseParams(params, 3, "field.curl."));
  config->problem = StudyProblem::kField;
  config->field_velocity = MakeFieldVelocityFn(std::make_shared<const CurlNoise3<double>>(params));
  return absl::OkStatus();
}

absl::Status UseField(const FieldParams& params, StudyConfig* config) {
  EDDY_RETURN_IF_ERROR(ValidateFieldParams(params, "field."));
  if (params.dimension != 3) {
    return absl::InvalidArgumentError(absl::StrCat("field.dimension = ", params.dimension,
                                                   " is out of range [3, 3] for a field study"));
  }
  config->problem = StudyProblem::kField;
  config->field_velocity = MakeFieldVelocityFn(
      std::shared_ptr<const VelocityField<double, 3>>(MakeField<double, 3>(params)));
  return absl::OkStatus();
}

}  // namespace eddy
