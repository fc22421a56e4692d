// SIMD kernels of the LIC streamline tracer (lic.cc): the Runge–Kutta
// stages and the end of a step for a row's live streamlines at once, in
// structure-of-arrays form. Compiled once per Highway target and dispatched
// at run time like the field kernels (server/field/simd.h chooses).
//
// Every target gives the bits of the scalar one: only correctly rounded
// operations (add, subtract, multiply, divide, square root), exact ones
// (min, max, truncation to int, float to double) and no fused multiply-add,
// in the order lic.h's definition evaluates them.
//
// Pixel space as in lic.cc: x in [0, width] left to right, y in [0, height]
// top to bottom, pixel (i, j) centred at (i + ½, j + ½). A grid value is
// read between pixel centres bilinearly, clamped at the border half-pixel:
//   x' = clamp(x − ½, 0, width − 1), i0 = ⌊x'⌋, i1 = min(i0 + 1, width − 1),
//   fx = x' − i0 (and so for y); top = a00 + fx (a10 − a00),
//   bottom = a01 + fx (a11 − a01), value = top + fy (bottom − top).

#ifndef EDDY_SERVER_ANALYSIS_LIC_KERNELS_H_
#define EDDY_SERVER_ANALYSIS_LIC_KERNELS_H_

#include <cstddef>

namespace eddy {

// The kernels work on whole blocks of lanes: every array of LicLanes holds
// RoundUpToLicBlock(n) finite values; the lanes past n are computed too
// and mean nothing.
inline constexpr size_t kLicBlock = 8;
inline constexpr size_t RoundUpToLicBlock(size_t n) {
  return (n + kLicBlock - 1) / kLicBlock * kLicBlock;
}

// A width × height grid of floats at pixel centres, row-major (row 0 at the
// top), with a number of interleaved channels per pixel that each kernel
// states. Borrowed.
struct LicGrid {
  const float* values = nullptr;
  int width = 0;
  int height = 0;
};

// The live streamlines of a row (arrays owned by the caller).
struct LicLanes {
  size_t n = 0;
  double* px = nullptr;  // position, pixel space
  double* py = nullptr;
  // The stages' signed unit directions k1..k4 (RK2 uses k1, k2).
  double* kx[4] = {};
  double* ky[4] = {};
  double* sum = nullptr;     // Σ kernel weight · noise so far
  double* weight = nullptr;  // Σ kernel weight so far
  double* live = nullptr;    // 1 while the streamline goes on, else 0
};

// Stage `stage` (0..3) of a step where the pixel-space velocities q at the
// stage points are known (the exact field, pixel centres): k[stage] =
// sign · q / |q| with |q| = sqrt(qx² + qy²), where |q| is > 0 and finite;
// elsewhere k[stage] = 0 and live = 0. qx and qy hold RoundUpToLicBlock(n)
// finite values.
void LicDirections(const double* qx, const double* qy, int stage, double sign, LicLanes* lanes);

// Stage `stage` (0..3) on the field sampled at pixel centres: the stage
// point a = p + c · k[stage − 1] (a = p for stage 0), q = the bilinear
// value of `velocity` (2 channels: q.x, q.y in pixel space) at a, then
// k[stage] and live as LicDirections.
void LicSampledStage(const LicGrid& velocity, int stage, double c, double sign, LicLanes* lanes);

// The end of a step of arc length h: p += h · k2 (RK2), or p += (h / 6) ·
// (k1 + 2 k2 + 2 k3 + k4) (RK4); live = 0 where p left [0, width] ×
// [0, height]; where still live, sum += kernel_weight · (the bilinear value
// of `noise`, 1 channel, at p) and weight += kernel_weight.
void LicAdvance(const LicGrid& noise, bool rk4, double h, double kernel_weight, LicLanes* lanes);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_LIC_KERNELS_H_
