// Curl noise (Bridson, Hourihan, Nordenstam, "Curl-Noise for Procedural
// Fluid Flow", SIGGRAPH 2007): divergence-free velocity from the curl of a
// noise potential, with analytic velocity and Jacobian.
//
//   2D: scalar potential ψ = fBm(x) on Permutation(seed),
//       v = (∂ψ/∂y, −∂ψ/∂x).
//   3D: vector potential ψ = (ψ1, ψ2, ψ3), three fBm channels: ψ(k+1) is
//       built on Permutation(Permutation::ChannelSeed(seed, k)) for
//       k = 0, 1, 2 (ChannelSeed(s, 0) = s, ChannelSeed(s, k) =
//       SplitMix64(s ^ (k * 0xD1B54A32D192ED03)).Next(); permutation.h),
//       v = ∇×ψ = (∂ψ3/∂y − ∂ψ2/∂z, ∂ψ1/∂z − ∂ψ3/∂x, ∂ψ2/∂x − ∂ψ1/∂y).
// Every channel shares the bands of `fbm` (fbm.h gives the exact formula).
// Optionally time-varying: the noise gains an axis w = t * T(1 /
// time_scale), shared by every band. Obstacles modulate ψ before the curl
// is taken (obstacles.h).
//
// Velocity uses analytic first derivatives of the potential from the SIMD
// kernels of fbm_kernels.h, one point (Velocity) or blocks of points
// (VelocityBatch) with the same bits, on every target of simd.h; the
// Jacobian uses exact second derivatives (Jet2). Its trace, the divergence,
// is zero up to rounding.
//
// Example:
//   CurlNoiseParams p;
//   p.fbm.octaves = 4;
//   CurlNoise3<float> field(p);
//   glm::vec3 v = field.Velocity(glm::vec3(0.1f, 0.2f, 0.3f), 0.0f);

#ifndef EDDY_SERVER_FIELD_CURL_H_
#define EDDY_SERVER_FIELD_CURL_H_

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "server/field/fbm.h"
#include "server/field/fbm_kernels.h"
#include "server/field/field.h"
#include "server/field/jet.h"
#include "server/field/obstacles.h"
#include "server/field/permutation.h"

namespace eddy {

// The largest |t| a request may evaluate a field at, seconds.
inline constexpr double kMaxFieldTime = 1e9;
// The smallest non-zero time scale τ, seconds. With |t| <= kMaxFieldTime
// (plus a study's duration, <= 1e6) the noise time axis w = t/τ stays below
// about 1e15 in magnitude, so 1/τ and w are finite in float as in double (a
// subnormal τ made 1/τ = inf and the velocity NaN).
inline constexpr double kMinTimeScale = 1e-6;
inline constexpr double kMaxTimeScale = 1e6;

struct CurlNoiseParams {
  uint64_t seed = 0;  // any value; 3D channel c uses Permutation::ChannelSeed(seed, c)
  FbmParams fbm;      // bands of the potential
  // τ in seconds: the noise gains a time axis w = t/τ. 0 = steady; otherwise
  // [kMinTimeScale, kMaxTimeScale].
  double time_scale = 0;
  ObstacleParams obstacles;
  int only_band = -1;  // >= 0: evaluate that band alone (diagnostics); else all
};

// OK, or INVALID_ARGUMENT naming the field (with `prefix`), value and range.
absl::Status ValidateCurlNoiseParams(const CurlNoiseParams& params, int dimension,
                                     const std::string& prefix = "");

namespace curl_internal {

// Calls f(b, n) for consecutive blocks [b, b + n) of at most FbmBlock's
// kSize of `size` points: the batch entry points' loop.
template <typename T, typename F>
void ForEachBlock(size_t size, F&& f) {
  constexpr size_t kBlock = FbmBlock<T>::kSize;
  for (size_t b = 0; b < size; b += kBlock) f(b, static_cast<int>(std::min(kBlock, size - b)));
}

}  // namespace curl_internal

// 3D curl noise. Thread-safe for concurrent evaluation.
template <typename T>
class CurlNoise3 final : public VelocityField<T, 3> {
 public:
  using Vec = glm::vec<3, T>;
  using Mat = glm::mat<3, 3, T>;

  // REQUIRES: ValidateCurlNoiseParams(params, 3).ok().
  explicit CurlNoise3(const CurlNoiseParams& params)
      : bands_(params.fbm, params.only_band),
        perms_{Permutation(Permutation::ChannelSeed(params.seed, 0)),
               Permutation(Permutation::ChannelSeed(params.seed, 1)),
               Permutation(Permutation::ChannelSeed(params.seed, 2))},
        inv_time_scale_(params.time_scale > 0 ? T(1 / params.time_scale) : T(0)),
        obstacles_(params.obstacles) {}

  // One point and batches run the same kernel: the results are identical.
  Vec Velocity(const Vec& x, T t) const override {
    FbmBlock<T> block;
    Banded banded;
    Vec v;
    VelocityBlock(1, &x.x, &x.y, &x.z, t, &v.x, &v.y, &v.z, &block, &banded);
    FlushBanded(t, &banded);
    return v;
  }

  // The velocity is Velocity()'s, bit for bit; the Jacobian comes from
  // the kernel's exact second derivatives of the potential.
  Vec VelocityJacobian(const Vec& x, T t, Mat* jacobian) const override {
    FbmBlock2<T> block;
    Vec v;
    JacobianBlock(1, &x.x, &x.y, &x.z, t, &v.x, &v.y, &v.z, jacobian, &block);
    return v;
  }

  void VelocityJacobianBatch(const ConstSoaView<T, 3>& x, T t, const SoaView<T, 3>& v,
                             Mat* jacobian) const override {
    EDDY_DCHECK_EQ(v.size, x.size);
    FbmBlock2<T> block;
    curl_internal::ForEachBlock<T>(x.size, [&](size_t b, int n) {
      JacobianBlock(n, x.axis[0] + b, x.axis[1] + b, x.axis[2] + b, t, v.axis[0] + b, v.axis[1] + b,
                    v.axis[2] + b, jacobian + b, &block);
    });
  }

  void VelocityBatch(const ConstSoaView<T, 3>& x, T t, const SoaView<T, 3>& v) const override {
    EDDY_DCHECK_EQ(v.size, x.size);
    FbmBlock<T> block;
    Banded banded;
    curl_internal::ForEachBlock<T>(x.size, [&](size_t b, int n) {
      VelocityBlock(n, x.axis[0] + b, x.axis[1] + b, x.axis[2] + b, t, v.axis[0] + b, v.axis[1] + b,
                    v.axis[2] + b, &block, &banded);
    });
    FlushBanded(t, &banded);
  }

  bool TimeDependent() const override { return inv_time_scale_ > T(0); }

  // The (modulated) vector potential over scalar S: plain values, Jet1 or
  // Jet2 in the three spatial variables.
  template <typename S>
  void PotentialS(const std::array<S, 3>& x, T t, std::array<S, 3>* psi) const {
    const bool has_time = inv_time_scale_ > T(0);
    for (int c = 0; c < 3; ++c) {
      (*psi)[c] = FbmNoise<3>(bands_, perms_[c], x, has_time, t * inv_time_scale_);
    }
    if (!obstacles_.empty()) ModulatePotential3(obstacles_, x, psi);
  }

 private:
  static Vec Curl(const std::array<Jet1<T, 3>, 3>& psi) {
    return Vec(psi[2].d[1] - psi[1].d[2], psi[0].d[2] - psi[2].d[0], psi[1].d[0] - psi[0].d[1]);
  }

  // Points in an obstacle's influence band, queued for one kernel call per
  // kSize of them: there the modulation needs every derivative of every
  // channel, elsewhere (the identity) the curl needs only the curl
  // potential kernel's. A point's velocity does not depend on its block.
  struct Banded {
    static constexpr int kSize = FbmBlock<T>::kSize;
    int n = 0;
    T x[3][kSize];
    T* v[3][kSize];  // where point i's velocity goes
    FbmBlock<T> block;
  };

  // Velocity at n points (x[i], y[i], z[i]) and time t: the SIMD kernel
  // for the curl potential's derivatives and the curl; points in an
  // obstacle's band go to `banded` (flushed when full; the caller flushes
  // the rest).
  // REQUIRES: 0 <= n <= FbmBlock<T>::kSize.
  void VelocityBlock(int n, const T* x, const T* y, const T* z, T t, T* vx, T* vy, T* vz,
                     FbmBlock<T>* b, Banded* banded) const {
    const Permutation* const perms[3] = {&perms_[0], &perms_[1], &perms_[2]};
    b->SetPoints(n, x, y, z);
    CurlPotentialBlock(bands_, perms, TimeDependent(), t * inv_time_scale_, b);
    // v = ∇×ψ = (∂2ψ3 − ∂3ψ2, ∂3ψ1 − ∂1ψ3, ∂1ψ2 − ∂2ψ1).
    const auto& g = b->gradient;
    for (int i = 0; i < n; ++i) {
      vx[i] = g[2][1][i] - g[1][2][i];
      vy[i] = g[0][2][i] - g[2][0][i];
      vz[i] = g[1][0][i] - g[0][1][i];
    }
    if (obstacles_.empty()) return;
    uint8_t may[FbmBlock<T>::kSize];
    const T* const xs[3] = {b->x[0], b->x[1], b->x[2]};
    obstacles_.MayInfluenceBlock(n, xs, may);
    for (int i = 0; i < n; ++i) {
      if (!may[i] || !obstacles_.Influences(std::array<T, 3>{xs[0][i], xs[1][i], xs[2][i]})) {
        continue;
      }
      // Queued: its velocity is overwritten when the queue is flushed.
      if (banded->n == Banded::kSize) FlushBanded(t, banded);
      const int j = banded->n++;
      T* out[3] = {vx + i, vy + i, vz + i};
      for (int k = 0; k < 3; ++k) {
        banded->x[k][j] = xs[k][i];
        banded->v[k][j] = out[k];
      }
    }
  }

  // The queued points' velocities: the whole gradient of every channel,
  // the obstacle modulation (jets, point by point) and the curl.
  void FlushBanded(T t, Banded* banded) const {
    using J1 = Jet1<T, 3>;
    if (banded->n == 0) return;
    const Permutation* const perms[3] = {&perms_[0], &perms_[1], &perms_[2]};
    FbmBlock<T>* b = &banded->block;
    b->SetPoints(banded->n, banded->x[0], banded->x[1], banded->x[2]);
    FbmGradientBlock(bands_, perms, 3, 3, TimeDependent(), t * inv_time_scale_, b);
    for (int i = 0; i < banded->n; ++i) {
      std::array<J1, 3> psi;
      for (int c = 0; c < 3; ++c) {
        psi[c].v = b->value[c][i];
        for (int k = 0; k < 3; ++k) psi[c].d[k] = b->gradient[c][k][i];
      }
      const std::array<J1, 3> xj = {J1::Variable(b->x[0][i], 0), J1::Variable(b->x[1][i], 1),
                                    J1::Variable(b->x[2][i], 2)};
      ModulatePotential3(obstacles_, xj, &psi);
      const Vec u = Curl(psi);
      *banded->v[0][i] = u.x;
      *banded->v[1][i] = u.y;
      *banded->v[2][i] = u.z;
    }
    banded->n = 0;
  }

  // Velocity and Jacobian at n points: the kernel's potential with its
  // gradient and Hessian, then the obstacle modulation (Jet2, point by
  // point) and the curl and its derivatives.
  // REQUIRES: 0 <= n <= FbmBlock2<T>::kSize.
  void JacobianBlock(int n, const T* x, const T* y, const T* z, T t, T* vx, T* vy, T* vz,
                     Mat* jacobian, FbmBlock2<T>* b) const {
    using J2 = Jet2<T, 3>;
    const Permutation* const perms[3] = {&perms_[0], &perms_[1], &perms_[2]};
    b->SetPoints(n, x, y, z);
    FbmGradientHessianBlock(bands_, perms, 3, 3, TimeDependent(), t * inv_time_scale_, b);
    for (int i = 0; i < n; ++i) {
      std::array<J2, 3> psi;
      for (int c = 0; c < 3; ++c) {
        psi[c].v = b->value[c][i];
        for (int k = 0; k < 3; ++k) {
          psi[c].d[k] = b->gradient[c][k][i];
          for (int l = 0; l < 3; ++l) psi[c].h[k][l] = b->hessian[c][kHessianSlot[k][l]][i];
        }
      }
      if (!obstacles_.empty()) {
        const std::array<J2, 3> xj = {J2::Variable(b->x[0][i], 0), J2::Variable(b->x[1][i], 1),
                                      J2::Variable(b->x[2][i], 2)};
        ModulatePotential3(obstacles_, xj, &psi);
      }
      // v = (∂2ψ3 − ∂3ψ2, ∂3ψ1 − ∂1ψ3, ∂1ψ2 − ∂2ψ1), column j = ∂v/∂x_j.
      Mat& jac = jacobian[i];
      for (int j = 0; j < 3; ++j) {
        jac[j][0] = psi[2].h[1][j] - psi[1].h[2][j];
        jac[j][1] = psi[0].h[2][j] - psi[2].h[0][j];
        jac[j][2] = psi[1].h[0][j] - psi[0].h[1][j];
      }
      vx[i] = psi[2].d[1] - psi[1].d[2];
      vy[i] = psi[0].d[2] - psi[2].d[0];
      vz[i] = psi[1].d[0] - psi[0].d[1];
    }
  }

  FbmBands<T> bands_;
  Permutation perms_[3];
  T inv_time_scale_;
  Obstacles<T, 3> obstacles_;
};

// 2D curl noise from a scalar potential. Thread-safe for concurrent
// evaluation.
template <typename T>
class CurlNoise2 final : public VelocityField<T, 2> {
 public:
  using Vec = glm::vec<2, T>;
  using Mat = glm::mat<2, 2, T>;

  // REQUIRES: ValidateCurlNoiseParams(params, 2).ok().
  explicit CurlNoise2(const CurlNoiseParams& params)
      : bands_(params.fbm, params.only_band),
        perm_(params.seed),
        inv_time_scale_(params.time_scale > 0 ? T(1 / params.time_scale) : T(0)),
        obstacles_(params.obstacles) {}

  // One point and batches run the same kernel: the results are identical.
  Vec Velocity(const Vec& x, T t) const override {
    FbmBlock<T> block;
    Vec v;
    VelocityBlock(1, &x.x, &x.y, t, &v.x, &v.y, &block);
    return v;
  }

  // As CurlNoise3's: Velocity()'s velocity and the kernel's Hessians.
  Vec VelocityJacobian(const Vec& x, T t, Mat* jacobian) const override {
    FbmBlock2<T> block;
    Vec v;
    JacobianBlock(1, &x.x, &x.y, t, &v.x, &v.y, jacobian, &block);
    return v;
  }

  void VelocityJacobianBatch(const ConstSoaView<T, 2>& x, T t, const SoaView<T, 2>& v,
                             Mat* jacobian) const override {
    EDDY_DCHECK_EQ(v.size, x.size);
    FbmBlock2<T> block;
    curl_internal::ForEachBlock<T>(x.size, [&](size_t b, int n) {
      JacobianBlock(n, x.axis[0] + b, x.axis[1] + b, t, v.axis[0] + b, v.axis[1] + b, jacobian + b,
                    &block);
    });
  }

  void VelocityBatch(const ConstSoaView<T, 2>& x, T t, const SoaView<T, 2>& v) const override {
    EDDY_DCHECK_EQ(v.size, x.size);
    FbmBlock<T> block;
    curl_internal::ForEachBlock<T>(x.size, [&](size_t b, int n) {
      VelocityBlock(n, x.axis[0] + b, x.axis[1] + b, t, v.axis[0] + b, v.axis[1] + b, &block);
    });
  }

  bool TimeDependent() const override { return inv_time_scale_ > T(0); }

  // The (modulated) scalar potential over scalar S.
  template <typename S>
  S PotentialS(const std::array<S, 2>& x, T t) const {
    S psi = FbmNoise<2>(bands_, perm_, x, inv_time_scale_ > T(0), t * inv_time_scale_);
    if (!obstacles_.empty()) ModulatePotential2(obstacles_, x, &psi);
    return psi;
  }

 private:
  // Velocity (∂ψ/∂y, −∂ψ/∂x) at n points and time t, as CurlNoise3's.
  void VelocityBlock(int n, const T* x, const T* y, T t, T* vx, T* vy, FbmBlock<T>* b) const {
    using J1 = Jet1<T, 2>;
    const Permutation* const perms[1] = {&perm_};
    b->SetPoints(n, x, y, nullptr);
    FbmGradientBlock(bands_, perms, 1, 2, TimeDependent(), t * inv_time_scale_, b);
    for (int i = 0; i < n; ++i) {
      J1 psi;
      psi.v = b->value[0][i];
      psi.d[0] = b->gradient[0][0][i];
      psi.d[1] = b->gradient[0][1][i];
      if (!obstacles_.empty()) {
        const std::array<J1, 2> xj = {J1::Variable(b->x[0][i], 0), J1::Variable(b->x[1][i], 1)};
        ModulatePotential2(obstacles_, xj, &psi);
      }
      vx[i] = psi.d[1];
      vy[i] = -psi.d[0];
    }
  }

  // Velocity and Jacobian at n points, as CurlNoise3's JacobianBlock.
  void JacobianBlock(int n, const T* x, const T* y, T t, T* vx, T* vy, Mat* jacobian,
                     FbmBlock2<T>* b) const {
    using J2 = Jet2<T, 2>;
    const Permutation* const perms[1] = {&perm_};
    b->SetPoints(n, x, y, nullptr);
    FbmGradientHessianBlock(bands_, perms, 1, 2, TimeDependent(), t * inv_time_scale_, b);
    for (int i = 0; i < n; ++i) {
      J2 psi;
      psi.v = b->value[0][i];
      for (int k = 0; k < 2; ++k) {
        psi.d[k] = b->gradient[0][k][i];
        for (int l = 0; l < 2; ++l) psi.h[k][l] = b->hessian[0][kHessianSlot[k][l]][i];
      }
      if (!obstacles_.empty()) {
        const std::array<J2, 2> xj = {J2::Variable(b->x[0][i], 0), J2::Variable(b->x[1][i], 1)};
        ModulatePotential2(obstacles_, xj, &psi);
      }
      Mat& jac = jacobian[i];
      for (int j = 0; j < 2; ++j) {
        jac[j][0] = psi.h[1][j];
        jac[j][1] = -psi.h[0][j];
      }
      vx[i] = psi.d[1];
      vy[i] = -psi.d[0];
    }
  }

  FbmBands<T> bands_;
  Permutation perm_;
  T inv_time_scale_;
  Obstacles<T, 2> obstacles_;
};

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_CURL_H_
