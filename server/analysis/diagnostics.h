// Field diagnostics: how divergence-free a velocity field really is, and how
// the velocity of a curl-noise field is distributed over its bands.
//
//   MeasureDivergence  statistics of |∇·v| over a box, from the analytic
//                      Jacobian (its trace) and from central differences,
//                      absolute and relative to the size of the Jacobian.
//   MeasureBandRms     RMS speed of each band of a curl-noise field alone,
//                      with the ratio between consecutive bands and the
//                      ratio the spectrum predicts.
//
// Both sample the same deterministic points (SampleRegion). Pure
// computation: no I/O, no threads; reentrant.
//
// Example:
//   CurlNoise3<double> field(params);
//   DivergenceParams d;
//   d.region.samples = 4096;
//   absl::StatusOr<DivergenceStats> s = MeasureDivergence(field, d);
//   // 4 octaves at f_0 = 1: s->analytic_relative.max ~ 1e-16 (rounding),
//   // s->finite_difference_relative.max ~ 1e-5 (truncation, h = 1e-4)

#ifndef EDDY_SERVER_ANALYSIS_DIAGNOSTICS_H_
#define EDDY_SERVER_ANALYSIS_DIAGNOSTICS_H_

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/field/curl.h"
#include "server/field/field.h"

namespace eddy {

// SampleRegion: `samples` points drawn uniformly from the box [lo, hi] (2D
// fields use the x and y entries only). Point i takes D consecutive draws
// u_k = SplitMix64(seed).NextDouble() (the generator is not reseeded between
// points), x_k = lo_k + (hi_k − lo_k) u_k, k = 0..D−1 in order, so any
// client can reproduce the points.
struct SampleRegion {
  std::array<double, 3> lo = {-1, -1, -1};  // world units, each |.| <= 1e6
  std::array<double, 3> hi = {1, 1, 1};     // world units, each > lo and <= 1e6
  int samples = 4096;                       // [1, kMaxDiagnosticSamples]
  uint64_t seed = 0;                        // any value
  double time = 0;                          // t passed to the field, seconds; finite
};

inline constexpr int kMaxDiagnosticSamples = 1 << 24;

// OK, or INVALID_ARGUMENT naming the field (with `prefix`), its value and
// the allowed range. Checks the first `dimension` (2 or 3) axes.
absl::Status ValidateSampleRegion(const SampleRegion& region, int dimension,
                                  const std::string& prefix = "region.");

// The sample points of `region`, row-major: point i is
// points[D*i .. D*i + D−1]. REQUIRES: ValidateSampleRegion(region, D).ok().
template <int D>
std::vector<double> SamplePoints(const SampleRegion& region);

struct DivergenceParams {
  SampleRegion region;
  // h of the central differences ∂v/∂x_k ≈ (v(x + h e_k) − v(x − h e_k))/2h,
  // world units, (0, 1e3]. Their error is O(h² |∂³v|) from truncation plus
  // O(ε |v| / h) from rounding; for noise of top frequency f (cells per
  // unit) the relative truncation error is about (h f)², so the default
  // suits f up to ~100. Choose h ≈ 1e-4 / f for finer noise.
  double fd_step = 1e-4;
};

// OK, or INVALID_ARGUMENT naming the field, value and range ("region.samples",
// "fd_step", ...).
absl::Status ValidateDivergenceParams(const DivergenceParams& params, int dimension);

// Maximum, root mean square and mean of a non-negative quantity over the
// samples it was measured at.
struct AbsStats {
  double max = 0;
  double rms = 0;
  double mean = 0;
};

// What MeasureDivergence reports. Divergence is in 1/s; relative values are
// dimensionless: |div| / |J|_F, the Frobenius norm of the same Jacobian (the
// analytic one for the analytic divergence, the finite-difference one for
// the finite-difference divergence). For a divergence-free field the
// analytic relative values are rounding (~1e-16) and the finite-difference
// ones are the truncation error of the differences.
struct DivergenceStats {
  int64_t samples = 0;
  AbsStats analytic;                    // |tr J|, J = VelocityJacobian
  AbsStats analytic_relative;           // |tr J| / |J|_F
  AbsStats finite_difference;           // |Σ_k (v_k(x + h e_k) − v_k(x − h e_k)) / 2h|
  AbsStats finite_difference_relative;  // / |J_fd|_F
  // Relative statistics skip points where that Jacobian is exactly zero
  // (e.g. a uniform field); these count the points that were used.
  int64_t analytic_relative_samples = 0;
  int64_t finite_difference_relative_samples = 0;
  double rms_speed = 0;          // sqrt(mean |v|²), world units/s
  double rms_jacobian_norm = 0;  // sqrt(mean |J|_F²) of the analytic Jacobian, 1/s
};

// MeasureDivergence validates `params` (INVALID_ARGUMENT), then evaluates
// `field` at every sample point: its Jacobian once and its velocity at 2D
// offset points. `should_cancel` (may be null) is polled every 1024 samples;
// when it returns true the result is CANCELLED. Sums run in sample order.
absl::StatusOr<DivergenceStats> MeasureDivergence(
    const VelocityField<double, 3>& field, const DivergenceParams& params,
    const std::function<bool()>& should_cancel = nullptr);
absl::StatusOr<DivergenceStats> MeasureDivergence(
    const VelocityField<double, 2>& field, const DivergenceParams& params,
    const std::function<bool()>& should_cancel = nullptr);

// One band of a curl-noise field, evaluated alone (CurlNoiseParams::only_band).
struct BandRms {
  int band = 0;
  double frequency = 0;  // f_i = f_0 lacunarity^i, cells per world unit
  double rms_speed = 0;  // sqrt(mean |v_i|²) over the region, world units/s
  // rms_speed / previous band's rms_speed; NaN for band 0 (or a zero
  // previous band).
  double ratio = std::numeric_limits<double>::quiet_NaN();
  // The ratio the spectrum predicts: a band's velocity scales as a_i f_i,
  // so kPowerLaw gives lacunarity^−exponent and kGain gives gain·lacunarity,
  // times c_i / c_{i−1} for band_weights. The turbulence region and
  // obstacles are not accounted for. NaN for band 0.
  double expected_ratio = std::numeric_limits<double>::quiet_NaN();
};

// MeasureBandRms validates `params` for `dimension` (2 or 3) and `region`
// (INVALID_ARGUMENT naming "curl..." or "region..." fields), then measures
// each band of CurlNoise2/3<double>(params) at the region's points (the
// same points for every band). params.only_band is ignored. The estimate
// converges when the region spans many lattice cells of band 0 (e.g. a box
// of side 16 / f_0 and a few thousand samples give ~1% accuracy).
// `should_cancel` (may be null) is polled every 1024 samples; CANCELLED when
// it returns true.
absl::StatusOr<std::vector<BandRms>> MeasureBandRms(
    const CurlNoiseParams& params, int dimension, const SampleRegion& region,
    const std::function<bool()>& should_cancel = nullptr);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_DIAGNOSTICS_H_
