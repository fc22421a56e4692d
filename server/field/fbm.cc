#include "server/field/fbm.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "server/util/status.h"

namespace eddy {

absl::Status ValidateFbmParams(const FbmParams& p, const std::string& prefix) {
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "octaves", p.octaves, 1, kMaxOctaves));
  EDDY_RETURN_IF_ERROR(
      CheckRange(prefix + "frequency", p.frequency, 0, 1e4, Interval::kOpenClosed));
  EDDY_RETURN_IF_ERROR(CheckRange(prefix + "lacunarity", p.lacunarity, 1.01, 16));
  if (p.spectrum == Spectrum::kGain) {
    EDDY_RETURN_IF_ERROR(CheckRange(prefix + "gain", p.gain, 0, 1.5, Interval::kOpenClosed));
  } else if (p.spectrum == Spectrum::kPowerLaw) {
    EDDY_RETURN_IF_ERROR(CheckRange(prefix + "exponent", p.exponent, -1, 4));
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "spectrum = ", static_cast<int>(p.spectrum), " is unknown"));
  }
  EDDY_RETURN_IF_ERROR(CheckRange(prefix + "amplitude", p.amplitude, 0, 1e6));
  if (p.fade != NoiseFade::kQuintic && p.fade != NoiseFade::kNonic && p.fade != NoiseFade::kCubic) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "fade = ", static_cast<int>(p.fade), " is unknown"));
  }
  // The highest band must stay representable and below the lattice period.
  const double top = p.frequency * std::pow(p.lacunarity, p.octaves - 1);
  if (!(top <= 1e6)) {
    return absl::InvalidArgumentError(absl::StrCat(
        prefix, "frequency * lacunarity^(octaves-1) = ", top, " is out of range (0, 1e6]"));
  }
  auto check_per_band = [&](const std::vector<double>& v, const std::string& name) {
    if (!v.empty() && static_cast<int>(v.size()) != p.octaves) {
      return absl::InvalidArgumentError(absl::StrCat(name, " has ", v.size(),
                                                     " entries; it must be empty or have one "
                                                     "per octave (",
                                                     p.octaves, ")"));
    }
    for (size_t i = 0; i < v.size(); ++i) {
      EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(name, "[", i, "]"), v[i], 0, 100));
    }
    return absl::OkStatus();
  };
  EDDY_RETURN_IF_ERROR(check_per_band(p.band_weights, prefix + "band_weights"));
  const TurbulenceRegion& r = p.region;
  if (r.enabled) {
    const std::string rp = prefix + "region.";
    for (int k = 0; k < 3; ++k) {
      EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(rp, "center[", k, "]"), r.center[k], -1e6, 1e6));
    }
    EDDY_RETURN_IF_ERROR(CheckRange(rp + "radius", r.radius, 0, 1e6, Interval::kOpenClosed));
    EDDY_RETURN_IF_ERROR(
        CheckRange(rp + "falloff", r.falloff, 0, 2 * r.radius, Interval::kOpenClosed));
    EDDY_RETURN_IF_ERROR(CheckRange(rp + "gain_inside", r.gain_inside, 0, 100));
    EDDY_RETURN_IF_ERROR(check_per_band(r.band_gain, rp + "band_gain"));
  }
  return absl::OkStatus();
}

std::vector<double> BandAmplitudes(const FbmParams& p) {
  std::vector<double> a(p.octaves);
  for (int i = 0; i < p.octaves; ++i) {
    if (p.spectrum == Spectrum::kPowerLaw) {
      // Velocity band ∝ a_i f_i ∝ f_i^-p  =>  a_i ∝ (f_i / f_0)^-(p+1).
      a[i] = p.amplitude * std::pow(p.lacunarity, -(p.exponent + 1) * i);
    } else {
      a[i] = p.amplitude * std::pow(p.gain, i);
    }
  }
  return a;
}

}  // namespace eddy
