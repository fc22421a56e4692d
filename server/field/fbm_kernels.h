// The SIMD kernels of the hot paths: fBm potentials with their analytic
// gradients over blocks of points, compiled for every target of simd.h and
// dispatched at run time.
//
//   FbmBlock<float> block;
//   block.SetPoints(n, x, y, z);          // up to kSize points
//   FbmGradientBlock(bands, perms, /*channels=*/3, /*dims=*/3,
//                    /*has_time=*/false, 0.f, &block);
//   // block.value[c][i], block.gradient[c][k][i]: channel c at point i
//
// One call evaluates `channels` fBm channels (channel c on perms[c]) in
// `dims` = 2 or 3 spatial dimensions, steady (NoiseD) or time-varying
// (Noise(D+1) with the extra axis q_D = time_coord + i * kFbmOctaveShift[D]
// for band i, fbm.h), sharing every band's lattice set-up (floor, cell,
// fractions, fade weights and their derivatives) across the channels. The
// gradient is with respect to the spatial coordinates only.
//
// Bits. Per point the arithmetic is fixed (no fused multiply-add, the same
// operations in the same order on every target, exact floors), so every
// target gives the same bits for float and double, and the result at a
// point does not depend on the block it is in. Steady 3D equals the point
// kernel FbmGradient3 (fbm.h) bit for bit; the other cases equal FbmNoise
// on jets to rounding (the product rule is associated differently).

#ifndef EDDY_SERVER_FIELD_FBM_KERNELS_H_
#define EDDY_SERVER_FIELD_FBM_KERNELS_H_

#include <algorithm>

#include "server/field/fbm.h"
#include "server/field/permutation.h"
#include "server/util/check.h"

namespace eddy {

// FbmBlock: the points and results of one FbmGradientBlock call, in
// structure-of-arrays form. The kernels read and write whole SIMD vectors:
// SetPoints pads the coordinates with zeros to a multiple of kPad.
template <typename T>
struct FbmBlock {
  static constexpr int kSize = 64;
  static constexpr int kPad = 16;  // the most lanes of any target (AVX-512 floats)
  int n = 0;
  alignas(64) T x[3][kSize];            // coordinates; dims of them are used
  alignas(64) T value[3][kSize];        // channel c at point i
  alignas(64) T gradient[3][3][kSize];  // ∂ channel c / ∂ x_k at point i
  alignas(64) T blend[kSize];           // scratch: the region weight s(x)
  alignas(64) T blend_grad[3][kSize];   // and its gradient

  // Copies points (x[i], y[i], z[i]), i < count (z may be null in 2D).
  // REQUIRES: 0 <= count <= kSize.
  void SetPoints(int count, const T* px, const T* py, const T* pz) {
    EDDY_DCHECK_GE(count, 0);
    EDDY_DCHECK_LE(count, kSize);
    n = count;
    const int padded = std::min(kSize, (count + kPad - 1) / kPad * kPad);
    const T* in[3] = {px, py, pz};
    for (int k = 0; k < 3; ++k) {
      // Whole-array copies: a per-element select here cost 2 ns a point.
      if (in[k] != nullptr) {
        std::copy_n(in[k], count, x[k]);
      } else {
        std::fill_n(x[k], count, T(0));
      }
      std::fill(x[k] + count, x[k] + padded, T(0));
    }
  }
};

// The slot of ∂²/∂x_a ∂x_b in a Hessian of six (symmetric) entries: xx, yy,
// zz, xy, xz, yz; in 2D xx, yy and xy use slots 0, 1 and 3.
inline constexpr int kHessianSlot[3][3] = {{0, 3, 4}, {3, 1, 5}, {4, 5, 2}};

// FbmBlock2: an FbmBlock with second derivatives, for FbmGradientHessianBlock.
template <typename T>
struct FbmBlock2 : FbmBlock<T> {
  static constexpr int kSize = FbmBlock<T>::kSize;
  alignas(64) T hessian[3][6][kSize];  // channel c, slot kHessianSlot[a][b], point i
  alignas(64) T blend_hess[6][kSize];  // scratch: the region weight's Hessian
};

// Evaluates `channels` fBm channels of `bands` at the block's points (see
// the top of the file); writes value[c][i] and gradient[c][k][i] for
// c < channels, k < dims, i < block->n.
// REQUIRES: 1 <= channels <= 3; dims is 2 or 3; perms[c] != nullptr.
void FbmGradientBlock(const FbmBands<float>& bands, const Permutation* const* perms, int channels,
                      int dims, bool has_time, float time_coord, FbmBlock<float>* block);
void FbmGradientBlock(const FbmBands<double>& bands, const Permutation* const* perms, int channels,
                      int dims, bool has_time, double time_coord, FbmBlock<double>* block);

// CurlPotentialBlock: FbmGradientBlock of a 3D vector potential (three
// channels, dims = 3) for its curl alone, which never uses channel c's
// derivative along axis c: gradient[c][c] is unspecified (left 0 where
// skipping it saves work: steady fields), every other output is
// FbmGradientBlock's, bit for bit.
void CurlPotentialBlock(const FbmBands<float>& bands, const Permutation* const* perms,
                        bool has_time, float time_coord, FbmBlock<float>* block);
void CurlPotentialBlock(const FbmBands<double>& bands, const Permutation* const* perms,
                        bool has_time, double time_coord, FbmBlock<double>* block);

// FbmGradientBlock with the Hessians too: hessian[c][kHessianSlot[a][b]][i]
// = ∂² channel c / ∂x_a ∂x_b (spatial axes a, b < dims). Values and
// gradients are FbmGradientBlock's, bit for bit; the Hessians equal
// FbmNoise on Jet2 to rounding.
void FbmGradientHessianBlock(const FbmBands<float>& bands, const Permutation* const* perms,
                             int channels, int dims, bool has_time, float time_coord,
                             FbmBlock2<float>* block);
void FbmGradientHessianBlock(const FbmBands<double>& bands, const Permutation* const* perms,
                             int channels, int dims, bool has_time, double time_coord,
                             FbmBlock2<double>* block);

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_FBM_KERNELS_H_
