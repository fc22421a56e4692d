// Obstacles for curl noise (Bridson, Hourihan, Nordenstam, "Curl-Noise for
// Procedural Fluid Flow", SIGGRAPH 2007, section 2.4).
//
// Shapes (sphere, axis-aligned box, plane; in 2D: circle, rectangle, line)
// and their union give a signed distance d(x) (negative inside) and the
// outward normal n = ∇d. The potential is modulated with the ramp
//   r(s) = 15/8 s - 10/8 s^3 + 3/8 s^5 for |s| < 1, ±1 outside,
// at s = d / d0 (d0 = influence distance):
//   2D: ψ' = r(d/d0) ψ
//   3D: ψ' = α ψ + (1 - α) n (n·ψ),  α = r(d/d0)
// so the flow has zero normal velocity on every surface and stays
// divergence-free (it is still a curl). Where d >= d0 (outside every
// shape's influence band) r = 1 and ψ' = ψ exactly: the modulation is
// skipped there, and the potential is the unmodulated one bit for bit.
//
// Everything is written over a generic scalar S so that gradients and
// Hessians of d and n (needed for the exact velocity and Jacobian) come from
// the same formulas via jets. The union takes the nearest shape; its
// distance is only C0 on the medial surface between two shapes.

#ifndef EDDY_SERVER_FIELD_OBSTACLES_H_
#define EDDY_SERVER_FIELD_OBSTACLES_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "absl/status/status.h"
#include "server/field/jet.h"

namespace eddy {

enum class ShapeKind { kSphere, kBox, kPlane };

// The smallest influence distance d0: the Jacobian has terms in 1/d0^2,
// which overflowed (inf) for d0 near 1e-300; at 1e-6 they stay below 1e12.
inline constexpr double kMinObstacleInfluence = 1e-6;

struct Shape {
  ShapeKind kind = ShapeKind::kSphere;
  std::array<double, 3> center = {0, 0, 0};              // sphere, box; world units
  double radius = 0.5;                                   // sphere; (0, 1e6]
  std::array<double, 3> half_extents = {0.5, 0.5, 0.5};  // box; each (0, 1e6]
  std::array<double, 3> normal = {0, 1, 0};              // plane; outward, normalised on use
  double offset = 0;  // plane: points with n·x = offset are on the surface
};

constexpr int kMaxShapes = 64;

struct ObstacleParams {
  std::vector<Shape> shapes;  // at most kMaxShapes; empty = no obstacles
  double influence = 0.5;     // d0, world units, [kMinObstacleInfluence, 1e6]
};

// OK, or INVALID_ARGUMENT naming the field (with `prefix`), value and range.
absl::Status ValidateObstacleParams(const ObstacleParams& params, int dimension,
                                    const std::string& prefix = "");

// Ramp r(s) of Bridson 2007 over scalar S.
template <typename S>
S ObstacleRamp(const S& s) {
  using T = ScalarOfT<S>;
  const T v = ValueOf(s);
  if (v >= T(1)) return S(T(1));
  if (v <= T(-1)) return S(T(-1));
  const T v2 = v * v;
  const T r = v * (T(15) / 8 + v2 * (T(-10) / 8 + v2 * (T(3) / 8)));
  const T one_minus = T(1) - v2;
  if constexpr (std::is_floating_point_v<S>) {
    return r;
  } else {
    return s.Apply(r, T(15) / 8 * one_minus * one_minus, T(-7.5) * v * one_minus);
  }
}

// The union of shapes in D dimensions, converted to evaluation type T.
template <typename T, int D>
class Obstacles {
 public:
  // REQUIRES: ValidateObstacleParams(params, D).ok().
  explicit Obstacles(const ObstacleParams& params) : influence_(T(params.influence)) {
    for (const Shape& s : params.shapes) {
      Prim p;
      p.kind = s.kind;
      double len = 0;
      for (int k = 0; k < D; ++k) len += s.normal[k] * s.normal[k];
      len = std::sqrt(len);
      for (int k = 0; k < D; ++k) {
        p.center[k] = T(s.center[k]);
        p.half[k] = T(s.half_extents[k]);
        p.normal[k] = T(len > 0 ? s.normal[k] / len : (k == 1 ? 1 : 0));
      }
      p.radius = T(s.radius);
      p.offset = T(s.offset);
      prims_.push_back(p);
    }
  }

  bool empty() const { return prims_.empty(); }
  T influence() const { return influence_; }

  // Signed distance to the nearest shape (negative inside) and its outward
  // unit normal, over scalar S. REQUIRES: !empty().
  template <typename S>
  void Distance(const std::array<S, D>& x, S* d, std::array<S, D>* n) const {
    for (size_t i = 0; i < prims_.size(); ++i) {
      S di(T(0));
      std::array<S, D> ni{};
      PrimDistance(prims_[i], x, &di, &ni);
      if (i == 0 || ValueOf(di) < ValueOf(*d)) {
        *d = di;
        *n = ni;
      }
    }
  }

  // Whether x (over any scalar S: its value is used) is in the influence
  // band, d(x) / d0 < 1, where the ramp differs from 1. The test is the
  // ramp's own (ObstacleRamp of d * (1 / d0)).
  template <typename S>
  bool Influences(const std::array<S, D>& x) const {
    std::array<T, D> xv;
    for (int k = 0; k < D; ++k) xv[k] = ValueOf(x[k]);
    return Distance(xv) * (T(1) / influence_) < T(1);
  }

  // A filter for Influences() at n points (x[k][i]): may[i] = 0 only where
  // Influences() is false. It has no square roots or branches, so the
  // compiler vectorises it; per shape it tests a set the band lies in: a
  // plane's own test, a sphere's ball of radius (radius + d0)(1 + 2^-10), a
  // box grown by d0 (1 + 2^-10) along each axis (a box's distance is at
  // least each axis's |x_k - c_k| - h_k). The margin covers the rounding of
  // the exact test many times over. A NaN coordinate passes (the exact test
  // decides: a box ignores a NaN axis when another is outside).
  // REQUIRES: !empty().
  void MayInfluenceBlock(int n, const T* const* x, uint8_t* may) const {
    std::fill(may, may + n, uint8_t{0});
    const T margin = T(1) + T(1) / T(1024);
    for (const Prim& p : prims_) {
      switch (p.kind) {
        case ShapeKind::kSphere: {
          const T lim = (p.radius + influence_) * margin;
          const T lim2 = lim * lim;
          for (int i = 0; i < n; ++i) {
            T r2(0);
            for (int k = 0; k < D; ++k) {
              const T r = x[k][i] - p.center[k];
              r2 += r * r;
            }
            may[i] |= static_cast<uint8_t>(!(r2 > lim2));
          }
          break;
        }
        case ShapeKind::kPlane: {
          const T inv = T(1) / influence_;
          for (int i = 0; i < n; ++i) {
            T s = -p.offset;
            for (int k = 0; k < D; ++k) s += x[k][i] * p.normal[k];
            may[i] |= static_cast<uint8_t>(s * inv < T(1));
          }
          break;
        }
        case ShapeKind::kBox: {
          const T lim = influence_ * margin;
          for (int i = 0; i < n; ++i) {
            uint8_t near = 1;
            for (int k = 0; k < D; ++k) {
              near &= static_cast<uint8_t>(!(std::abs(x[k][i] - p.center[k]) - p.half[k] > lim));
            }
            may[i] |= near;
          }
          break;
        }
      }
    }
  }

  // Distance only (plain scalar), e.g. for respawning particles: the value
  // of Distance(x, &d, &n) bit for bit, without the normal (no divisions).
  T Distance(const std::array<T, D>& x) const {
    T d = 0;
    for (size_t i = 0; i < prims_.size(); ++i) {
      const T di = PrimDistanceValue(prims_[i], x);
      if (i == 0 || di < d) d = di;
    }
    return d;
  }

 private:
  struct Prim {
    ShapeKind kind;
    T center[D], half[D], normal[D];
    T radius, offset;
  };

  // PrimDistance's distance alone, with the same value arithmetic.
  static T PrimDistanceValue(const Prim& p, const std::array<T, D>& x) {
    switch (p.kind) {
      case ShapeKind::kSphere: {
        T r2(0);
        for (int k = 0; k < D; ++k) {
          const T r = x[k] - p.center[k];
          r2 += r * r;
        }
        return r2 <= T(0) ? -p.radius : std::sqrt(r2) - p.radius;
      }
      case ShapeKind::kPlane: {
        T s = -p.offset;
        for (int k = 0; k < D; ++k) s += x[k] * p.normal[k];
        return s;
      }
      case ShapeKind::kBox: {
        T q[D];
        bool outside = false;
        int nearest = 0;
        for (int k = 0; k < D; ++k) {
          const T r = x[k] - p.center[k];
          q[k] = r * (r < T(0) ? T(-1) : T(1)) - p.half[k];
          if (q[k] > T(0)) outside = true;
          if (q[k] > q[nearest]) nearest = k;
        }
        if (!outside) return q[nearest];
        T m2(0);
        for (int k = 0; k < D; ++k) {
          if (q[k] > T(0)) m2 += q[k] * q[k];
        }
        return std::sqrt(m2);
      }
    }
    return T(0);
  }

  template <typename S>
  static void PrimDistance(const Prim& p, const std::array<S, D>& x, S* d, std::array<S, D>* n) {
    switch (p.kind) {
      case ShapeKind::kSphere: {
        std::array<S, D> r;
        S r2(T(0));
        for (int k = 0; k < D; ++k) {
          r[k] = x[k] - p.center[k];
          r2 += r[k] * r[k];
        }
        if (ValueOf(r2) <= T(0)) {  // the centre: any direction is a normal
          *d = S(-p.radius);
          for (int k = 0; k < D; ++k) (*n)[k] = S(T(k == 0 ? 1 : 0));
          return;
        }
        const S rho = Sqrt(r2);
        const S inv = Reciprocal(rho);
        *d = rho - p.radius;
        for (int k = 0; k < D; ++k) (*n)[k] = r[k] * inv;
        return;
      }
      case ShapeKind::kPlane: {
        S s(-p.offset);
        for (int k = 0; k < D; ++k) {
          s += x[k] * p.normal[k];
          (*n)[k] = S(p.normal[k]);
        }
        *d = s;
        return;
      }
      case ShapeKind::kBox: {
        // q_k = |x_k - c_k| - b_k; outside: d = |max(q, 0)|; inside: max q_k.
        std::array<S, D> q;
        T sign[D];
        bool outside = false;
        int nearest = 0;
        for (int k = 0; k < D; ++k) {
          const S r = x[k] - p.center[k];
          sign[k] = ValueOf(r) < T(0) ? T(-1) : T(1);
          q[k] = r * sign[k] - p.half[k];
          if (ValueOf(q[k]) > T(0)) outside = true;
          if (ValueOf(q[k]) > ValueOf(q[nearest])) nearest = k;
        }
        if (!outside) {
          *d = q[nearest];
          for (int k = 0; k < D; ++k) (*n)[k] = S(T(k == nearest ? sign[k] : 0));
          return;
        }
        S m2(T(0));
        for (int k = 0; k < D; ++k) {
          if (ValueOf(q[k]) > T(0)) m2 += q[k] * q[k];
        }
        const S dist = Sqrt(m2);
        const S inv = Reciprocal(dist);
        *d = dist;
        for (int k = 0; k < D; ++k) {
          (*n)[k] = ValueOf(q[k]) > T(0) ? q[k] * inv * sign[k] : S(T(0));
        }
        return;
      }
    }
  }

  T influence_;
  std::vector<Prim> prims_;
};

// Bridson's modulation of a vector potential (3D) in place, over scalar S.
template <typename T, typename S>
void ModulatePotential3(const Obstacles<T, 3>& obstacles, const std::array<S, 3>& x,
                        std::array<S, 3>* psi) {
  if (!obstacles.Influences(x)) return;  // r = 1: the identity
  S d(T(0));
  std::array<S, 3> n{};
  obstacles.Distance(x, &d, &n);
  const S alpha = ObstacleRamp(d * (T(1) / obstacles.influence()));
  const S n_dot_psi = n[0] * (*psi)[0] + n[1] * (*psi)[1] + n[2] * (*psi)[2];
  const S beta = (T(1) - alpha) * n_dot_psi;
  for (int k = 0; k < 3; ++k) (*psi)[k] = alpha * (*psi)[k] + beta * n[k];
}

// The ramp r(d(x)/d0) at x. REQUIRES: obstacles.Influences(x) (else r = 1).
template <typename T, int D, typename S, size_t N>
S RampAt(const Obstacles<T, D>& obstacles, const std::array<S, N>& x) {
  static_assert(N == D, "one coordinate per axis");
  S d(T(0));
  std::array<S, N> n{};
  obstacles.Distance(x, &d, &n);
  return ObstacleRamp(d * (T(1) / obstacles.influence()));
}

// Bridson's modulation of a scalar potential (2D) in place.
template <typename T, typename S>
void ModulatePotential2(const Obstacles<T, 2>& obstacles, const std::array<S, 2>& x, S* psi) {
  if (!obstacles.Influences(x)) return;  // r = 1: the identity
  *psi = RampAt(obstacles, x) * *psi;
}

// The ramp applied to a plain vector field (noise_vector.h) in place:
// v' = r(d/d0) v, each component scaled as ModulatePotential2 scales a
// scalar potential. Zero on the surface, but not tangential there.
// REQUIRES: obstacles.Influences(x) (the caller tests it on plain values,
// before building jets).
template <typename T, int D, typename S, size_t N>
void RampVector(const Obstacles<T, D>& obstacles, const std::array<S, N>& x, std::array<S, N>* v) {
  const S r = RampAt(obstacles, x);
  for (int k = 0; k < D; ++k) (*v)[k] = r * (*v)[k];
}

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_OBSTACLES_H_
