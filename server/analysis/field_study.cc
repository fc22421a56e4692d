#include "server/analysis/field_study.h"

#include <utility>

#include "server/util/status.h"

namespace eddy {

namespace {

// One adapter for both dimensions: D = 2 writes the embedding's zeros.
template <int D>
FieldVelocityFn MakeFn(std::shared_ptr<const VelocityField<double, D>> field, double start_time) {
  return [field = std::move(field), start_time](double t, const double x[3], double v[3],
                                                double jac[3][3]) {
    glm::vec<D, double> p;
    for (int k = 0; k < D; ++k) p[k] = x[k];
    glm::vec<D, double> u;
    if (jac == nullptr) {
      u = field->Velocity(p, start_time + t);
    } else {
      glm::mat<D, D, double> j;
      u = field->VelocityJacobian(p, start_time + t, &j);
      for (int row = 0; row < 3; ++row) {
        for (int col = 0; col < 3; ++col) jac[row][col] = row < D && col < D ? j[col][row] : 0;
      }
    }
    for (int k = 0; k < 3; ++k) v[k] = k < D ? u[k] : 0;
  };
}

}  // namespace

FieldVelocityFn MakeFieldVelocityFn(std::shared_ptr<const VelocityField<double, 3>> field,
                                    double start_time) {
  return MakeFn<3>(std::move(field), start_time);
}

FieldVelocityFn MakeFieldVelocityFn(std::shared_ptr<const VelocityField<double, 2>> field,
                                    double start_time) {
  return MakeFn<2>(std::move(field), start_time);
}

absl::Status UseCurlNoiseField(const CurlNoiseParams& params, StudyConfig* config) {
  // Checked here for its own names ("field.curl..."), then a one-term field.
  EDDY_RETURN_IF_ERROR(ValidateCurlNoiseParams(params, 3, "field.curl."));
  FieldParams field;
  field.dimension = 3;
  field.terms = {FieldTerm::CurlNoise(params)};
  return UseField(field, config);
}

absl::Status UseField(const FieldParams& params, StudyConfig* config, double start_time) {
  EDDY_RETURN_IF_ERROR(ValidateFieldParams(params, "field."));
  EDDY_RETURN_IF_ERROR(CheckRange("field_time", start_time, -kMaxFieldTime, kMaxFieldTime));
  config->problem = StudyProblem::kField;
  if (params.dimension == 2) {
    config->field_velocity = MakeFieldVelocityFn(
        std::shared_ptr<const VelocityField<double, 2>>(MakeField<double, 2>(params)), start_time);
  } else {
    config->field_velocity = MakeFieldVelocityFn(
        std::shared_ptr<const VelocityField<double, 3>>(MakeField<double, 3>(params)), start_time);
  }
  config->field_divergence_free = IsDivergenceFree(params);
  return absl::OkStatus();
}

}  // namespace eddy
