#include "server/analysis/lic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "server/util/check.h"
#include "server/util/rng.h"
#include "server/util/status.h"

namespace eddy {
namespace {

constexpr double kPi = 3.14159265358979323846;

using Vec2 = glm::dvec2;
using Vec3 = glm::dvec3;

// The projection of a 3D field onto a plane (see LicSlice), itself a 2D
// field. Borrows `field`, which must outlive it.
class SliceField final : public VelocityField<double, 2> {
 public:
  SliceField(const VelocityField<double, 3>& field, const Vec3& origin, const Vec3& u,
             const Vec3& v)
      : field_(field), origin_(origin), u_(u), v_(v) {}

  Vec2 Velocity(const Vec2& x, double t) const override {
    const Vec3 w = field_.Velocity(origin_ + x.x * u_ + x.y * v_, t);
    return Vec2(glm::dot(w, u_), glm::dot(w, v_));
  }
  // J2 = Pᵀ J3 P with P = [u v]: column j is the plane projection of J3·axis_j.
  Vec2 VelocityJacobian(const Vec2& x, double t, glm::dmat2* jacobian) const override {
    glm::dmat3 j3;
    const Vec3 w = field_.VelocityJacobian(origin_ + x.x * u_ + x.y * v_, t, &j3);
    const Vec3 c0 = j3 * u_, c1 = j3 * v_;
    (*jacobian)[0] = Vec2(glm::dot(c0, u_), glm::dot(c0, v_));
    (*jacobian)[1] = Vec2(glm::dot(c1, u_), glm::dot(c1, v_));
    return Vec2(glm::dot(w, u_), glm::dot(w, v_));
  }
  // The 3D field's batch kernel on the plane's points, then the projection.
  void VelocityBatch(const ConstSoaView<double, 2>& x, double t,
                     const SoaView<double, 2>& v) const override {
    const size_t n = x.size;
    std::array<std::vector<double>, 3> p3, v3;
    for (int k = 0; k < 3; ++k) {
      p3[k].resize(n);
      v3[k].resize(n);
    }
    for (size_t i = 0; i < n; ++i) {
      const Vec3 p = origin_ + x.axis[0][i] * u_ + x.axis[1][i] * v_;
      for (int k = 0; k < 3; ++k) p3[k][i] = p[k];
    }
    ConstSoaView<double, 3> in;
    SoaView<double, 3> out;
    in.size = out.size = n;
    for (int k = 0; k < 3; ++k) {
      in.axis[k] = p3[k].data();
      out.axis[k] = v3[k].data();
    }
    field_.VelocityBatch(in, t, out);
    for (size_t i = 0; i < n; ++i) {
      const Vec3 w(v3[0][i], v3[1][i], v3[2][i]);
      v.axis[0][i] = glm::dot(w, u_);
      v.axis[1][i] = glm::dot(w, v_);
    }
  }
  bool TimeDependent() const override { return field_.TimeDependent(); }

 private:
  const VelocityField<double, 3>& field_;
  Vec3 origin_, u_, v_;
};

// The four pixel centres around pixel-space point p and the weights between
// them, for bilinear sampling of a width x height grid of centre values
// (clamped at the border half-pixel).
struct BilinearCell {
  BilinearCell(const Vec2& p, int width, int height) {
    const double x = std::clamp(p.x - 0.5, 0.0, static_cast<double>(width - 1));
    const double y = std::clamp(p.y - 0.5, 0.0, static_cast<double>(height - 1));
    i0 = static_cast<int>(x);
    j0 = static_cast<int>(y);
    i1 = std::min(i0 + 1, width - 1);
    j1 = std::min(j0 + 1, height - 1);
    fx = x - i0;
    fy = y - j0;
  }
  // Bilinear of the four values at (i0, j0), (i1, j0), (i0, j1), (i1, j1).
  double Lerp(double a00, double a10, double a01, double a11) const {
    const double top = a00 + fx * (a10 - a00);
    const double bottom = a01 + fx * (a11 - a01);
    return top + fy * (bottom - top);
  }
  int i0, j0, i1, j1;
  double fx, fy;
};

// White noise in [0, 1), sampled bilinearly between pixel centres.
class NoiseTexture {
 public:
  NoiseTexture(int width, int height, uint64_t seed)
      : width_(width), height_(height), texel_(static_cast<size_t>(width) * height) {
    SplitMix64 rng(seed);
    for (float& t : texel_) t = static_cast<float>(rng.NextDouble());
  }

  double Sample(const Vec2& p) const {
    const BilinearCell c(p, width_, height_);
    return c.Lerp(At(c.i0, c.j0), At(c.i1, c.j0), At(c.i0, c.j1), At(c.i1, c.j1));
  }

 private:
  double At(int i, int j) const { return texel_[static_cast<size_t>(j) * width_ + i]; }
  int width_, height_;
  std::vector<float> texel_;
};

// Affine map to mean 0.5 and standard deviation `target_std`, clamped to
// [0, 1]; sums in pixel order.
void StretchContrast(const std::vector<double>& raw, double target_std, std::vector<float>* out) {
  double sum = 0;
  for (double r : raw) sum += r;
  const double mean = sum / raw.size();
  double var = 0;
  for (double r : raw) var += (r - mean) * (r - mean);
  const double sd = std::sqrt(var / raw.size());
  const double scale = sd > 0 ? target_std / sd : 0;
  for (size_t i = 0; i < raw.size(); ++i) {
    (*out)[i] = static_cast<float>(std::clamp(0.5 + (raw[i] - mean) * scale, 0.0, 1.0));
  }
}

// Pixel space: p = (px, py) with px in [0, width] left to right and py in
// [0, height] top to bottom; pixel (i, j) has its centre at (i + ½, j + ½).
// World units per pixel are sx along x and sy along y (y grows upwards).
struct PixelGrid {
  explicit PixelGrid(const LicParams& params)
      : min_x(params.min[0]),
        max_y(params.max[1]),
        sx((params.max[0] - params.min[0]) / params.width),
        sy((params.max[1] - params.min[1]) / params.height) {}

  Vec2 World(const Vec2& p) const { return Vec2(min_x + p.x * sx, max_y - p.y * sy); }
  // The pixel-space velocity of world velocity v.
  Vec2 PixelVelocity(const Vec2& v) const { return Vec2(v.x / sx, -v.y / sy); }

  double min_x, max_y, sx, sy;
};

// q / |q| for a pixel-space velocity q; false where q is zero or not finite.
bool UnitPixelDirection(const Vec2& q, Vec2* d) {
  const double n = std::sqrt(q.x * q.x + q.y * q.y);
  if (!(n > 0) || !std::isfinite(n)) return false;
  *d = q / n;
  return true;
}

// The world velocities v of a batch of n world points x (the field's batch
// kernel: the same bits as Velocity per point).
void FieldBatch(const VelocityField<double, 2>& field, double t, const double* xs, const double* ys,
                size_t n, double* vx, double* vy) {
  ConstSoaView<double, 2> in;
  SoaView<double, 2> out;
  in.size = out.size = n;
  in.axis = {xs, ys};
  out.axis = {vx, vy};
  field.VelocityBatch(in, t, out);
}

// The field sampled once at every pixel centre (one batch per row) and
// interpolated bilinearly between centres in pixel space (clamped at the
// border half-pixel). It stores the pixel-space velocity (v.x / sx,
// -v.y / sy) as interleaved floats, so a stage reads two cache lines and
// needs no conversion: streamlines cost a few operations per stage instead
// of a field evaluation. The speed image keeps the exact |v| at centres.
class PixelSampledVelocity {
 public:
  PixelSampledVelocity(int width, int height)
      : width_(width), height_(height), q_(2 * static_cast<size_t>(width) * height) {}

  // Samples rows [row_begin, row_end); writes |v| at their centres to
  // speed (row-major, the whole image). Rows are independent: disjoint
  // ranges may be sampled at once.
  void SampleRows(const VelocityField<double, 2>& field, const LicParams& params,
                  const PixelGrid& grid, int row_begin, int row_end, float* speed) {
    std::vector<double> xs(width_), ys(width_), vx(width_), vy(width_);
    for (int j = row_begin; j < row_end; ++j) {
      for (int i = 0; i < width_; ++i) {
        const Vec2 x = grid.World(Vec2(i + 0.5, j + 0.5));
        xs[i] = x.x;
        ys[i] = x.y;
      }
      FieldBatch(field, params.time, xs.data(), ys.data(), width_, vx.data(), vy.data());
      const size_t row = static_cast<size_t>(j) * width_;
      for (int i = 0; i < width_; ++i) {
        const Vec2 q = grid.PixelVelocity(Vec2(vx[i], vy[i]));
        q_[2 * (row + i)] = static_cast<float>(q.x);
        q_[2 * (row + i) + 1] = static_cast<float>(q.y);
        speed[row + i] = static_cast<float>(std::sqrt(vx[i] * vx[i] + vy[i] * vy[i]));
      }
    }
  }

  // The pixel-space velocity at pixel centre (i, j).
  Vec2 AtCentre(int i, int j) const {
    const size_t k = 2 * (static_cast<size_t>(j) * width_ + i);
    return Vec2(q_[k], q_[k + 1]);
  }

  // Bilinear between pixel centres at pixel-space point p.
  Vec2 At(const Vec2& p) const {
    const BilinearCell c(p, width_, height_);
    const float* a00 = &q_[2 * (static_cast<size_t>(c.j0) * width_ + c.i0)];
    const float* a10 = &q_[2 * (static_cast<size_t>(c.j0) * width_ + c.i1)];
    const float* a01 = &q_[2 * (static_cast<size_t>(c.j1) * width_ + c.i0)];
    const float* a11 = &q_[2 * (static_cast<size_t>(c.j1) * width_ + c.i1)];
    return Vec2(c.Lerp(a00[0], a10[0], a01[0], a11[0]), c.Lerp(a00[1], a10[1], a01[1], a11[1]));
  }

 private:
  int width_, height_;
  std::vector<float> q_;  // pixel-space velocity, (x, y) per pixel
};

// Traces the streamlines of one row of pixels at a time, in lockstep stage
// by stage: each Runge–Kutta stage runs over every live pixel of the row
// before the next stage starts, so the loop iterations are independent
// (they pipeline, and the exact field gets one batch per stage). Per pixel
// the operations and their order are those of tracing it alone: the
// forward streak summed onto the centre, then the backward one. Holds the
// scratch of a row: one tracer per thread.
class LicTracer {
 public:
  // `sampled` (null for LicFieldSampling::kExact) replaces the field
  // between pixel centres. Borrows every argument.
  LicTracer(const VelocityField<double, 2>& field, const LicParams& params, const PixelGrid& grid,
            const PixelSampledVelocity* sampled, const NoiseTexture& noise,
            const std::vector<double>& weights)
      : field_(field),
        params_(params),
        grid_(grid),
        sampled_(sampled),
        noise_(noise),
        weights_(weights),
        width_(params.width),
        d0_(width_),
        p_(width_),
        k1_(width_),
        k2_(width_),
        k3_(width_),
        k4_(width_),
        moving_(width_),
        sum_(width_),
        weight_(width_),
        alive_(width_),
        points_(width_),
        dirs_(width_),
        found_(width_),
        xs_(width_),
        ys_(width_),
        vx_(width_),
        vy_(width_) {}

  // Row j: the convolution of its pixels into raw[0, width); for kExact
  // also |v| at their centres into speed[0, width) (kPixelCentres wrote it
  // while sampling).
  void TraceRow(int j, float* speed, double* raw) {
    StartAtCentres(j, speed);
    const double h = params_.step;
    const int steps = static_cast<int>(weights_.size()) - 1;
    for (double sign : {1.0, -1.0}) {
      int n = 0;  // live pixels, alive_[0, n)
      for (int i = 0; i < width_; ++i) {
        if (!moving_[i]) continue;
        p_[i] = Vec2(i + 0.5, j + 0.5);
        k1_[i] = sign * d0_[i];
        alive_[n++] = i;
      }
      for (int k = 1; k <= steps && n > 0; ++k) {
        // One step of arc length h along the signed direction; a pixel
        // whose stage has no direction stops there, unmoved.
        if (k > 1) n = Stage(n, nullptr, 0, sign, k1_.data());
        n = Stage(n, k1_.data(), 0.5 * h, sign, k2_.data());
        if (params_.stepper == LicStepper::kRk2) {
          for (int t = 0; t < n; ++t) p_[alive_[t]] += h * k2_[alive_[t]];
        } else {
          n = Stage(n, k2_.data(), 0.5 * h, sign, k3_.data());
          n = Stage(n, k3_.data(), h, sign, k4_.data());
          for (int t = 0; t < n; ++t) {
            const int i = alive_[t];
            p_[i] += (h / 6) * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
          }
        }
        // Those still inside the image add their noise sample.
        int live = 0;
        for (int t = 0; t < n; ++t) {
          const int i = alive_[t];
          const Vec2& q = p_[i];
          if (!(q.x >= 0 && q.x <= width_ && q.y >= 0 && q.y <= params_.height)) continue;
          sum_[i] += weights_[k] * noise_.Sample(q);
          weight_[i] += weights_[k];
          alive_[live++] = i;
        }
        n = live;
      }
    }
    for (int i = 0; i < width_; ++i) raw[i] = sum_[i] / weight_[i];
  }

 private:
  // The direction at each centre of row j (d0_, moving_) and the centre's
  // term of the convolution (sum_, weight_).
  void StartAtCentres(int j, float* speed) {
    if (sampled_ != nullptr) {
      for (int i = 0; i < width_; ++i) {
        moving_[i] = UnitPixelDirection(sampled_->AtCentre(i, j), &d0_[i]);
      }
    } else {
      for (int i = 0; i < width_; ++i) {
        const Vec2 x = grid_.World(Vec2(i + 0.5, j + 0.5));
        xs_[i] = x.x;
        ys_[i] = x.y;
      }
      FieldBatch(field_, params_.time, xs_.data(), ys_.data(), width_, vx_.data(), vy_.data());
      for (int i = 0; i < width_; ++i) {
        speed[i] = static_cast<float>(std::sqrt(vx_[i] * vx_[i] + vy_[i] * vy_[i]));
        moving_[i] = UnitPixelDirection(grid_.PixelVelocity(Vec2(vx_[i], vy_[i])), &d0_[i]);
      }
    }
    for (int i = 0; i < width_; ++i) {
      sum_[i] = weights_[0] * noise_.Sample(Vec2(i + 0.5, j + 0.5));
      weight_[i] = weights_[0];
    }
  }

  // One stage for the live pixels alive_[0, n): out[i] = sign · the
  // direction at p_[i] + c · k[i] (at p_[i] itself when k is null). Pixels
  // with no direction there leave alive_ (which keeps its order); returns
  // how many remain.
  int Stage(int n, const Vec2* k, double c, double sign, Vec2* out) {
    for (int t = 0; t < n; ++t) {
      const int i = alive_[t];
      points_[t] = k == nullptr ? p_[i] : p_[i] + c * k[i];
    }
    Directions(n);
    int live = 0;
    for (int t = 0; t < n; ++t) {
      const int i = alive_[t];
      out[i] = dirs_[t] * sign;
      alive_[live] = i;
      live += found_[t];
    }
    return live;
  }

  // The unit directions at points_[0, n) in pixel space into dirs_, and
  // whether there is one (found_).
  void Directions(int n) {
    if (sampled_ != nullptr) {
      for (int t = 0; t < n; ++t)
        found_[t] = UnitPixelDirection(sampled_->At(points_[t]), &dirs_[t]);
      return;
    }
    for (int t = 0; t < n; ++t) {
      const Vec2 x = grid_.World(points_[t]);
      xs_[t] = x.x;
      ys_[t] = x.y;
    }
    FieldBatch(field_, params_.time, xs_.data(), ys_.data(), n, vx_.data(), vy_.data());
    for (int t = 0; t < n; ++t) {
      found_[t] = UnitPixelDirection(grid_.PixelVelocity(Vec2(vx_[t], vy_[t])), &dirs_[t]);
    }
  }

  const VelocityField<double, 2>& field_;
  const LicParams& params_;
  const PixelGrid& grid_;
  const PixelSampledVelocity* sampled_;
  const NoiseTexture& noise_;
  const std::vector<double>& weights_;  // k(k · step), k = 0..steps each way
  const int width_;
  // Per pixel of the row: the centre's direction, the position and the
  // stages' directions, whether it moves at all, the convolution sums.
  std::vector<Vec2> d0_, p_, k1_, k2_, k3_, k4_;
  std::vector<char> moving_;
  std::vector<double> sum_, weight_;
  // Per live pixel, in alive_ order: its index, a stage's point and
  // direction, whether it has one; world points and velocities (kExact).
  std::vector<int> alive_;
  std::vector<Vec2> points_, dirs_;
  std::vector<char> found_;
  std::vector<double> xs_, ys_, vx_, vy_;
};

// The Hann or box kernel's weights k(k · step) for k = 0..StepsEachWay,
// the same for every pixel.
std::vector<double> KernelWeights(const LicParams& params) {
  const double length = params.half_length;
  auto kernel = [&](double s) {
    if (params.kernel == LicKernel::kBox || length <= 0) return 1.0;
    return 0.5 * (1 + std::cos(kPi * s / length));
  };
  std::vector<double> weights(static_cast<size_t>(StepsEachWay(params)) + 1);
  for (size_t k = 0; k < weights.size(); ++k) weights[k] = kernel(k * params.step);
  return weights;
}

// RenderLic's rows one at a time, polling should_cancel before each.
absl::StatusOr<LicImage> RenderRows(LicRenderer renderer,
                                    const std::function<bool()>& should_cancel) {
  const int h = renderer.height();
  auto cancelled = [&] { return should_cancel != nullptr && should_cancel(); };
  if (renderer.samples_field()) {
    for (int j = 0; j < h; ++j) {
      if (cancelled()) return absl::CancelledError("LIC cancelled while sampling the field");
      renderer.SampleRows(j, j + 1);
    }
  }
  for (int j = 0; j < h; ++j) {
    if (cancelled()) {
      return absl::CancelledError(absl::StrCat("LIC cancelled at row ", j, " of ", h));
    }
    renderer.TraceRows(j, j + 1);
  }
  return std::move(renderer).Finish();
}
}  // namespace

int StepsEachWay(const LicParams& params) {
  return static_cast<int>(std::floor(params.half_length / params.step + 1e-9));
}

int64_t LicSteps(const LicParams& p) { return int64_t{p.width} * p.height * 2 * StepsEachWay(p); }

absl::Status ValidateLicParams(const LicParams& p, const std::string& prefix) {
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "width", p.width, 1, kMaxLicSize));
  EDDY_RETURN_IF_ERROR(CheckIntRange(prefix + "height", p.height, 1, kMaxLicSize));
  for (int k = 0; k < 2; ++k) {
    const std::string lo = absl::StrCat(prefix, "min[", k, "]");
    const std::string hi = absl::StrCat(prefix, "max[", k, "]");
    EDDY_RETURN_IF_ERROR(CheckRange(lo, p.min[k], -kMaxLicCoordinate, kMaxLicCoordinate));
    EDDY_RETURN_IF_ERROR(CheckRange(hi, p.max[k], -kMaxLicCoordinate, kMaxLicCoordinate));
    if (!(p.max[k] > p.min[k])) {
      return absl::InvalidArgumentError(
          absl::StrCat(hi, " = ", p.max[k], " must be > ", lo, " = ", p.min[k]));
    }
  }
  if (!std::isfinite(p.time)) {
    return absl::InvalidArgumentError(absl::StrCat(prefix, "time = ", p.time, " must be finite"));
  }
  EDDY_RETURN_IF_ERROR(CheckRange(prefix + "half_length", p.half_length, 0, kMaxLicHalfLength));
  EDDY_RETURN_IF_ERROR(CheckRange(prefix + "step", p.step, 0, kMaxLicStep, Interval::kOpenClosed));
  EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(prefix, "half_length / ", prefix, "step"),
                                  p.half_length / p.step, 0, kMaxLicStepsPerStreak));
  if (p.stepper != LicStepper::kRk2 && p.stepper != LicStepper::kRk4) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "stepper = ", static_cast<int>(p.stepper), " is unknown"));
  }
  if (p.kernel != LicKernel::kBox && p.kernel != LicKernel::kHann) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "kernel = ", static_cast<int>(p.kernel), " is unknown"));
  }
  EDDY_RETURN_IF_ERROR(CheckRange(prefix + "contrast_std", p.contrast_std, 0, 0.5));
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// LicRenderer

struct LicRenderer::State {
  State(const VelocityField<double, 2>& field, const LicParams& params,
        std::unique_ptr<const VelocityField<double, 2>> owned)
      : owned_field(std::move(owned)),
        field(field),
        params(params),
        grid(params),
        weights(KernelWeights(params)),
        noise(params.width, params.height, params.seed),
        raw(static_cast<size_t>(params.width) * params.height) {
    if (params.field_sampling == LicFieldSampling::kPixelCentres) {
      sampled = std::make_unique<PixelSampledVelocity>(params.width, params.height);
    }
    image.width = params.width;
    image.height = params.height;
    image.intensity.resize(raw.size());
    image.speed.resize(raw.size());
  }

  std::unique_ptr<const VelocityField<double, 2>> owned_field;  // CreateSlice's projection
  const VelocityField<double, 2>& field;
  const LicParams params;
  const PixelGrid grid;
  const std::vector<double> weights;
  const NoiseTexture noise;
  std::unique_ptr<PixelSampledVelocity> sampled;  // kPixelCentres only
  std::vector<double> raw;                        // the convolution, before the stretch
  LicImage image;                                 // intensity filled by Finish
};

LicRenderer::LicRenderer(std::unique_ptr<State> state) : state_(std::move(state)) {}
LicRenderer::LicRenderer(LicRenderer&&) noexcept = default;
LicRenderer& LicRenderer::operator=(LicRenderer&&) noexcept = default;
LicRenderer::~LicRenderer() = default;

absl::StatusOr<LicRenderer> LicRenderer::Create(const VelocityField<double, 2>& field,
                                                const LicParams& params) {
  EDDY_RETURN_IF_ERROR(ValidateLicParams(params));
  return LicRenderer(std::make_unique<State>(field, params, nullptr));
}

absl::StatusOr<LicRenderer> LicRenderer::CreateSlice(const VelocityField<double, 3>& field,
                                                     const LicSlice& slice,
                                                     const LicParams& params) {
  EDDY_RETURN_IF_ERROR(ValidateLicSlice(slice));
  EDDY_RETURN_IF_ERROR(ValidateLicParams(params));
  const Vec3 u = glm::normalize(Vec3(slice.u_axis[0], slice.u_axis[1], slice.u_axis[2]));
  Vec3 v(slice.v_axis[0], slice.v_axis[1], slice.v_axis[2]);
  v = glm::normalize(v - glm::dot(v, u) * u);
  auto plane = std::make_unique<const SliceField>(
      field, Vec3(slice.origin[0], slice.origin[1], slice.origin[2]), u, v);
  const VelocityField<double, 2>& borrowed = *plane;
  return LicRenderer(std::make_unique<State>(borrowed, params, std::move(plane)));
}

int LicRenderer::height() const { return state_->params.height; }

bool LicRenderer::samples_field() const { return state_->sampled != nullptr; }

void LicRenderer::SampleRows(int row_begin, int row_end) {
  EDDY_DCHECK_LE(0, row_begin);
  EDDY_DCHECK_LE(row_begin, row_end);
  EDDY_DCHECK_LE(row_end, height());
  State& s = *state_;
  if (s.sampled == nullptr) return;
  s.sampled->SampleRows(s.field, s.params, s.grid, row_begin, row_end, s.image.speed.data());
}

void LicRenderer::TraceRows(int row_begin, int row_end) {
  EDDY_DCHECK_LE(0, row_begin);
  EDDY_DCHECK_LE(row_begin, row_end);
  EDDY_DCHECK_LE(row_end, height());
  State& s = *state_;
  LicTracer tracer(s.field, s.params, s.grid, s.sampled.get(), s.noise, s.weights);
  const size_t w = static_cast<size_t>(s.params.width);
  for (int j = row_begin; j < row_end; ++j) {
    tracer.TraceRow(j, &s.image.speed[j * w], &s.raw[j * w]);
  }
}

LicImage LicRenderer::Finish() && {
  State& s = *state_;
  if (s.params.contrast_std > 0) {
    StretchContrast(s.raw, s.params.contrast_std, &s.image.intensity);
  } else {
    for (size_t k = 0; k < s.raw.size(); ++k) s.image.intensity[k] = static_cast<float>(s.raw[k]);
  }
  return std::move(s.image);
}

absl::StatusOr<LicImage> RenderLic(const VelocityField<double, 2>& field, const LicParams& params,
                                   const std::function<bool()>& should_cancel) {
  EDDY_ASSIGN_OR_RETURN(LicRenderer renderer, LicRenderer::Create(field, params));
  return RenderRows(std::move(renderer), should_cancel);
}

absl::Status ValidateLicSlice(const LicSlice& slice, const std::string& prefix) {
  for (int k = 0; k < 3; ++k) {
    EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(prefix, "origin[", k, "]"), slice.origin[k],
                                    -kMaxLicCoordinate, kMaxLicCoordinate));
    EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(prefix, "u_axis[", k, "]"), slice.u_axis[k],
                                    -kMaxLicCoordinate, kMaxLicCoordinate));
    EDDY_RETURN_IF_ERROR(CheckRange(absl::StrCat(prefix, "v_axis[", k, "]"), slice.v_axis[k],
                                    -kMaxLicCoordinate, kMaxLicCoordinate));
  }
  const Vec3 u(slice.u_axis[0], slice.u_axis[1], slice.u_axis[2]);
  const Vec3 v(slice.v_axis[0], slice.v_axis[1], slice.v_axis[2]);
  const double lu = glm::length(u), lv = glm::length(v);
  if (!(lu > 1e-12)) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "u_axis has length ", lu, "; it must be > 1e-12"));
  }
  // |sin| of the angle between the axes; Gram–Schmidt needs it away from 0.
  const double sine = lv > 0 ? glm::length(glm::cross(u, v)) / (lu * lv) : 0;
  if (!(sine > 1e-6)) {
    return absl::InvalidArgumentError(absl::StrCat(prefix, "v_axis is zero or parallel to ", prefix,
                                                   "u_axis (|sin angle| = ", sine,
                                                   "; it must be > 1e-6)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<LicImage> RenderLicSlice(const VelocityField<double, 3>& field,
                                        const LicSlice& slice, const LicParams& params,
                                        const std::function<bool()>& should_cancel) {
  EDDY_ASSIGN_OR_RETURN(LicRenderer renderer, LicRenderer::CreateSlice(field, slice, params));
  return RenderRows(std::move(renderer), should_cancel);
}

std::vector<uint8_t> LicToGray8(const LicImage& image) {
  std::vector<uint8_t> gray(image.intensity.size());
  for (size_t i = 0; i < gray.size(); ++i) {
    const double x = std::clamp(static_cast<double>(image.intensity[i]), 0.0, 1.0);
    gray[i] = static_cast<uint8_t>(std::lround(255 * x));
  }
  return gray;
}

}  // namespace eddy
