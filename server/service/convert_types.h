// Conversions for eddy/v1/types.proto: vectors, and the typed description
// of a velocity field (FieldSpec → FieldParams, and back). Every FromProto
// validates what it converts, with messages that name the request field
// (e.g. "config.field.terms[0].curl.fbm.octaves"), its value and the allowed
// range; unset optional fields get the core's documented defaults.

#ifndef EDDY_SERVER_SERVICE_CONVERT_TYPES_H_
#define EDDY_SERVER_SERVICE_CONVERT_TYPES_H_

#include <array>
#include <string>

#include "absl/status/statusor.h"
#include "eddy/v1/types.pb.h"
#include "server/field/curl.h"
#include "server/field/field_params.h"
#include "server/integrate/integrators.h"
#include "server/service/enum_table.h"
#include "server/sim/simulation.h"

namespace eddy::service {

// The two-way enum tables of types.proto (enum_table.h).
inline constexpr EnumPair<v1::Integrator, Integrator> kIntegratorTable[] = {
    {v1::INTEGRATOR_EULER, Integrator::kForwardEuler},
    {v1::INTEGRATOR_BACKWARD_EULER, Integrator::kBackwardEuler},
    {v1::INTEGRATOR_MIDPOINT, Integrator::kMidpoint},
    {v1::INTEGRATOR_RK4, Integrator::kRk4},
    {v1::INTEGRATOR_SYMPLECTIC_EULER, Integrator::kSymplecticEuler},
    {v1::INTEGRATOR_LEAPFROG, Integrator::kLeapfrog},
    {v1::INTEGRATOR_IMPLICIT_MIDPOINT, Integrator::kImplicitMidpoint},
};
inline constexpr EnumPair<v1::Precision, Precision> kPrecisionTable[] = {
    {v1::PRECISION_FLOAT, Precision::kFloat},
    {v1::PRECISION_DOUBLE, Precision::kDouble},
};
inline constexpr EnumPair<v1::Spectrum, Spectrum> kSpectrumTable[] = {
    {v1::SPECTRUM_GAIN, Spectrum::kGain},
    {v1::SPECTRUM_POWER_LAW, Spectrum::kPowerLaw},
};
inline constexpr EnumPair<v1::NoiseFade, NoiseFade> kNoiseFadeTable[] = {
    {v1::NOISE_FADE_QUINTIC, NoiseFade::kQuintic},
    {v1::NOISE_FADE_NONIC, NoiseFade::kNonic},
    {v1::NOISE_FADE_CUBIC, NoiseFade::kCubic},
};
inline constexpr EnumPair<v1::ShapeKind, ShapeKind> kShapeKindTable[] = {
    {v1::SHAPE_KIND_SPHERE, ShapeKind::kSphere},
    {v1::SHAPE_KIND_BOX, ShapeKind::kBox},
    {v1::SHAPE_KIND_PLANE, ShapeKind::kPlane},
};
inline constexpr EnumPair<v1::FieldKind, FieldKind> kFieldKindTable[] = {
    {v1::FIELD_KIND_CURL_NOISE, FieldKind::kCurlNoise},
    {v1::FIELD_KIND_UNIFORM, FieldKind::kUniform},
    {v1::FIELD_KIND_ROTATION, FieldKind::kRotation},
    {v1::FIELD_KIND_POINT_VORTEX, FieldKind::kPointVortex},
    {v1::FIELD_KIND_NOISE_VECTOR, FieldKind::kNoiseVector},
};

std::array<double, 3> FromProto(const v1::Vec3& v);
void ToProto(const std::array<double, 3>& a, v1::Vec3* v);

// `name` is the request field for messages (e.g. "config.integrator").
// INTEGRATOR_UNSPECIFIED gives `unspecified`.
absl::StatusOr<Integrator> IntegratorFromProto(int value, const std::string& name,
                                               Integrator unspecified);
v1::Integrator IntegratorToProto(Integrator integrator);

absl::StatusOr<FbmParams> FbmFromProto(const v1::FbmSpec& spec, const std::string& prefix);
absl::StatusOr<CurlNoiseParams> CurlNoiseFromProto(const v1::CurlNoiseSpec& spec, int dimension,
                                                   const std::string& prefix);
// An empty spec (no terms) is DefaultFieldParams(dimension).
absl::StatusOr<FieldParams> FieldFromProto(const v1::FieldSpec& spec, const std::string& prefix);
void ToProto(const FieldParams& params, v1::FieldSpec* spec);

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_CONVERT_TYPES_H_
