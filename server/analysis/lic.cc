#include "server/analysis/lic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "server/analysis/lic_kernels.h"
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

// White noise in [0, 1) at pixel centres (LicAdvance samples it bilinearly
// between them).
class NoiseTexture {
 public:
  NoiseTexture(int width, int height, uint64_t seed)
      : width_(width), height_(height), texel_(static_cast<size_t>(width) * height) {
    SplitMix64 rng(seed);
    for (float& t : texel_) t = static_cast<float>(rng.NextDouble());
  }

  // The value at pixel centre (i, j): the bilinear sample there (the cell
  // weights are 0, so the lerps return the texel exactly).
  double At(int i, int j) const { return texel_[static_cast<size_t>(j) * width_ + i]; }
  LicGrid grid() const { return LicGrid{texel_.data(), width_, height_}; }

 private:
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
// interpolated bilinearly between centres in pixel space (LicSampledStage).
// It stores the pixel-space velocity (v.x / sx, -v.y / sy) as interleaved
// floats, so a stage reads two cache lines and needs no conversion:
// streamlines cost a few operations per stage instead of a field
// evaluation. The speed image keeps the exact |v| at centres.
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
  LicGrid grid() const { return LicGrid{q_.data(), width_, height_}; }

 private:
  int width_, height_;
  std::vector<float> q_;  // pixel-space velocity, (x, y) per pixel
};

// Traces the streamlines of a row of pixels at once, step by step and
// stage by stage (the kernels of lic_kernels.h run each stage over every
// live streamline of the row; with kExact each stage is one field batch).
// Per pixel the operations and their order are those of tracing it alone:
// the forward streak summed onto the centre, then the backward one; a
// streamline whose stage has no direction, or that leaves the image, stops
// before that step's sample. Holds the scratch of one row: one tracer per
// thread at a time.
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
        width_(params.width) {
    const size_t n = RoundUpToLicBlock(width_);
    for (std::vector<double>* a : {&d0x_, &d0y_, &moving_, &pixel_sum_, &pixel_weight_, &px_, &py_,
                                   &sum_, &weight_, &live_, &xs_, &ys_, &vx_, &vy_}) {
      a->assign(n, 0.0);
    }
    pixel_.assign(n, 0);
    lanes_.px = px_.data();
    lanes_.py = py_.data();
    for (int s = 0; s < 4; ++s) {
      kx_[s].assign(n, 0.0);
      ky_[s].assign(n, 0.0);
      lanes_.kx[s] = kx_[s].data();
      lanes_.ky[s] = ky_[s].data();
    }
    lanes_.sum = sum_.data();
    lanes_.weight = weight_.data();
    lanes_.live = live_.data();
  }

  // Row j: the convolution of its pixels into raw[0, width); for kExact
  // also |v| at their centres into speed[0, width) (kPixelCentres wrote it
  // while sampling).
  void TraceRow(int j, float* speed, double* raw) {
    StartAtCentres(j, speed);
    const double h = params_.step;
    const bool rk4 = params_.stepper == LicStepper::kRk4;
    const int steps = static_cast<int>(weights_.size()) - 1;
    for (double sign : {1.0, -1.0}) {
      StartStreamlines(j, sign);
      for (int k = 1; k <= steps && lanes_.n > 0; ++k) {
        std::fill(live_.begin(), live_.begin() + lanes_.n, 1.0);
        if (k > 1) Stage(0, 0, sign);  // k1 at p (the first step's is the centre's)
        Stage(1, 0.5 * h, sign);
        if (rk4) {
          Stage(2, 0.5 * h, sign);
          Stage(3, h, sign);
        }
        LicAdvance(noise_.grid(), rk4, h, weights_[k], &lanes_);
        DropStopped();
      }
      for (size_t t = 0; t < lanes_.n; ++t) Keep(t);
    }
    for (int i = 0; i < width_; ++i) raw[i] = pixel_sum_[i] / pixel_weight_[i];
  }

 private:
  // The unit direction at each centre of row j (d0, moving) and the
  // centre's term of the convolution (pixel_sum_, pixel_weight_).
  void StartAtCentres(int j, float* speed) {
    if (sampled_ != nullptr) {
      for (int i = 0; i < width_; ++i) {
        const Vec2 q = sampled_->AtCentre(i, j);
        xs_[i] = q.x;
        ys_[i] = q.y;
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
        const Vec2 q = grid_.PixelVelocity(Vec2(vx_[i], vy_[i]));
        xs_[i] = q.x;
        ys_[i] = q.y;
      }
    }
    LicLanes centres;
    centres.n = width_;
    centres.kx[0] = d0x_.data();
    centres.ky[0] = d0y_.data();
    centres.live = moving_.data();
    std::fill(moving_.begin(), moving_.end(), 1.0);
    LicDirections(xs_.data(), ys_.data(), 0, 1.0, &centres);
    for (int i = 0; i < width_; ++i) {
      pixel_sum_[i] = weights_[0] * noise_.At(i, j);
      pixel_weight_[i] = weights_[0];
    }
  }

  // One streamline per moving pixel of row j, from its centre along
  // sign · its direction, carrying its sums so far.
  void StartStreamlines(int j, double sign) {
    size_t n = 0;
    for (int i = 0; i < width_; ++i) {
      if (moving_[i] == 0) continue;
      px_[n] = i + 0.5;
      py_[n] = j + 0.5;
      kx_[0][n] = sign * d0x_[i];
      ky_[0][n] = sign * d0y_[i];
      sum_[n] = pixel_sum_[i];
      weight_[n] = pixel_weight_[i];
      pixel_[n] = i;
      ++n;
    }
    lanes_.n = n;
  }

  // k[stage] of every live streamline at p + c · k[stage − 1] (at p for
  // stage 0).
  void Stage(int stage, double c, double sign) {
    if (sampled_ != nullptr) {
      LicSampledStage(sampled_->grid(), stage, c, sign, &lanes_);
      return;
    }
    const size_t n = lanes_.n;
    for (size_t t = 0; t < n; ++t) {
      Vec2 a(px_[t], py_[t]);
      if (stage > 0) a += c * Vec2(kx_[stage - 1][t], ky_[stage - 1][t]);
      const Vec2 x = grid_.World(a);
      xs_[t] = x.x;
      ys_[t] = x.y;
    }
    FieldBatch(field_, params_.time, xs_.data(), ys_.data(), n, vx_.data(), vy_.data());
    for (size_t t = 0; t < n; ++t) {
      const Vec2 q = grid_.PixelVelocity(Vec2(vx_[t], vy_[t]));
      xs_[t] = q.x;
      ys_[t] = q.y;
    }
    LicDirections(xs_.data(), ys_.data(), stage, sign, &lanes_);
  }

  // The sums of streamline t back to its pixel.
  void Keep(size_t t) {
    pixel_sum_[pixel_[t]] = sum_[t];
    pixel_weight_[pixel_[t]] = weight_[t];
  }

  // Streamlines that stopped in this step leave the lanes (their sums go
  // back to their pixels); the others keep their order.
  void DropStopped() {
    size_t live = 0;
    for (size_t t = 0; t < lanes_.n; ++t) {
      if (live_[t] == 0) {
        Keep(t);
        continue;
      }
      px_[live] = px_[t];
      py_[live] = py_[t];
      sum_[live] = sum_[t];
      weight_[live] = weight_[t];
      pixel_[live] = pixel_[t];
      ++live;
    }
    lanes_.n = live;
  }

  const VelocityField<double, 2>& field_;
  const LicParams& params_;
  const PixelGrid& grid_;
  const PixelSampledVelocity* sampled_;
  const NoiseTexture& noise_;
  const std::vector<double>& weights_;  // k(k · step), k = 0..steps each way
  const int width_;
  // Per pixel of the row: the centre's unit direction, whether it moves
  // (1 or 0), the convolution's sums.
  std::vector<double> d0x_, d0y_, moving_, pixel_sum_, pixel_weight_;
  // Per live streamline (the arrays of lanes_) and the pixel it belongs to.
  std::vector<double> px_, py_, kx_[4], ky_[4], sum_, weight_, live_;
  std::vector<int> pixel_;
  // Points and velocities of a batch: world or pixel space.
  std::vector<double> xs_, ys_, vx_, vy_;
  LicLanes lanes_;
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
  // Tracers between TraceRows calls (each call borrows one: its scratch
  // serves any row), so rows traced one call at a time allocate nothing.
  absl::Mutex idle_mu;
  std::vector<std::unique_ptr<LicTracer>> idle_tracers ABSL_GUARDED_BY(idle_mu);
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
  std::unique_ptr<LicTracer> tracer;
  {
    absl::MutexLock lock(&s.idle_mu);
    if (!s.idle_tracers.empty()) {
      tracer = std::move(s.idle_tracers.back());
      s.idle_tracers.pop_back();
    }
  }
  if (tracer == nullptr) {
    tracer =
        std::make_unique<LicTracer>(s.field, s.params, s.grid, s.sampled.get(), s.noise, s.weights);
  }
  const size_t w = static_cast<size_t>(s.params.width);
  for (int j = row_begin; j < row_end; ++j) {
    tracer->TraceRow(j, &s.image.speed[j * w], &s.raw[j * w]);
  }
  absl::MutexLock lock(&s.idle_mu);
  s.idle_tracers.push_back(std::move(tracer));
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
