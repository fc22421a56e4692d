// FieldParams: a typed description of a velocity field (a sum of terms),
// validated once and turned into a VelocityField by MakeField.
//
// Example (a plume: curl noise plus an upward wind):
//   FieldParams p;
//   p.dimension = 3;
//   p.terms.push_back(FieldTerm::CurlNoise(CurlNoiseParams{}));
//   p.terms.push_back(FieldTerm::Uniform({0, 0.5, 0}));
//   EDDY_RETURN_IF_ERROR(ValidateFieldParams(p));
//   std::unique_ptr<VelocityField<float, 3>> f = MakeField<float, 3>(p);

#ifndef EDDY_SERVER_FIELD_FIELD_PARAMS_H_
#define EDDY_SERVER_FIELD_FIELD_PARAMS_H_

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "server/field/curl.h"
#include "server/field/field.h"

namespace eddy {

// kNoiseVector is the plain noise vector field of noise_vector.h (not
// divergence-free); the others are divergence-free.
enum class FieldKind { kCurlNoise, kUniform, kRotation, kPointVortex, kNoiseVector };

// "curl-noise", "uniform", "rotation", "point-vortex", "noise-vector".
absl::string_view FieldKindName(FieldKind kind);

// The smallest point-vortex core radius ε: at the vortex centre the velocity
// divides by ε², which underflowed to 0 (0/0 = NaN) for ε near 1e-300 in
// double and 1e-23 in float; at 1e-6 it is 1e-12, |v| <= |Γ|/(4πε).
inline constexpr double kMinCoreRadius = 1e-6;

struct FieldTerm {
  FieldKind kind = FieldKind::kCurlNoise;
  // kCurlNoise: the potential; kNoiseVector: the velocity channels (the
  // same seeds, bands, time scale and obstacles; noise_vector.h).
  CurlNoiseParams curl;
  std::array<double, 3> velocity = {0, 0, 0};  // kUniform: world units/s, |each| <= 1e6
  std::array<double, 3> center = {0, 0, 0};    // kRotation, kPointVortex: world units
  std::array<double, 3> axis = {0, 0, 1};      // 3D rotation/vortex axis (normalised); 2D uses z
  double rate = 1;                             // kRotation: rad/s, |rate| <= 1e6
  double circulation = 1;                      // kPointVortex: Γ, units^2/s, |Γ| <= 1e6
  double core_radius = 0.05;                   // kPointVortex: ε, [kMinCoreRadius, 1e6]

  static FieldTerm CurlNoise(const CurlNoiseParams& p);
  static FieldTerm NoiseVector(const CurlNoiseParams& p);
  static FieldTerm Uniform(const std::array<double, 3>& v);
  static FieldTerm Rotation(const std::array<double, 3>& center, double rate);
};

constexpr int kMaxFieldTerms = 16;

struct FieldParams {
  int dimension = 3;             // 2 or 3
  std::vector<FieldTerm> terms;  // 1..kMaxFieldTerms, summed
};

// The base frequency of the default field, lattice cells per world unit:
// features about two world units across, so the default domain [-2, 2]^3
// holds a few eddies. (FbmParams' own default frequency is 1.)
inline constexpr double kDefaultFieldFrequency = 0.5;

// The field of a request that gives none (an empty FieldSpec): one steady
// curl-noise term, seed 0, FbmParams defaults (4 octaves, lacunarity 2,
// gain 0.5) but frequency kDefaultFieldFrequency, no obstacles.
FieldParams DefaultFieldParams(int dimension = 3);

// OK, or INVALID_ARGUMENT naming the field (e.g. "field.terms[0].curl.fbm.octaves"),
// its value and the allowed range. `prefix` is prepended to names.
absl::Status ValidateFieldParams(const FieldParams& params, const std::string& prefix = "field.");

// Whether a kind's velocity is divergence-free (its flow map keeps volume):
// every kind but kNoiseVector.
bool IsDivergenceFree(FieldKind kind);
// Whether the field is: every term is.
bool IsDivergenceFree(const FieldParams& params);
// Whether a kind takes the noise parameters FieldTerm::curl (fBm bands,
// seed, time scale, obstacles): kCurlNoise and kNoiseVector.
bool HasNoiseParams(FieldKind kind);

// REQUIRES: ValidateFieldParams(params).ok() and params.dimension == D.
template <typename T, int D>
std::unique_ptr<VelocityField<T, D>> MakeField(const FieldParams& params);

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_FIELD_PARAMS_H_
