// Fractional Brownian motion: sums of gradient-noise octaves ("bands").
//
// Band i = 0..n-1 has frequency f_i = f_0 * lacunarity^i and potential
// amplitude a_i, chosen by one of two laws:
//   kGain:     a_i = amplitude * gain^i.
//   kPowerLaw: a spectral law on the *velocity*: the velocity of a band is a
//              derivative of its potential, so it scales as a_i f_i. For the
//              velocity band amplitude to fall as f^-p (Kolmogorov: p = 5/6)
//              the potential bands fall as a_i = amplitude (f_i/f_0)^-(p+1).
// Each band may also carry a weight that varies smoothly in space,
//   w_i(x) = c_i * (1 + (g_i - 1) * s(x)),
// where c_i is a constant per-band weight and s(x) in [0, 1] is 1 inside a
// spherical "turbulence region" and 0 outside, blended over `falloff` with
// the quintic fade (C2). Derivatives of w_i enter every gradient by the
// product rule, so curl noise built on these bands stays exactly
// divergence-free.
//
// Band i samples the lattice at f_i x + i * kFbmOctaveShift (one shift per
// axis) so that octaves do not all vanish at the same lattice points.
// Time-varying noise adds one axis, w = t / time_scale, the same for every
// band: it is not scaled by f_i, but it is shifted like the other axes.
//
// Reproducing a field. In the evaluation type T (float or double) with
// IEEE arithmetic rounded after every operation (no fused multiply-add),
// and NoiseD the gradient noise of noise.h in D dimensions on the band's
// permutation (curl.h says which seed each potential channel uses), the
// value of an fBm at x in D = 2 or 3 dimensions is exactly:
//   per band, in double, then rounded once to T:
//     f_i = frequency * pow(lacunarity, i)
//     a_i = A_i * c_i,  A_i = amplitude * pow(gain, i)                  (kGain)
//                       A_i = amplitude * pow(lacunarity, -(exponent + 1) * i)
//                                                                    (kPowerLaw)
//     c_i = band_weights[i] (1 if empty); g_i = band_gain[i] (gain_inside if
//     empty); also the region's center and radius, and 1 / falloff
//   then in T, for bands i = 0, 1, ..., n-1 in this order:
//     q_k    = x_k * f_i + T(i) * T(kFbmOctaveShift[k])   for axes k < D
//     q_D    = w + T(i) * T(kFbmOctaveShift[D])           time only, with
//              w = t * T(1 / time_scale) (the division in double)
//     band_i = NoiseD(q) * a_i                (Noise(D+1) with the time axis)
//     band_i = band_i * (s * (g_i - 1) + 1)   only with a region
//     value  = ((0 + band_0) + band_1) + ...
//   where s = FbmRegionBlend(x): r2 = sum over k < D of (x_k - center_k)^2
//   (summed in axis order); s = 1 if r2 <= 0; else
//   u = (radius - sqrt(r2)) * (1 / falloff) + 0.5 and s = 0 if u <= 0, 1 if
//   u >= 1, QuinticFade(u) (fade.h) otherwise.
// Values are the same bits whether evaluated on plain scalars or on jets
// (to get gradients too).
// Gradients and velocities are the exact derivatives of these expressions,
// computed by the analytic kernels of noise_kernels.h or by jets (jet.h):
// they agree with any exact evaluation to rounding.

#ifndef EDDY_SERVER_FIELD_FBM_H_
#define EDDY_SERVER_FIELD_FBM_H_

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "glm/glm.hpp"
#include "server/field/fade.h"
#include "server/field/jet.h"
#include "server/field/noise.h"
#include "server/field/noise_kernels.h"
#include "server/field/permutation.h"
#include "server/util/check.h"

namespace eddy {

enum class Spectrum { kGain, kPowerLaw };

constexpr int kMaxOctaves = 12;

// A spherical (circular in 2D) region where bands are scaled by g_i.
struct TurbulenceRegion {
  bool enabled = false;
  std::array<double, 3> center = {0, 0, 0};  // world units (2D uses x, y)
  double radius = 1;                         // world units, > 0
  double falloff = 0.5;                      // width of the blend, world units, > 0
  // Multiplier g_i of band i inside the region; empty = `gain_inside` for
  // every band; otherwise one entry per octave, each in [0, 100].
  std::vector<double> band_gain;
  double gain_inside = 2;  // [0, 100]
};

struct FbmParams {
  int octaves = 4;        // number of bands, [1, kMaxOctaves]
  double frequency = 1;   // f_0, lattice cells per world unit, (0, 1e4]
  double lacunarity = 2;  // f_{i+1}/f_i, [1.01, 16]
  Spectrum spectrum = Spectrum::kGain;
  double gain = 0.5;                 // kGain: a_{i+1}/a_i, (0, 1.5]
  double exponent = 5.0 / 6.0;       // kPowerLaw: velocity ∝ f^-exponent, [-1, 4]
  double amplitude = 1;              // a_0, potential units, [0, 1e6]
  std::vector<double> band_weights;  // c_i: empty = all 1; else one per octave, [0, 100]
  TurbulenceRegion region;
  // The lattice interpolant (fade.h): kQuintic is Perlin 2002 (C2 noise);
  // kNonic gives C4 noise, so integrators keep their order on curl noise;
  // kCubic (Perlin 1985) gives C1 noise: curl-noise velocity is then only
  // C0 (its Jacobian jumps across lattice faces).
  NoiseFade fade = NoiseFade::kQuintic;
};

// OK, or INVALID_ARGUMENT naming the field, its value and the allowed range.
// `prefix` is prepended to field names (e.g. "field.fbm.").
absl::Status ValidateFbmParams(const FbmParams& params, const std::string& prefix = "");

// The potential amplitude a_i of each band (without spatial weights).
std::vector<double> BandAmplitudes(const FbmParams& params);

// Per-band constants of an fBm, converted to the evaluation type T.
template <typename T>
struct FbmBands {
  int first = 0;  // bands [first, last) are evaluated
  int last = 0;
  T frequency[kMaxOctaves];
  T amplitude[kMaxOctaves];  // a_i * c_i
  T region_gain[kMaxOctaves];
  bool region_enabled = false;
  T region_center[3];
  T region_radius = 1;
  T region_inv_falloff = 1;  // 1 / falloff, divided in double
  NoiseFade fade = NoiseFade::kQuintic;

  // REQUIRES: ValidateFbmParams(params).ok(); only_band < 0 or < octaves.
  explicit FbmBands(const FbmParams& params, int only_band = -1) {
    EDDY_DCHECK_LT(only_band, params.octaves);
    const std::vector<double> a = BandAmplitudes(params);
    for (int i = 0; i < params.octaves; ++i) {
      frequency[i] = static_cast<T>(params.frequency * std::pow(params.lacunarity, i));
      const double c = params.band_weights.empty() ? 1.0 : params.band_weights[i];
      amplitude[i] = static_cast<T>(a[i] * c);
      const auto& r = params.region;
      region_gain[i] = static_cast<T>(r.band_gain.empty() ? r.gain_inside : r.band_gain[i]);
    }
    first = only_band < 0 ? 0 : only_band;
    last = only_band < 0 ? params.octaves : only_band + 1;
    region_enabled = params.region.enabled;
    fade = params.fade;
    for (int k = 0; k < 3; ++k) region_center[k] = static_cast<T>(params.region.center[k]);
    region_radius = static_cast<T>(params.region.radius);
    region_inv_falloff = static_cast<T>(1 / params.region.falloff);
  }
};

// kFbmOctaveShift: the lattice shift of band i along axis k is
// i * kFbmOctaveShift[k], for the axes x, y, z and then the time (or
// fourth) axis; in 2D the time axis takes entry 2. The entries are 1/pi,
// the Euler-Mascheroni constant, 1/sqrt(2) and sqrt(5) - 2, each the
// nearest double (irrational, so octaves never line up).
constexpr double kFbmOctaveShift[4] = {0.3183098861837907, 0.5772156649015329, 0.7071067811865476,
                                       0.2360679774997897};

// FbmRegionBlend: the region weight s(x) over scalar S: 1 inside the
// region, 0 outside, the quintic fade across the falloff (formula above).
template <typename S, int D, typename T>
inline S FbmRegionBlend(const FbmBands<T>& b, const std::array<S, D>& x) {
  S r2(T(0));
  for (int k = 0; k < D; ++k) {
    const S dx = x[k] - b.region_center[k];
    r2 += dx * dx;
  }
  // At the exact centre |x - c| has no derivative, but s is flat there
  // whenever radius > falloff / 2 (validated), so any gradient is right.
  if (ValueOf(r2) <= T(0)) return S(T(1));
  // A product, not a quotient: jets divide by a scalar through its
  // reciprocal, so this keeps their values equal to plain ones bit for bit.
  const S s = (b.region_radius - Sqrt(r2)) * b.region_inv_falloff + T(0.5);
  if (ValueOf(s) <= T(0)) return S(T(0));
  if (ValueOf(s) >= T(1)) return S(T(1));
  return Fade(NoiseFade::kQuintic, s);
}

// FbmNoise: sum_i w_i(x) a_i N(f_i x + shift_i [, w]) over scalar S (plain
// or Jet in the D spatial variables). `time_coord` is the extra noise axis
// (w = t / time_scale) when `has_time`.
template <int D, typename S, typename T>
S FbmNoise(const FbmBands<T>& bands, const Permutation& p, const std::array<S, D>& x, bool has_time,
           T time_coord) {
  const S blend = bands.region_enabled ? FbmRegionBlend<S, D>(bands, x) : S(T(0));
  S sum(T(0));
  for (int i = bands.first; i < bands.last; ++i) {
    const T shift = static_cast<T>(i);
    S band;
    if (has_time) {
      std::array<S, D + 1> q;
      for (int k = 0; k < D; ++k) q[k] = x[k] * bands.frequency[i] + shift * T(kFbmOctaveShift[k]);
      q[D] = S(time_coord + shift * T(kFbmOctaveShift[D]));
      band = Noise<D + 1>(p, q, bands.fade);
    } else {
      std::array<S, D> q;
      for (int k = 0; k < D; ++k) q[k] = x[k] * bands.frequency[i] + shift * T(kFbmOctaveShift[k]);
      band = Noise<D>(p, q, bands.fade);
    }
    band *= bands.amplitude[i];
    if (bands.region_enabled) band = band * (blend * (bands.region_gain[i] - T(1)) + T(1));
    sum += band;
  }
  return sum;
}

// FbmNoise4: fBm of 4D noise in which the fourth coordinate is scaled by
// each band's frequency like the spatial ones (SampleNoise of 4D fBm; a
// curl-noise field's time axis is not scaled, see FbmNoise):
//   sum_i w_i(x) a_i Noise4(f_i x + i * kFbmOctaveShift): all four axes are
//   scaled by f_i and shifted by kFbmOctaveShift[k],
// with the turbulence region acting on (x[0], x[1], x[2]).
template <typename S, typename T>
S FbmNoise4(const FbmBands<T>& bands, const Permutation& p, const std::array<S, 4>& x) {
  const std::array<S, 3> spatial = {x[0], x[1], x[2]};
  const S blend = bands.region_enabled ? FbmRegionBlend<S, 3>(bands, spatial) : S(T(0));
  S sum(T(0));
  for (int i = bands.first; i < bands.last; ++i) {
    const T shift = static_cast<T>(i);
    std::array<S, 4> q;
    for (int k = 0; k < 4; ++k) q[k] = x[k] * bands.frequency[i] + shift * T(kFbmOctaveShift[k]);
    S band = Noise<4>(p, q, bands.fade);
    band *= bands.amplitude[i];
    if (bands.region_enabled) band = band * (blend * (bands.region_gain[i] - T(1)) + T(1));
    sum += band;
  }
  return sum;
}

// FbmGradient3: the scalar point kernel of steady 3D fBm, the reference of
// the SIMD kernels (fbm_kernels.h), which equal it bit for bit on every
// target. Evaluates C channels (one permutation each) at x, sharing every
// octave's lattice set-up across channels: value[c] and gradient[c] receive
// channel c. Equals FbmNoise on Jet1<T, 3> to rounding.
template <typename T, int C>
inline void FbmGradient3(const FbmBands<T>& bands, const Permutation* const (&perms)[C],
                         const glm::vec<3, T>& x, T (&value)[C], glm::vec<3, T> (&gradient)[C]) {
  using V = glm::vec<3, T>;
  for (int c = 0; c < C; ++c) value[c] = T(0), gradient[c] = V(T(0));
  Jet1<T, 3> blend(T(0));
  if (bands.region_enabled) {
    const std::array<Jet1<T, 3>, 3> xj = {
        Jet1<T, 3>::Variable(x.x, 0), Jet1<T, 3>::Variable(x.y, 1), Jet1<T, 3>::Variable(x.z, 2)};
    blend = FbmRegionBlend<Jet1<T, 3>, 3>(bands, xj);
  }
  const V blend_grad(blend.d[0], blend.d[1], blend.d[2]);
  for (int i = bands.first; i < bands.last; ++i) {
    const T shift = static_cast<T>(i);
    const T f = bands.frequency[i];
    const V q(x.x * f + shift * T(kFbmOctaveShift[0]), x.y * f + shift * T(kFbmOctaveShift[1]),
              x.z * f + shift * T(kFbmOctaveShift[2]));
    const Noise3Cell<T> cell(q, bands.fade);
    // Band weight w = a (1 + (g - 1) s(x)) and its gradient a (g - 1) ∇s;
    // the value is (n a) (s (g - 1) + 1), as FbmNoise computes it.
    const T a = bands.amplitude[i];
    T w = a, s1 = T(1);
    V dw(T(0));
    if (bands.region_enabled) {
      const T g1 = bands.region_gain[i] - T(1);
      s1 = blend.v * g1 + T(1);
      w = a * s1;
      dw = blend_grad * (a * g1);
    }
    const T wf = w * f;
    for (int c = 0; c < C; ++c) {
      V g;
      const T n = Noise3Gradient(*perms[c], cell, &g);
      value[c] += bands.region_enabled ? n * a * s1 : a * n;
      gradient[c] += g * wf;
      if (bands.region_enabled) gradient[c] += dw * n;
    }
  }
}

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_FBM_H_
