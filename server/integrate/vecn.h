// VecN and MatN: small fixed-size vectors and matrices for integrator state.
//
// The steppers in integrators.h work on state vectors of a few components
// (a 3D position, a (position, velocity) pair of size 6, a 1D decay). These
// types are std::array-backed aggregates: no heap, trivially copyable, and
// every operation loops in a fixed order, so results are bit-reproducible
// under -ffp-contract=off.
//
// Example:
//   VecN<double, 2> y{{1.0, 0.0}};
//   MatN<double, 2> a = MatN<double, 2>::Identity();
//   a(0, 1) = 2.0;
//   VecN<double, 2> x;
//   if (!SolveLinear(a, y, &x)) { /* singular */ }

#ifndef EDDY_SERVER_INTEGRATE_VECN_H_
#define EDDY_SERVER_INTEGRATE_VECN_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace eddy {

// VecN: N components of type T.
template <typename T, int N>
struct VecN {
  static_assert(N > 0, "VecN needs at least one component");
  static constexpr int kSize = N;

  std::array<T, N> c{};  // components; value-initialised to zero

  static constexpr VecN Zero() { return VecN{}; }

  constexpr T& operator[](int i) { return c[i]; }
  constexpr const T& operator[](int i) const { return c[i]; }

  VecN& operator+=(const VecN& o) {
    for (int i = 0; i < N; ++i) c[i] += o.c[i];
    return *this;
  }
  VecN& operator-=(const VecN& o) {
    for (int i = 0; i < N; ++i) c[i] -= o.c[i];
    return *this;
  }
  VecN& operator*=(T s) {
    for (int i = 0; i < N; ++i) c[i] *= s;
    return *this;
  }
  VecN& operator/=(T s) {
    for (int i = 0; i < N; ++i) c[i] /= s;
    return *this;
  }
};

template <typename T, int N>
VecN<T, N> operator+(VecN<T, N> a, const VecN<T, N>& b) {
  return a += b;
}
template <typename T, int N>
VecN<T, N> operator-(VecN<T, N> a, const VecN<T, N>& b) {
  return a -= b;
}
template <typename T, int N>
VecN<T, N> operator-(VecN<T, N> a) {
  for (int i = 0; i < N; ++i) a.c[i] = -a.c[i];
  return a;
}
template <typename T, int N>
VecN<T, N> operator*(T s, VecN<T, N> a) {
  return a *= s;
}
template <typename T, int N>
VecN<T, N> operator*(VecN<T, N> a, T s) {
  return a *= s;
}
template <typename T, int N>
VecN<T, N> operator/(VecN<T, N> a, T s) {
  return a /= s;
}
template <typename T, int N>
bool operator==(const VecN<T, N>& a, const VecN<T, N>& b) {
  return a.c == b.c;
}

// Dot product, summed in index order.
template <typename T, int N>
T Dot(const VecN<T, N>& a, const VecN<T, N>& b) {
  T s = 0;
  for (int i = 0; i < N; ++i) s += a.c[i] * b.c[i];
  return s;
}

// Euclidean norm.
template <typename T, int N>
T Norm(const VecN<T, N>& a) {
  return std::sqrt(Dot(a, a));
}

// True if every component is finite.
template <typename T, int N>
bool IsFinite(const VecN<T, N>& a) {
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(a.c[i])) return false;
  }
  return true;
}

// Concat(a, b) = (a_0..a_{N-1}, b_0..b_{M-1}); Split is its inverse. Used to
// view a second-order system (x, v) as one first-order state of size 2N.
template <typename T, int N, int M>
VecN<T, N + M> Concat(const VecN<T, N>& a, const VecN<T, M>& b) {
  VecN<T, N + M> r;
  for (int i = 0; i < N; ++i) r.c[i] = a.c[i];
  for (int i = 0; i < M; ++i) r.c[N + i] = b.c[i];
  return r;
}
template <typename T, int N, int M>
void Split(const VecN<T, N + M>& r, VecN<T, N>* a, VecN<T, M>* b) {
  for (int i = 0; i < N; ++i) a->c[i] = r.c[i];
  for (int i = 0; i < M; ++i) b->c[i] = r.c[N + i];
}

// MatN: an N x N matrix, row-major: m[i * N + j] is row i, column j.
// (Unlike GLM, which is column-major.) A Jacobian J of f has
// J(i, j) = ∂f_i/∂y_j, so J * dy ≈ df.
template <typename T, int N>
struct MatN {
  static_assert(N > 0, "MatN needs at least one row");
  static constexpr int kSize = N;

  std::array<T, N * N> m{};  // value-initialised to zero

  static constexpr MatN Zero() { return MatN{}; }
  static MatN Identity() {
    MatN r;
    for (int i = 0; i < N; ++i) r.m[i * N + i] = T(1);
    return r;
  }

  T& operator()(int i, int j) { return m[i * N + j]; }
  const T& operator()(int i, int j) const { return m[i * N + j]; }
};

template <typename T, int N>
VecN<T, N> operator*(const MatN<T, N>& a, const VecN<T, N>& x) {
  VecN<T, N> r;
  for (int i = 0; i < N; ++i) {
    T s = 0;
    for (int j = 0; j < N; ++j) s += a.m[i * N + j] * x.c[j];
    r.c[i] = s;
  }
  return r;
}
template <typename T, int N>
MatN<T, N> operator*(const MatN<T, N>& a, const MatN<T, N>& b) {
  MatN<T, N> r;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      T s = 0;
      for (int k = 0; k < N; ++k) s += a.m[i * N + k] * b.m[k * N + j];
      r.m[i * N + j] = s;
    }
  }
  return r;
}
template <typename T, int N>
MatN<T, N> operator+(MatN<T, N> a, const MatN<T, N>& b) {
  for (int i = 0; i < N * N; ++i) a.m[i] += b.m[i];
  return a;
}
template <typename T, int N>
MatN<T, N> operator-(MatN<T, N> a, const MatN<T, N>& b) {
  for (int i = 0; i < N * N; ++i) a.m[i] -= b.m[i];
  return a;
}
template <typename T, int N>
MatN<T, N> operator*(T s, MatN<T, N> a) {
  for (int i = 0; i < N * N; ++i) a.m[i] *= s;
  return a;
}

// SolveLinear solves a x = b by Gaussian elimination with partial (row)
// pivoting (Golub & Van Loan, Matrix Computations, 4th ed., Alg. 3.4.1).
// Returns true and writes *x on success. Returns false, leaving *x
// unchanged, if a is singular to working precision: a pivot of magnitude
// <= N * epsilon * max|a_ij|, or any non-finite entry on the way.
// REQUIRES: x != nullptr.
template <typename T, int N>
bool SolveLinear(MatN<T, N> a, VecN<T, N> b, VecN<T, N>* x) {
  T scale = 0;
  for (int i = 0; i < N * N; ++i) {
    if (!std::isfinite(a.m[i])) return false;
    scale = std::max(scale, std::abs(a.m[i]));
  }
  if (!(scale > 0) || !IsFinite(b)) return false;
  const T tiny = T(N) * std::numeric_limits<T>::epsilon() * scale;

  // Forward elimination.
  for (int k = 0; k < N; ++k) {
    int p = k;
    for (int i = k + 1; i < N; ++i) {
      if (std::abs(a(i, k)) > std::abs(a(p, k))) p = i;
    }
    if (!(std::abs(a(p, k)) > tiny)) return false;
    if (p != k) {
      for (int j = 0; j < N; ++j) std::swap(a(k, j), a(p, j));
      std::swap(b.c[k], b.c[p]);
    }
    for (int i = k + 1; i < N; ++i) {
      const T l = a(i, k) / a(k, k);
      a(i, k) = 0;
      for (int j = k + 1; j < N; ++j) a(i, j) -= l * a(k, j);
      b.c[i] -= l * b.c[k];
    }
  }
  // Back substitution.
  VecN<T, N> r;
  for (int i = N - 1; i >= 0; --i) {
    T s = b.c[i];
    for (int j = i + 1; j < N; ++j) s -= a(i, j) * r.c[j];
    r.c[i] = s / a(i, i);
  }
  if (!IsFinite(r)) return false;
  *x = r;
  return true;
}

// Determinant by the same elimination (product of the pivots, with the sign
// of the row permutation). Returns 0 when a pivot is exactly zero.
template <typename T, int N>
T Determinant(MatN<T, N> a) {
  T det = 1;
  for (int k = 0; k < N; ++k) {
    int p = k;
    for (int i = k + 1; i < N; ++i) {
      if (std::abs(a(i, k)) > std::abs(a(p, k))) p = i;
    }
    if (a(p, k) == T(0)) return T(0);
    if (p != k) {
      for (int j = 0; j < N; ++j) std::swap(a(k, j), a(p, j));
      det = -det;
    }
    det *= a(k, k);
    for (int i = k + 1; i < N; ++i) {
      const T l = a(i, k) / a(k, k);
      for (int j = k + 1; j < N; ++j) a(i, j) -= l * a(k, j);
    }
  }
  return det;
}

}  // namespace eddy

#endif  // EDDY_SERVER_INTEGRATE_VECN_H_
