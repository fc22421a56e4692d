// Line integral convolution (Cabral & Leedom, "Imaging Vector Fields Using
// Line Integral Convolution", SIGGRAPH 1993): a grayscale picture of a 2D
// velocity field (or of a planar slice of a 3D one) made by smearing white
// noise along streamlines, so that streaks follow the flow.
//
// For each pixel centre p the streamline of the *normalised* field (unit
// speed in pixel space, so arc length is measured in pixels) is traced
// forwards and backwards for `half_length` pixels with fixed steps; the
// pixel's value is the kernel-weighted mean of the noise texture at the
// centre and at every step point:
//   I(p) = Σ_s k(s) N(σ(s)) / Σ_s k(s),  s = 0, ±step, ±2 step, ..., |s| <= L.
// A trace stops early where it leaves the image or where the velocity is
// zero or non-finite (a zero-velocity pixel keeps its own noise value).
//
// Image layout: row-major, width × height, row 0 at the *top* (y = max[1]);
// pixel (i, j) (column i, row j) has its centre at world
//   x = min[0] + (i + 0.5) (max[0] − min[0]) / width,
//   y = max[1] − (j + 0.5) (max[1] − min[1]) / height,
// so rows can be written to a PNG in order.
//
// Noise texture: N(i, j) = SplitMix64(seed).NextDouble() drawn in row-major
// order (white noise in [0, 1)), sampled bilinearly between pixel centres
// (clamped at the border).
//
// Cost: LicSteps(params) = width·height·2·floor(L/step) steps of 2 (RK2) or
// 4 (RK4) stages; with LicFieldSampling::kPixelCentres (the default) each
// stage interpolates width·height samples of the field taken once, with
// kExact each stage evaluates the field. Pure computation: no I/O, no threads; reentrant.
// LicRenderer splits a render into phases over rows, for callers that run
// the rows on threads of their own (the service does). The streamlines'
// stages run on SIMD kernels (lic_kernels.h), the same bits on every target.
//
// Example:
//   LicParams p;
//   p.width = p.height = 512;
//   p.min = {-2, -2};
//   p.max = {2, 2};
//   absl::StatusOr<LicImage> img = RenderLic(field, p);
//   std::vector<uint8_t> gray = LicToGray8(*img);

#ifndef EDDY_SERVER_ANALYSIS_LIC_H_
#define EDDY_SERVER_ANALYSIS_LIC_H_

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/field/field.h"

namespace eddy {

enum class LicKernel {
  kBox,   // k(s) = 1
  kHann,  // k(s) = (1 + cos(π s / L)) / 2: softer streak ends
};

// Where streamlines read the field.
enum class LicFieldSampling {
  // Sampled once at every pixel centre (the field's batch kernel, one row
  // at a time) and interpolated bilinearly between centres: width·height
  // field evaluations in all, then a few operations per streamline stage.
  // The picture matches kExact to correlation > 0.99 for fields whose
  // features span several pixels (lic_test).
  kPixelCentres,
  // The field itself at every stage (Cabral & Leedom literally): the cost
  // below, in field evaluations (one batch per stage over a row's
  // streamlines).
  kExact,
};

enum class LicStepper {
  kRk2,  // midpoint rule, 2 evaluations per step
  kRk4,  // classical Runge–Kutta, 4 evaluations per step
};

// The ranges of LicParams and LicSlice (ValidateLicParams, and the
// service's RenderLic conversion).
inline constexpr int kMaxLicSize = 4096;              // pixels per side
inline constexpr double kMaxLicCoordinate = 1e6;      // |bounds|, |slice vectors|
inline constexpr double kMaxLicHalfLength = 1000;     // pixels
inline constexpr double kMaxLicStep = 100;            // pixels
inline constexpr double kMaxLicStepsPerStreak = 1e4;  // half_length / step

// The defaults are modest on purpose: a request that sets nothing costs
// 256^2 * 2 * 10 = 1.3 M steps (about a second on one core for 3D curl
// noise; see the cost formula above).
struct LicParams {
  int width = 256;   // pixels, [1, kMaxLicSize]
  int height = 256;  // pixels, [1, kMaxLicSize]
  // World bounds of the image (for a slice: plane coordinates along its two
  // axes), each finite with |.| <= kMaxLicCoordinate and min < max.
  std::array<double, 2> min = {-2, -2};
  std::array<double, 2> max = {2, 2};
  double time = 0;          // t passed to the field, seconds; finite
  double half_length = 10;  // L: trace length each way, pixels, [0, kMaxLicHalfLength]
  // Arc length per step, pixels, (0, kMaxLicStep]; L/step <= kMaxLicStepsPerStreak.
  double step = 1;
  LicStepper stepper = LicStepper::kRk4;
  LicFieldSampling field_sampling = LicFieldSampling::kPixelCentres;
  LicKernel kernel = LicKernel::kHann;
  uint64_t seed = 0;  // noise texture seed, any value
  // Contrast stretch: the convolved image (mean ≈ 0.5, but a small spread,
  // ~0.29 / sqrt(samples per streak)) is mapped affinely to mean 0.5 and
  // standard deviation `contrast_std`, then clamped to [0, 1]. 0 = keep the
  // raw convolution. [0, 0.5].
  double contrast_std = 0.15;
};

// Steps traced each way from a pixel, floor(L/step) (a step that would pass
// L by less than 1e-9 of a step counts), and the steps of a whole render,
// width·height·2·StepsEachWay. REQUIRES: ValidateLicParams(params).ok().
int StepsEachWay(const LicParams& params);
int64_t LicSteps(const LicParams& params);

// OK, or INVALID_ARGUMENT naming the field ("lic.width", "lic.max[1]", ...),
// its value and the allowed range.
absl::Status ValidateLicParams(const LicParams& params, const std::string& prefix = "lic.");

struct LicImage {
  int width = 0;
  int height = 0;
  // Row-major, row 0 at the top; each in [0, 1] (with contrast_std > 0; the
  // raw convolution lies in [0, 1) anyway).
  std::vector<float> intensity;
  // |v| at each pixel centre, world units/s (for a slice: the in-plane
  // component), same layout, for colouring by speed.
  std::vector<float> speed;
};

// RenderLic validates `params` (INVALID_ARGUMENT), then renders `field`.
// `should_cancel` (may be null) is polled before each row; CANCELLED when it
// returns true. Deterministic: the same field and params give the same bits.
absl::StatusOr<LicImage> RenderLic(const VelocityField<double, 2>& field, const LicParams& params,
                                   const std::function<bool()>& should_cancel = nullptr);

// A plane through a 3D field: plane coordinates (a, b) map to
// origin + a·u + b·v, where u = normalise(u_axis) and v = normalise(v_axis
// minus its component along u) (Gram–Schmidt). The slice velocity is the
// projection of the 3D velocity onto the plane, (v3·u, v3·v).
struct LicSlice {
  std::array<double, 3> origin = {0, 0, 0};  // world units, each |.| <= 1e6
  std::array<double, 3> u_axis = {1, 0, 0};  // non-zero, finite
  std::array<double, 3> v_axis = {0, 1, 0};  // finite, not parallel to u_axis
};

// OK, or INVALID_ARGUMENT naming the field ("slice.u_axis", ...).
absl::Status ValidateLicSlice(const LicSlice& slice, const std::string& prefix = "slice.");

// RenderLicSlice: RenderLic of the projected field on `slice`; params.min
// and params.max are plane coordinates. Validates both (INVALID_ARGUMENT).
absl::StatusOr<LicImage> RenderLicSlice(const VelocityField<double, 3>& field,
                                        const LicSlice& slice, const LicParams& params,
                                        const std::function<bool()>& should_cancel = nullptr);

// LicRenderer: RenderLic in three phases over rows of pixels, so that a
// caller can split the work across threads:
//
//   absl::StatusOr<LicRenderer> r = LicRenderer::Create(field, params);
//   r->SampleRows(0, r->height());             // 1: the field at pixel centres
//   r->TraceRows(0, r->height());              // 2: streamlines, convolution
//   LicImage image = std::move(*r).Finish();   // 3: contrast over all pixels
//
// Thread-safety: calls of one phase on disjoint row ranges may run at once
// (the field's const methods must be thread-safe, as eddy's fields are). A
// phase starts once every row of the one before is done: the caller joins
// its threads between phases (a streamline reads other rows' samples).
// Each pixel's arithmetic does not depend on the split, so the image is
// bit-identical for any bands and thread count, and equal to RenderLic's.
class LicRenderer {
 public:
  // Validates `params` (INVALID_ARGUMENT) and draws the noise texture.
  // Borrows `field`, which must outlive the renderer.
  static absl::StatusOr<LicRenderer> Create(const VelocityField<double, 2>& field,
                                            const LicParams& params);
  // The projected field on `slice` (see RenderLicSlice); validates the
  // slice, then `params`. Borrows `field`, which must outlive the renderer.
  static absl::StatusOr<LicRenderer> CreateSlice(const VelocityField<double, 3>& field,
                                                 const LicSlice& slice, const LicParams& params);

  LicRenderer(LicRenderer&&) noexcept;
  LicRenderer& operator=(LicRenderer&&) noexcept;
  ~LicRenderer();

  int height() const;
  // True where phase 1 has work (LicFieldSampling::kPixelCentres); with
  // kExact, SampleRows does nothing and the caller may skip it.
  bool samples_field() const;

  // Phase 1: samples the field at the pixel centres of rows [row_begin,
  // row_end) (the speed image too). REQUIRES: 0 <= row_begin <= row_end <=
  // height(); each row sampled once.
  void SampleRows(int row_begin, int row_end);
  // Phase 2: traces the streamlines of the pixels of rows [row_begin,
  // row_end) and convolves the noise along them. REQUIRES: every row
  // sampled (when samples_field()); the range as above; each row traced once.
  void TraceRows(int row_begin, int row_end);
  // Phase 3: the contrast stretch (global over all pixels) and the image.
  // REQUIRES: every row traced.
  LicImage Finish() &&;

 private:
  struct State;
  explicit LicRenderer(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// Intensity quantised to 8 bits, round(255 · clamp(I, 0, 1)), same layout.
std::vector<uint8_t> LicToGray8(const LicImage& image);

}  // namespace eddy

#endif  // EDDY_SERVER_ANALYSIS_LIC_H_
