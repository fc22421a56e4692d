// The hand-written scalar 3D value+gradient kernel of gradient noise
// (noise.h), the reference of the SIMD kernels (fbm_kernels.h), which
// equal it bit for bit:
//
//   Noise3Cell c(x, fade);                  // lattice set-up of one point
//   T value = Noise3Gradient(perm, c, &g);  // value and gradient there
//
// The set-up does not depend on the permutation, so several channels
// evaluated at the same points share it. Equals Noise3 on Jet1 to rounding.

#ifndef EDDY_SERVER_FIELD_NOISE_KERNELS_H_
#define EDDY_SERVER_FIELD_NOISE_KERNELS_H_

#include "glm/glm.hpp"
#include "server/field/fade.h"
#include "server/field/noise.h"
#include "server/field/permutation.h"

namespace eddy {

// Noise3Cell: the lattice set-up of one 3D point (noise.h's Cell per axis
// and the fade weights), shared by every channel evaluated there.
template <typename T>
struct Noise3Cell {
  int X, Y, Z;   // lattice cell, wrapped to 0..255
  T fx, fy, fz;  // position inside the cell, in [0, 1)
  T u, v, w;     // fade weights
  T du, dv, dw;  // fade derivatives

  explicit Noise3Cell(const glm::vec<3, T>& x, NoiseFade fade = NoiseFade::kQuintic) {
    using namespace noise_internal;
    X = Cell(x.x, &fx);
    Y = Cell(x.y, &fy);
    Z = Cell(x.z, &fz);
    u = Fade(fade, fx), v = Fade(fade, fy), w = Fade(fade, fz);
    du = DFade(fade, fx), dv = DFade(fade, fy), dw = DFade(fade, fz);
  }
};

namespace noise_internal {

// Gradient vectors of Grad3 as a table, for the hand-written kernel.
template <typename T>
struct Grad3Table {
  static constexpr T kX[16] = {1, -1, 1, -1, 1, -1, 1, -1, 0, 0, 0, 0, 1, 0, -1, 0};
  static constexpr T kY[16] = {1, 1, -1, -1, 0, 0, 0, 0, 1, -1, 1, -1, 1, -1, 1, -1};
  static constexpr T kZ[16] = {0, 0, 0, 0, 1, 1, -1, -1, 1, 1, -1, -1, 0, 1, 0, -1};
};

// The trilinear part of Noise3Gradient (fbm_kernels.cc does the same
// arithmetic on vectors). Corner k = (i, j, l),
// k = i + 2j + 4l, has value val[k] = g·(f - k) and gradient g = (gx, gy,
// gz)[k]; the value is the reference's nested lerps (it equals Noise3
// to rounding), the gradient the product rule through the same lerps.
template <typename T>
inline T Noise3Lerps(const T (&val)[8], const T (&gx)[8], const T (&gy)[8], const T (&gz)[8], T u,
                     T v, T w, T du, T dv, T dw, T* grad_x, T* grad_y, T* grad_z) {
  // Along x: 4 lerps with weight u(fx).
  T vx[4], ax[4], ay[4], az[4];
  for (int k = 0; k < 4; ++k) {
    const int a = 2 * k, b = 2 * k + 1;
    const T diff = val[b] - val[a];
    vx[k] = val[a] + u * diff;
    ax[k] = gx[a] + u * (gx[b] - gx[a]) + du * diff;
    ay[k] = gy[a] + u * (gy[b] - gy[a]);
    az[k] = gz[a] + u * (gz[b] - gz[a]);
  }
  // Along y: 2 lerps with weight v(fy).
  T vy[2], bx[2], by[2], bz[2];
  for (int k = 0; k < 2; ++k) {
    const int a = 2 * k, b = 2 * k + 1;
    const T diff = vx[b] - vx[a];
    vy[k] = vx[a] + v * diff;
    bx[k] = ax[a] + v * (ax[b] - ax[a]);
    by[k] = ay[a] + v * (ay[b] - ay[a]) + dv * diff;
    bz[k] = az[a] + v * (az[b] - az[a]);
  }
  // Along z: weight w(fz).
  const T diff = vy[1] - vy[0];
  *grad_x = bx[0] + w * (bx[1] - bx[0]);
  *grad_y = by[0] + w * (by[1] - by[0]);
  *grad_z = bz[0] + w * (bz[1] - bz[0]) + dw * diff;
  return vy[0] + w * diff;
}

}  // namespace noise_internal

// Noise3Gradient: the hand-written kernel. Returns the noise value of
// permutation `p` at the cell's point and writes its gradient. The value is
// computed by the reference's nested lerps (it equals Noise3 to
// rounding); the gradient by the product rule through the same lerps.
template <typename T>
inline T Noise3Gradient(const Permutation& p, const Noise3Cell<T>& c, glm::vec<3, T>* gradient) {
  using G = noise_internal::Grad3Table<T>;
  const int A = p[c.X] + c.Y, AA = p[A] + c.Z, AB = p[A + 1] + c.Z;
  const int B = p[c.X + 1] + c.Y, BA = p[B] + c.Z, BB = p[B + 1] + c.Z;
  const int hashes[8] = {p[AA], p[BA], p[AB], p[BB], p[AA + 1], p[BA + 1], p[AB + 1], p[BB + 1]};
  // Corner k = (i, j, l) with k = i + 2j + 4l: value g·(f - k) and gradient g.
  T val[8], gx[8], gy[8], gz[8];
  for (int k = 0; k < 8; ++k) {
    const int h = hashes[k] & 15;
    gx[k] = G::kX[h];
    gy[k] = G::kY[h];
    gz[k] = G::kZ[h];
    const T rx = (k & 1) ? c.fx - T(1) : c.fx;
    const T ry = (k & 2) ? c.fy - T(1) : c.fy;
    const T rz = (k & 4) ? c.fz - T(1) : c.fz;
    val[k] = gx[k] * rx + gy[k] * ry + gz[k] * rz;
  }
  return noise_internal::Noise3Lerps(val, gx, gy, gz, c.u, c.v, c.w, c.du, c.dv, c.dw, &gradient->x,
                                     &gradient->y, &gradient->z);
}

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_NOISE_KERNELS_H_
