// The fades of gradient noise: the interpolants that blend a lattice cell's
// corner contributions, with their first and second derivatives.
//
//   CubicFade(t)    = 3t^2 - 2t^3                              (Perlin 1985)
//   QuinticFade(t)  = 6t^5 - 15t^4 + 10t^3                     (Perlin 2002)
//   NonicFade(t)    = 70t^9 - 315t^8 + 540t^7 - 420t^6 + 126t^5
// All map [0, 1] onto [0, 1] with S(0) = 0, S(1) = 1, S(1 - t) = 1 - S(t);
// the cubic's first derivative vanishes at 0 and 1 but not its second
// (S''(0) = 6, S''(1) = -6: noise is C1), the quintic's first and second
// (noise is C2), the nonic's first four (noise is C4). D... and DD... are the first
// and second derivatives. Fade(kind, t) chooses by NoiseFade, on plain
// scalars or on jets (jet.h), whose derivatives it carries by the chain rule.
//
// The polynomials are evaluated exactly as written below (Horner forms), so
// noise built on them is reproducible bit for bit.

#ifndef EDDY_SERVER_FIELD_FADE_H_
#define EDDY_SERVER_FIELD_FADE_H_

#include <type_traits>

#include "server/field/jet.h"

namespace eddy {

// NoiseFade: the interpolant of the lattice. kQuintic is Perlin 2002's:
// the noise is C2, so curl-noise velocity is C1 and its second derivative
// jumps across lattice faces (an RK4 step that crosses one loses its fourth
// order). kNonic is the C4 interpolant: the noise is C4 and the velocity
// C3, so high-order integrators keep their order. kCubic is Perlin 1985's
// smoothstep: the noise is only C1 (its gradient is continuous, its Hessian
// jumps across lattice faces), so curl-noise velocity is C0 and its
// Jacobian jumps there. Seed-0 equality with Perlin's reference
// implementation holds for kQuintic; every fade uses the same lattice,
// permutation and gradients.
enum class NoiseFade { kQuintic, kNonic, kCubic };

// CubicFade: t^2 (3 - 2t), with derivatives 6t (1 - t) and 6 - 12t.
template <typename T>
inline T CubicFade(T t) {
  return t * t * (T(3) - T(2) * t);
}
template <typename T>
inline T DCubicFade(T t) {
  return T(6) * t * (T(1) - t);
}
template <typename T>
inline T DDCubicFade(T t) {
  return T(6) - T(12) * t;
}

// QuinticFade: t^3 (t (6t - 15) + 10), with derivatives
// 30 t^2 (t (t - 2) + 1) = 30 t^2 (1-t)^2 and 60 t (2t^2 - 3t + 1).
template <typename T>
inline T QuinticFade(T t) {
  return t * t * t * (t * (t * T(6) - T(15)) + T(10));
}
template <typename T>
inline T DQuinticFade(T t) {
  return T(30) * t * t * (t * (t - T(2)) + T(1));
}
template <typename T>
inline T DDQuinticFade(T t) {
  return T(60) * t * (T(2) * t * t - T(3) * t + T(1));
}

// NonicFade: t^5 (126 + t (-420 + t (540 + t (-315 + 70t)))), with
// derivatives 630 a^4 and 2520 a^3 (1 - 2t), where a = t (1 - t).
template <typename T>
inline T NonicFade(T t) {
  return t * t * t * t * t * (T(126) + t * (T(-420) + t * (T(540) + t * (T(-315) + t * T(70)))));
}
template <typename T>
inline T DNonicFade(T t) {
  const T a = t * (T(1) - t);
  return T(630) * a * a * a * a;
}
template <typename T>
inline T DDNonicFade(T t) {
  const T a = t * (T(1) - t);
  return T(2520) * a * a * a * (T(1) - T(2) * t);
}

// Fade, DFade, DDFade: the interpolant `kind` and its derivatives at t.
// REQUIRES: kind is one of NoiseFade's enumerators (ValidateFbmParams).
template <typename T, std::enable_if_t<std::is_floating_point_v<T>, int> = 0>
inline T Fade(NoiseFade kind, T t) {
  switch (kind) {
    case NoiseFade::kQuintic:
      return QuinticFade(t);
    case NoiseFade::kNonic:
      return NonicFade(t);
    case NoiseFade::kCubic:
      return CubicFade(t);
  }
  return QuinticFade(t);
}
template <typename T>
inline T DFade(NoiseFade kind, T t) {
  switch (kind) {
    case NoiseFade::kQuintic:
      return DQuinticFade(t);
    case NoiseFade::kNonic:
      return DNonicFade(t);
    case NoiseFade::kCubic:
      return DCubicFade(t);
  }
  return DQuinticFade(t);
}
template <typename T>
inline T DDFade(NoiseFade kind, T t) {
  switch (kind) {
    case NoiseFade::kQuintic:
      return DDQuinticFade(t);
    case NoiseFade::kNonic:
      return DDNonicFade(t);
    case NoiseFade::kCubic:
      return DDCubicFade(t);
  }
  return DDQuinticFade(t);
}

// Fade of a jet: the value Fade(kind, t.v) with the derivatives of t
// carried through DFade and DDFade (chain rule).
template <typename T, int N>
inline Jet1<T, N> Fade(NoiseFade kind, const Jet1<T, N>& t) {
  return t.Apply(Fade(kind, t.v), DFade(kind, t.v), DDFade(kind, t.v));
}
template <typename T, int N>
inline Jet2<T, N> Fade(NoiseFade kind, const Jet2<T, N>& t) {
  return t.Apply(Fade(kind, t.v), DFade(kind, t.v), DDFade(kind, t.v));
}

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_FADE_H_
