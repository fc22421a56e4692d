// Sampling: gradient noise (values and gradients) and velocity fields
// (velocities, Jacobians, divergence) at explicit points or on a regular
// grid, in chunks between which a long computation can be cancelled.
//
// Example (the velocity and divergence of the default field on a 64^3 grid):
//   const SampleSet grid = SampleSet::Grid(3, {64, 64, 64}, {-2, -2, -2}, {2, 2, 2});
//   std::vector<double> v(3 * grid.count), div(grid.count);
//   SampleVelocity(DefaultFieldParams(3), /*time=*/0, grid,
//                  {.velocity = v.data(), .divergence = div.data()});
//
// Layouts: sample i's outputs are contiguous (velocity: D values;
// Jacobian: D*D values, row-major, J[r*D + c] = ∂v_r/∂x_c; noise gradient:
// `dimension` values). On a grid, axis 0 varies fastest.
//
// Requests are validated at the service's edge (coordinates finite with
// |x| <= kMaxSampleCoordinate, counts >= 1, fields by ValidateFieldParams);
// these functions only check their contracts (EDDY_DCHECK).

#ifndef EDDY_SERVER_ANALYSIS_SAMPLING_H_
#define EDDY_SERVER_ANALYSIS_SAMPLING_H_

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "absl/status/status.h"
#include "server/field/fbm.h"
#include "server/field/field_params.h"

namespace eddy {

inline constexpr int kMaxSampleDimension = 4;
// |coordinate| of points and grid bounds, world units.
inline constexpr double kMaxSampleCoordinate = 1e9;
// Samples computed between two polls of should_cancel.
inline constexpr int64_t kSamplesPerPoll = 4096;

// Where to sample: `count` points of `dimension` coordinates.
struct SampleSet {
  int dimension = 0;
  int64_t count = 0;
  // Points: dimension coordinates per sample (borrowed); null for a grid.
  const double* coords = nullptr;
  // Grid: per-axis counts, first coordinate and spacing.
  std::array<uint32_t, kMaxSampleDimension> counts = {};
  std::array<double, kMaxSampleDimension> min = {}, spacing = {};

  // REQUIRES: `coords` holds count * dimension values and outlives the set.
  static SampleSet Points(int dimension, const double* coords, int64_t count);
  // counts[k] points from min[k] to max[k] inclusive (one point: at min[k]).
  // REQUIRES: 1 <= dimension <= kMaxSampleDimension, counts >= 1, and the
  // product of the counts fits an int64.
  static SampleSet Grid(int dimension, const std::array<uint32_t, kMaxSampleDimension>& counts,
                        const std::array<double, kMaxSampleDimension>& min,
                        const std::array<double, kMaxSampleDimension>& max);

  bool is_grid() const { return coords == nullptr; }
  // Writes the `dimension` coordinates of sample i. REQUIRES: 0 <= i < count.
  void Position(int64_t i, double* x) const;
};

enum class NoiseKind {
  kPerlin,  // one octave of Perlin noise at unit frequency
  kFbm,     // fBm bands (FbmParams) of Perlin noise
  // Unit frequency, no interpolation: NearestGradientNoise (noise.h), the
  // lecture's "nearest-neighbor linear gradients"; discontinuous.
  kNearestGradient,
};

struct NoiseParams {
  NoiseKind kind = NoiseKind::kPerlin;
  int dimension = 3;  // 2, 3 or 4
  uint64_t seed = 0;  // 0 = Perlin's reference permutation
  // kFbm only. In 4D every axis, the fourth too, is scaled by each band's
  // frequency (FbmNoise4); the turbulence region acts on (x, y, z).
  FbmParams fbm;
};

// OK, or INVALID_ARGUMENT naming the field ("dimension", "fbm.octaves"...).
absl::Status ValidateNoiseParams(const NoiseParams& params, const std::string& prefix = "");

// Noise values (and, if `gradients` is not null, analytic gradients) at
// every sample. Values are fbm.h's expression bit for bit (up to the sign
// of a zero); gradients are its exact derivatives, to rounding: 2D and 3D
// run the SIMD kernels of fbm_kernels.h, 4D forward-mode jets. CANCELLED if should_cancel (may be null)
// returns true; it is polled every kSamplesPerPoll samples.
// REQUIRES: ValidateNoiseParams(params).ok(), where.dimension ==
// params.dimension, `values` holds where.count values and `gradients`
// (if set) where.count * dimension.
absl::Status SampleNoise(const NoiseParams& params, const SampleSet& where, double* values,
                         double* gradients, const std::function<bool()>& should_cancel = nullptr);

// Where SampleVelocity writes; null outputs are not computed.
struct VelocityOutputs {
  double* velocity = nullptr;    // count * D values (required)
  double* jacobian = nullptr;    // count * D * D values, row-major per sample
  double* divergence = nullptr;  // count values: the trace of the Jacobian
};

// Velocity of `field` at time `time` at every sample (the field's batch
// kernel when no Jacobian is asked for; it equals the point evaluation).
// CANCELLED as for SampleNoise.
// REQUIRES: ValidateFieldParams(field).ok(), where.dimension ==
// field.dimension, out.velocity set.
absl::Status SampleVelocity(const FieldParams& field, double time, const SampleSet& where,
                            const VelocityOutputs& out,
                            const std::function<bool()>& should_cancel = nullptr);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_SAMPLING_H_
