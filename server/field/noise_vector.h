// A plain noise vector field: velocity made of D decorrelated fBm channels
// used directly, v = (ψ1, ..., ψD), with no curl taken. It is the lecture's
// foil to curl noise (Bridson, Hourihan, Nordenstam 2007, section 1):
// particles advected through it clump, because its divergence ∇·v =
// Σ_k ∂ψk/∂x_k is not zero.
//
//   Channels: channel c = 0..D-1 is built on
//       Permutation(Permutation::ChannelSeed(seed, c)) with the bands of
//       `fbm` (fbm.h), exactly as curl noise builds its potential channels
//       (curl.h): in 3D, channel c is CurlNoise3's ψ(c+1) bit for bit; in
//       2D, channel 0 is CurlNoise2's ψ (ChannelSeed(s, 0) = s) and channel
//       1 the 2D noise on ChannelSeed(seed, 1).
//   Time: as curl noise's, an extra noise axis w = t * T(1 / time_scale).
//   Obstacles: v' = r(d/d0) v, Bridson's ramp of the signed distance
//       (obstacles.h, the 2D potential's modulation applied to each
//       channel). The flow slows to zero on an obstacle's surface, but it
//       does not go around it: the normal component is not removed, so
//       particles heading into an obstacle pile up against it. Every
//       surface point is a stagnation point, so an exact trajectory never
//       reaches the surface; a discrete step can still cross it.
//   Jacobian: ∂v_c/∂x_j = ∂ψc/∂x_j, the fBm's analytic gradient from the SIMD
//       kernel (fbm_kernels.h), with the ramp's product rule near obstacles
//       (Jet1). Its trace, the divergence, is what SampleVelocity reports.
//
// Velocity, VelocityBatch, VelocityJacobian and VelocityJacobianBatch run one
// block function, so all four give the same velocity bits at a point.
//
// Example:
//   CurlNoiseParams p;
//   p.fbm.octaves = 2;
//   NoiseVectorField<float, 3> field(p);
//   glm::vec3 v = field.Velocity(glm::vec3(0.1f, 0.2f, 0.3f), 0.0f);

#ifndef EDDY_SERVER_FIELD_NOISE_VECTOR_H_
#define EDDY_SERVER_FIELD_NOISE_VECTOR_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "server/field/curl.h"
#include "server/field/fbm.h"
#include "server/field/fbm_kernels.h"
#include "server/field/field.h"
#include "server/field/jet.h"
#include "server/field/obstacles.h"
#include "server/field/permutation.h"

namespace eddy {

// The noise vector field in D = 2 or 3 dimensions. Thread-safe for
// concurrent evaluation.
template <typename T, int D>
class NoiseVectorField final : public VelocityField<T, D> {
  static_assert(D == 2 || D == 3, "the noise vector field is 2D or 3D");

 public:
  using Vec = glm::vec<D, T>;
  using Mat = glm::mat<D, D, T>;

  // The same parameters as curl noise: seed, bands, time scale, obstacles.
  // REQUIRES: ValidateCurlNoiseParams(params, D).ok().
  explicit NoiseVectorField(const CurlNoiseParams& params)
      : bands_(params.fbm, params.only_band),
        perms_(ChannelPermutations(params.seed, std::make_index_sequence<D>())),
        inv_time_scale_(params.time_scale > 0 ? T(1 / params.time_scale) : T(0)),
        obstacles_(params.obstacles) {}

  Vec Velocity(const Vec& x, T t) const override { return Point(x, t, nullptr); }

  Vec VelocityJacobian(const Vec& x, T t, Mat* jacobian) const override {
    return Point(x, t, jacobian);
  }

  void VelocityBatch(const ConstSoaView<T, D>& x, T t, const SoaView<T, D>& v) const override {
    Batch(x, t, v, nullptr);
  }

  void VelocityJacobianBatch(const ConstSoaView<T, D>& x, T t, const SoaView<T, D>& v,
                             Mat* jacobian) const override {
    Batch(x, t, v, jacobian);
  }

  bool TimeDependent() const override { return inv_time_scale_ > T(0); }

 private:
  // Channel c's permutation: Permutation(ChannelSeed(seed, c)), as curl.h's.
  template <size_t... C>
  static std::array<Permutation, D> ChannelPermutations(uint64_t seed, std::index_sequence<C...>) {
    return {Permutation(Permutation::ChannelSeed(seed, static_cast<int>(C)))...};
  }

  // One point through Block.
  Vec Point(const Vec& x, T t, Mat* jacobian) const {
    FbmBlock<T> block;
    Vec v;
    std::array<T*, D> out;
    std::array<const T*, D> in;
    for (int k = 0; k < D; ++k) out[k] = &v[k], in[k] = &x[k];
    Block(1, in, t, out, jacobian, &block);
    return v;
  }

  void Batch(const ConstSoaView<T, D>& x, T t, const SoaView<T, D>& v, Mat* jacobian) const {
    EDDY_DCHECK_EQ(v.size, x.size);
    FbmBlock<T> block;
    curl_internal::ForEachBlock<T>(x.size, [&](size_t b, int n) {
      std::array<const T*, D> in;
      std::array<T*, D> out;
      for (int k = 0; k < D; ++k) in[k] = x.axis[k] + b, out[k] = v.axis[k] + b;
      Block(n, in, t, out, jacobian == nullptr ? nullptr : jacobian + b, &block);
    });
  }

  // Velocity (and, if `jacobian` is not null, the Jacobian) at n points:
  // the SIMD kernel's channel values and gradients, then the obstacle ramp
  // (Jet1, point by point) where an obstacle influences the point.
  // REQUIRES: 0 <= n <= FbmBlock<T>::kSize.
  void Block(int n, const std::array<const T*, D>& x, T t, const std::array<T*, D>& v,
             Mat* jacobian, FbmBlock<T>* b) const {
    using J1 = Jet1<T, D>;
    const Permutation* perms[D];
    for (int c = 0; c < D; ++c) perms[c] = &perms_[c];
    b->SetPoints(n, x[0], x[1], D == 3 ? x[D - 1] : nullptr);
    FbmGradientBlock(bands_, perms, D, D, TimeDependent(), t * inv_time_scale_, b);
    uint8_t may[FbmBlock<T>::kSize] = {};
    if (!obstacles_.empty()) {
      const T* xs[D];
      for (int k = 0; k < D; ++k) xs[k] = b->x[k];
      obstacles_.MayInfluenceBlock(n, xs, may);
    }
    for (int i = 0; i < n; ++i) {
      std::array<T, D> p;
      for (int k = 0; k < D; ++k) p[k] = b->x[k][i];
      if (may[i] && obstacles_.Influences(p)) {
        std::array<J1, D> ch, xj;
        for (int c = 0; c < D; ++c) {
          ch[c].v = b->value[c][i];
          for (int k = 0; k < D; ++k) ch[c].d[k] = b->gradient[c][k][i];
          xj[c] = J1::Variable(p[c], c);
        }
        RampVector(obstacles_, xj, &ch);
        for (int c = 0; c < D; ++c) {
          v[c][i] = ch[c].v;
          if (jacobian != nullptr) {
            for (int j = 0; j < D; ++j) jacobian[i][j][c] = ch[c].d[j];
          }
        }
        continue;
      }
      // v_c = ψc; column j of the Jacobian holds ∂v/∂x_j = (∂ψc/∂x_j)_c.
      for (int c = 0; c < D; ++c) {
        v[c][i] = b->value[c][i];
        if (jacobian != nullptr) {
          for (int j = 0; j < D; ++j) jacobian[i][j][c] = b->gradient[c][j][i];
        }
      }
    }
  }

  FbmBands<T> bands_;
  std::array<Permutation, D> perms_;
  T inv_time_scale_;
  Obstacles<T, D> obstacles_;
};

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_NOISE_VECTOR_H_
