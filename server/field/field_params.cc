#include "server/field/field_params.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/field/analytic.h"
#include "server/field/noise_vector.h"
#include "server/util/check.h"
#include "server/util/status.h"

namespace eddy {

absl::string_view FieldKindName(FieldKind kind) {
  switch (kind) {
    case FieldKind::kCurlNoise:
      return "curl-noise";
    case FieldKind::kUniform:
      return "uniform";
    case FieldKind::kRotation:
      return "rotation";
    case FieldKind::kPointVortex:
      return "point-vortex";
    case FieldKind::kNoiseVector:
      return "noise-vector";
  }
  return "unknown";
}

FieldTerm FieldTerm::CurlNoise(const CurlNoiseParams& p) {
  FieldTerm t;
  t.kind = FieldKind::kCurlNoise;
  t.curl = p;
  return t;
}

FieldTerm FieldTerm::NoiseVector(const CurlNoiseParams& p) {
  FieldTerm t;
  t.kind = FieldKind::kNoiseVector;
  t.curl = p;
  return t;
}

FieldTerm FieldTerm::Uniform(const std::array<double, 3>& v) {
  FieldTerm t;
  t.kind = FieldKind::kUniform;
  t.velocity = v;
  return t;
}

FieldTerm FieldTerm::Rotation(const std::array<double, 3>& center, double rate) {
  FieldTerm t;
  t.kind = FieldKind::kRotation;
  t.center = center;
  t.rate = rate;
  return t;
}

absl::Status ValidateCurlNoiseParams(const CurlNoiseParams& p, int dimension,
                                     const std::string& prefix) {
  EDDY_RETURN_IF_ERROR(ValidateFbmParams(p.fbm, prefix + "fbm."));
  if (p.time_scale != 0) {
    const absl::Status s =
        CheckRange(prefix + "time_scale", p.time_scale, kMinTimeScale, kMaxTimeScale);
    if (!s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(s.message(), "; 0 means steady noise"));
    }
  }
  EDDY_RETURN_IF_ERROR(ValidateObstacleParams(p.obstacles, dimension, prefix + "obstacles."));
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "only_band", p.only_band, -1, p.fbm.octaves - 1));
  return absl::OkStatus();
}

FieldParams DefaultFieldParams(int dimension) {
  FieldParams p;
  p.dimension = dimension;
  CurlNoiseParams curl;
  curl.fbm.frequency = kDefaultFieldFrequency;
  p.terms.push_back(FieldTerm::CurlNoise(curl));
  return p;
}

namespace {

// One term of a field of the given dimension; tp is its field prefix
// ("...terms[i].").
absl::Status ValidateFieldTerm(const FieldTerm& t, int dimension, const std::string& tp) {
  auto check_vec = [&](const std::array<double, 3>& v, const std::string& name) {
    for (int k = 0; k < 3; ++k) {
      EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(tp, name, "[", k, "]"), v[k], -1e6, 1e6));
    }
    return absl::OkStatus();
  };
  auto check_axis = [&]() {
    EDDY_RETURN_IF_ERROR(check_vec(t.axis, "axis"));
    const double len2 = t.axis[0] * t.axis[0] + t.axis[1] * t.axis[1] + t.axis[2] * t.axis[2];
    if (dimension == 3 && !(len2 > 1e-12)) {
      return absl::InvalidArgumentError(absl::StrCat(tp, "axis has zero length"));
    }
    return absl::OkStatus();
  };
  switch (t.kind) {
    case FieldKind::kCurlNoise:
    case FieldKind::kNoiseVector:
      return ValidateCurlNoiseParams(t.curl, dimension, tp + "curl.");
    case FieldKind::kUniform:
      return check_vec(t.velocity, "velocity");
    case FieldKind::kRotation:
      EDDY_RETURN_IF_ERROR(check_vec(t.center, "center"));
      EDDY_RETURN_IF_ERROR(check_axis());
      return CheckRange(tp + "rate", t.rate, -1e6, 1e6);
    case FieldKind::kPointVortex:
      EDDY_RETURN_IF_ERROR(check_vec(t.center, "center"));
      EDDY_RETURN_IF_ERROR(check_axis());
      EDDY_RETURN_IF_ERROR(CheckRange(tp + "circulation", t.circulation, -1e6, 1e6));
      return CheckRange(tp + "core_radius", t.core_radius, kMinCoreRadius, 1e6);
  }
  return absl::InvalidArgumentError(
      absl::StrCat(tp, "kind = ", static_cast<int>(t.kind), " is unknown"));
}

}  // namespace

absl::Status ValidateFieldParams(const FieldParams& params, const std::string& prefix) {
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "dimension", params.dimension, 2, 3));
  if (params.terms.empty() || params.terms.size() > static_cast<size_t>(kMaxFieldTerms)) {
    return absl::InvalidArgumentError(absl::StrCat(prefix, "terms has ", params.terms.size(),
                                                   " entries; between 1 and ", kMaxFieldTerms,
                                                   " are allowed"));
  }
  for (size_t i = 0; i < params.terms.size(); ++i) {
    EDDY_RETURN_IF_ERROR(ValidateFieldTerm(params.terms[i], params.dimension,
                                           absl::StrCat(prefix, "terms[", i, "].")));
  }
  return absl::OkStatus();
}

namespace {

template <typename T, int D>
glm::vec<D, T> ToVec(const std::array<double, 3>& a) {
  glm::vec<D, T> v;
  for (int k = 0; k < D; ++k) v[k] = static_cast<T>(a[k]);
  return v;
}

template <typename T, int D>
std::unique_ptr<VelocityField<T, D>> MakeTerm(const FieldTerm& t) {
  // In 2D the rotation/vortex axis is always +z (its sign flips the sense).
  glm::vec<3, T> axis = ToVec<T, 3>(t.axis);
  if (D == 2) axis = glm::vec<3, T>(0, 0, t.axis[2] < 0 ? -1 : 1);
  switch (t.kind) {
    case FieldKind::kCurlNoise:
      if constexpr (D == 2) {
        return std::make_unique<CurlNoise2<T>>(t.curl);
      } else {
        return std::make_unique<CurlNoise3<T>>(t.curl);
      }
    case FieldKind::kNoiseVector:
      return std::make_unique<NoiseVectorField<T, D>>(t.curl);
    case FieldKind::kUniform:
      return std::make_unique<UniformField<T, D>>(ToVec<T, D>(t.velocity));
    case FieldKind::kRotation:
      return std::make_unique<RotationField<T, D>>(ToVec<T, D>(t.center), axis,
                                                   static_cast<T>(t.rate));
    case FieldKind::kPointVortex:
      return std::make_unique<PointVortexField<T, D>>(ToVec<T, D>(t.center), axis,
                                                      static_cast<T>(t.circulation),
                                                      static_cast<T>(t.core_radius));
  }
  return nullptr;
}

}  // namespace

bool IsDivergenceFree(FieldKind kind) {
  switch (kind) {  // no default: a new kind must say
    case FieldKind::kCurlNoise:
    case FieldKind::kUniform:
    case FieldKind::kRotation:
    case FieldKind::kPointVortex:
      return true;
    case FieldKind::kNoiseVector:
      return false;
  }
  return false;
}

bool HasNoiseParams(FieldKind kind) {
  switch (kind) {
    case FieldKind::kCurlNoise:
    case FieldKind::kNoiseVector:
      return true;
    case FieldKind::kUniform:
    case FieldKind::kRotation:
    case FieldKind::kPointVortex:
      return false;
  }
  return false;
}

bool IsDivergenceFree(const FieldParams& params) {
  return std::all_of(params.terms.begin(), params.terms.end(),
                     [](const FieldTerm& t) { return IsDivergenceFree(t.kind); });
}

template <typename T, int D>
std::unique_ptr<VelocityField<T, D>> MakeField(const FieldParams& params) {
  EDDY_DCHECK_EQ(params.dimension, D);
  EDDY_DCHECK(ValidateFieldParams(params).ok());
  if (params.terms.size() == 1) return MakeTerm<T, D>(params.terms[0]);
  std::vector<std::unique_ptr<VelocityField<T, D>>> terms;
  for (const FieldTerm& t : params.terms) terms.push_back(MakeTerm<T, D>(t));
  return std::make_unique<SumField<T, D>>(std::move(terms));
}

template std::unique_ptr<VelocityField<float, 2>> MakeField<float, 2>(const FieldParams&);
template std::unique_ptr<VelocityField<float, 3>> MakeField<float, 3>(const FieldParams&);
template std::unique_ptr<VelocityField<double, 2>> MakeField<double, 2>(const FieldParams&);
template std::unique_ptr<VelocityField<double, 3>> MakeField<double, 3>(const FieldParams&);

}  // namespace eddy
