// Gradient noise: Ken Perlin's improved noise (Perlin, "Improving Noise",
// SIGGRAPH 2002) in 2D, 3D and 4D, with analytic derivatives.
//
// One family of names evaluates noise; N is the dimension:
//   NoiseN(perm, x, y, ..., fade)    generic over the scalar S of the
//       coordinates: float or double for values, a Jet (jet.h) for exact
//       gradients and Hessians. Noise<N>(perm, std::array<S, N>, fade) is
//       the same with the dimension as a template argument.
//   NoiseN(perm, glm::vecN x, &gradient)   value and analytic gradient on a
//       GLM vector, the convenient form (quintic fade); Noise<N>(perm, x,
//       &gradient) is the same with the dimension as a template argument.
//   Noise3Gradient(perm, Noise3Cell, &gradient)    the hand-written scalar 3D
//       value+gradient kernel (noise_kernels.h); the SIMD kernels of the hot
//       paths (fbm_kernels.h) equal it bit for bit on every target.
// The fades are in fade.h, the permutations in permutation.h.
//
// Seed 0 uses Perlin's reference permutation, so Noise3(Permutation(0), ...)
// equals his reference implementation bit for bit in double precision
// (noise(3.14, 42, 7) = 0.13691995878400012).
//
// The lattice. Coordinate x lies in cell floor(x) mod 256 (the lattice
// repeats every 256 units), at fraction x - floor(x) in [0, 1]. The wrap is
// exact for every finite coordinate, so noise anywhere is finite and equals
// the noise at the wrapped coordinate (beyond 2^53 for doubles and 2^24 for
// floats every coordinate is an integer: its fraction is 0). Noise is zero
// at integer lattice points, C1 with the cubic fade (Perlin 1985), C2 with
// the quintic and C4 with the nonic one.

#ifndef EDDY_SERVER_FIELD_NOISE_H_
#define EDDY_SERVER_FIELD_NOISE_H_

#include <array>
#include <cmath>
#include <cstdint>

#include "glm/glm.hpp"
#include "server/field/fade.h"
#include "server/field/jet.h"
#include "server/field/permutation.h"

namespace eddy {
namespace noise_internal {

template <typename S>
inline S Lerp(const S& t, const S& a, const S& b) {
  return a + t * (b - a);
}

// Cell: the lattice cell of x, floor(x) mod 256 in 0..255, and (in *frac)
// the fraction x - floor(x). Exact for every finite x, float or double:
// |floor(x)| < 2^62 converts to int64 exactly, and every float and double
// of magnitude >= 2^62 is a multiple of 256 (its ulp is at least 2^10), so
// its cell is 0. Non-finite x gives cell 0 and a NaN fraction (no undefined
// conversion).
template <typename S>
inline int Cell(const S& x, S* frac) {
  using T = ScalarOfT<S>;
  const T f = std::floor(ValueOf(x));
  *frac = x - f;
  const T in_range = std::fabs(f) < T(0x1p62) ? f : T(0);  // false for NaN
  return static_cast<int>(static_cast<int64_t>(in_range) & 255);
}

// Perlin 2002 gradient: 12 cube-edge directions (h & 15, four repeated).
template <typename S>
inline S Grad3(int hash, const S& x, const S& y, const S& z) {
  const int h = hash & 15;
  const S& u = h < 8 ? x : y;
  const S& v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
  return ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v);
}

// 2D: eight directions (±1, ±1), (±1, 0), (0, ±1) by h & 7.
template <typename S>
inline S Grad2(int hash, const S& x, const S& y) {
  switch (hash & 7) {
    case 0:
      return x + y;
    case 1:
      return -x + y;
    case 2:
      return x - y;
    case 3:
      return -x - y;
    case 4:
      return x;
    case 5:
      return -x;
    case 6:
      return y;
    default:
      return -y;
  }
}

// 4D: the 32 directions with one zero and three ±1 components (h & 31).
template <typename S>
inline S Grad4(int hash, const S& x, const S& y, const S& z, const S& w) {
  const int h = hash & 31;
  const int zero_axis = h >> 3;  // which component is zero
  const S* c[4] = {&x, &y, &z, &w};
  S sum(0);
  int bit = 0;
  for (int k = 0; k < 4; ++k) {
    if (k == zero_axis) continue;
    sum = ((h >> bit) & 1) ? sum - *c[k] : sum + *c[k];
    ++bit;
  }
  return sum;
}

}  // namespace noise_internal

// Noise3: Perlin's reference algorithm (ImprovedNoise.java), verbatim in
// structure, over any scalar S (float, double, Jet1, Jet2): the cell's eight
// corners X + i, Y + j, Z + k hash to p[p[p[X + i] + Y + j] + Z + k], each
// contributes Grad3(hash, offset), and nested lerps with the fade weights
// u, v, w blend them, along x first. Range about [-1, 1].
template <typename S>
S Noise3(const Permutation& p, const S& x_in, const S& y_in, const S& z_in,
         NoiseFade fade = NoiseFade::kQuintic) {
  using namespace noise_internal;
  using T = ScalarOfT<S>;
  S x, y, z;
  const int X = Cell(x_in, &x), Y = Cell(y_in, &y), Z = Cell(z_in, &z);
  const S u = Fade(fade, x), v = Fade(fade, y), w = Fade(fade, z);
  const int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
  const int B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
  const S x1 = x - T(1), y1 = y - T(1), z1 = z - T(1);
  return Lerp(w,
              Lerp(v, Lerp(u, Grad3(p[AA], x, y, z), Grad3(p[BA], x1, y, z)),
                   Lerp(u, Grad3(p[AB], x, y1, z), Grad3(p[BB], x1, y1, z))),
              Lerp(v, Lerp(u, Grad3(p[AA + 1], x, y, z1), Grad3(p[BA + 1], x1, y, z1)),
                   Lerp(u, Grad3(p[AB + 1], x, y1, z1), Grad3(p[BB + 1], x1, y1, z1))));
}

// Noise2: the same construction on the square lattice (hash p[p[X] + Y],
// gradients Grad2); range about [-1, 1].
template <typename S>
S Noise2(const Permutation& p, const S& x_in, const S& y_in, NoiseFade fade = NoiseFade::kQuintic) {
  using namespace noise_internal;
  using T = ScalarOfT<S>;
  S x, y;
  const int X = Cell(x_in, &x), Y = Cell(y_in, &y);
  const S u = Fade(fade, x), v = Fade(fade, y);
  const int A = p[X] + Y, B = p[X + 1] + Y;
  const S x1 = x - T(1), y1 = y - T(1);
  return Lerp(v, Lerp(u, Grad2(p[A], x, y), Grad2(p[B], x1, y)),
              Lerp(u, Grad2(p[A + 1], x, y1), Grad2(p[B + 1], x1, y1)));
}

// Noise4: the 4D lattice (hash p[p[p[p[X] + Y] + Z] + W], gradients Grad4);
// w is typically time. Range about [-1, 1].
template <typename S>
S Noise4(const Permutation& p, const S& x_in, const S& y_in, const S& z_in, const S& w_in,
         NoiseFade fade = NoiseFade::kQuintic) {
  using namespace noise_internal;
  using T = ScalarOfT<S>;
  S x, y, z, w;
  const int X = Cell(x_in, &x), Y = Cell(y_in, &y), Z = Cell(z_in, &z), W = Cell(w_in, &w);
  const S fx = Fade(fade, x), fy = Fade(fade, y), fz = Fade(fade, z), fw = Fade(fade, w);
  const S x1 = x - T(1), y1 = y - T(1), z1 = z - T(1), w1 = w - T(1);
  // Interpolate the 16 corners: innermost along x, outermost along w.
  S along_w[2];
  for (int dw = 0; dw < 2; ++dw) {
    S along_z[2];
    for (int dz = 0; dz < 2; ++dz) {
      S along_y[2];
      for (int dy = 0; dy < 2; ++dy) {
        const int h0 = p[p[p[p[X] + Y + dy] + Z + dz] + W + dw];
        const int h1 = p[p[p[p[X + 1] + Y + dy] + Z + dz] + W + dw];
        const S& yy = dy ? y1 : y;
        const S& zz = dz ? z1 : z;
        const S& ww = dw ? w1 : w;
        along_y[dy] = Lerp(fx, Grad4(h0, x, yy, zz, ww), Grad4(h1, x1, yy, zz, ww));
      }
      along_z[dz] = Lerp(fy, along_y[0], along_y[1]);
    }
    along_w[dw] = Lerp(fz, along_z[0], along_z[1]);
  }
  return Lerp(fw, along_w[0], along_w[1]);
}

// Noise<D>: Noise2, Noise3 or Noise4 of the coordinates x[0..D-1].
template <int D, typename S>
inline S Noise(const Permutation& p, const std::array<S, D>& x,
               NoiseFade fade = NoiseFade::kQuintic) {
  static_assert(D >= 2 && D <= 4, "noise is 2D, 3D or 4D");
  if constexpr (D == 2) {
    return Noise2(p, x[0], x[1], fade);
  } else if constexpr (D == 3) {
    return Noise3(p, x[0], x[1], x[2], fade);
  } else {
    return Noise4(p, x[0], x[1], x[2], x[3], fade);
  }
}

// NearestGradientNoise<D>: the first step of Perlin's construction as the
// lecture shows it, "nearest-neighbor linear gradients": at x, the linear
// function g_p · (x − p) of the lattice point p nearest x (per axis the
// cell's lower corner when the fraction is below 1/2, else the upper), with
// the gradient g_p Noise<D> gives that corner (the same hash chain and
// Grad2/3/4). Zero at lattice points, linear within each half-cell square,
// discontinuous across the cells' mid-lines: what interpolating with a fade
// smooths out. Near a lattice point it equals noise's first-order Taylor
// expansion there, since every fade has f(0) = f'(0) = 0. If `gradient` is
// not null, writes g_p (the derivative away from the mid-lines).
template <int D>
double NearestGradientNoise(const Permutation& p, const std::array<double, D>& x,
                            std::array<double, D>* gradient = nullptr) {
  using namespace noise_internal;
  static_assert(D >= 2 && D <= 4, "noise is 2D, 3D or 4D");
  std::array<double, D> offset;
  int hash = 0;
  for (int k = 0; k < D; ++k) {
    double frac;
    const int cell = Cell(x[k], &frac);
    const int upper = frac >= 0.5 ? 1 : 0;
    offset[k] = frac - upper;
    hash = k == 0 ? cell + upper : p[hash] + cell + upper;  // p[p[X + i] + Y + j]...
  }
  hash = p[hash];
  // The corner's gradient: Grad of the unit vectors (it is linear).
  auto grad = [hash](const std::array<double, D>& v) {
    if constexpr (D == 2) {
      return Grad2(hash, v[0], v[1]);
    } else if constexpr (D == 3) {
      return Grad3(hash, v[0], v[1], v[2]);
    } else {
      return Grad4(hash, v[0], v[1], v[2], v[3]);
    }
  };
  if (gradient != nullptr) {
    for (int k = 0; k < D; ++k) {
      std::array<double, D> e{};
      e[k] = 1;
      (*gradient)[k] = grad(e);
    }
  }
  return grad(offset);
}

// Noise2, Noise3, Noise4 on GLM vectors (quintic fade): return the noise at
// x and, if `gradient` is not null, write its analytic gradient. The values
// equal the scalar forms' bit for bit: 2D and 4D run the scalar forms on
// Jet1, whose value arithmetic is the plain one, and 3D the kernel
// Noise3Gradient (noise_kernels.h), whose corner values equal Grad3's (its
// extra terms are products with 0) and whose lerps are the reference's, in
// the reference's order.
float Noise2(const Permutation& p, const glm::vec2& x, glm::vec2* gradient = nullptr);
double Noise2(const Permutation& p, const glm::dvec2& x, glm::dvec2* gradient = nullptr);
float Noise3(const Permutation& p, const glm::vec3& x, glm::vec3* gradient = nullptr);
double Noise3(const Permutation& p, const glm::dvec3& x, glm::dvec3* gradient = nullptr);
float Noise4(const Permutation& p, const glm::vec4& x, glm::vec4* gradient = nullptr);
double Noise4(const Permutation& p, const glm::dvec4& x, glm::dvec4* gradient = nullptr);

// Noise<D> on a GLM vector: Noise2, Noise3 or Noise4 of x, as above.
template <int D, typename T>
inline T Noise(const Permutation& p, const glm::vec<D, T>& x, glm::vec<D, T>* gradient = nullptr) {
  static_assert(D >= 2 && D <= 4, "noise is 2D, 3D or 4D");
  if constexpr (D == 2) {
    return Noise2(p, x, gradient);
  } else if constexpr (D == 3) {
    return Noise3(p, x, gradient);
  } else {
    return Noise4(p, x, gradient);
  }
}

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_NOISE_H_
