// Forward-mode derivatives for the field code.
//
// A Jet carries a value together with its derivatives with respect to N
// independent variables (the spatial coordinates). Field code written once
// over a generic scalar S (T, Jet1<T, N> or Jet2<T, N>) then yields values,
// gradients and Hessians from the same formulas, exactly (no finite
// differences): the product rule for spatially varying band weights and the
// derivatives of the obstacle modulation come out by construction.
//
//   Jet1<T, N>: value and gradient.
//   Jet2<T, N>: value, gradient and (symmetric) Hessian.
//
// Example:
//   auto x = Jet2<double, 3>::Variable(1.5, 0);   // x, dx/dx = 1
//   auto f = x * x * x;                           // f.d[0] = 3x^2, f.h[0][0] = 6x
//
// Branches (floor, min, comparisons) are taken on the value part with
// ValueOf(); derivatives are those of the branch taken.

#ifndef EDDY_SERVER_FIELD_JET_H_
#define EDDY_SERVER_FIELD_JET_H_

#include <cmath>

namespace eddy {

template <typename T, int N>
struct Jet1 {
  using Scalar = T;
  static constexpr int kOrder = 1;

  T v = 0;
  T d[N] = {};

  Jet1() = default;
  Jet1(T value) : v(value) {}  // NOLINT: constants convert implicitly.

  // The i-th independent variable at `value`.
  static Jet1 Variable(T value, int i) {
    Jet1 j(value);
    j.d[i] = 1;
    return j;
  }

  // f(this) given f, f' and f'' at the value (f'' is unused at order 1).
  Jet1 Apply(T f, T df, T /*ddf*/) const {
    Jet1 r(f);
    for (int i = 0; i < N; ++i) r.d[i] = df * d[i];
    return r;
  }

  Jet1& operator+=(const Jet1& b) {
    v += b.v;
    for (int i = 0; i < N; ++i) d[i] += b.d[i];
    return *this;
  }
  Jet1& operator-=(const Jet1& b) {
    v -= b.v;
    for (int i = 0; i < N; ++i) d[i] -= b.d[i];
    return *this;
  }
  Jet1& operator*=(T s) {
    v *= s;
    for (int i = 0; i < N; ++i) d[i] *= s;
    return *this;
  }
  friend Jet1 operator*(const Jet1& a, const Jet1& b) {
    Jet1 r(a.v * b.v);
    for (int i = 0; i < N; ++i) r.d[i] = a.v * b.d[i] + a.d[i] * b.v;
    return r;
  }
};

template <typename T, int N>
struct Jet2 {
  using Scalar = T;
  static constexpr int kOrder = 2;

  T v = 0;
  T d[N] = {};
  T h[N][N] = {};  // h[i][j] = d^2/dx_i dx_j, symmetric.

  Jet2() = default;
  Jet2(T value) : v(value) {}  // NOLINT: constants convert implicitly.

  static Jet2 Variable(T value, int i) {
    Jet2 j(value);
    j.d[i] = 1;
    return j;
  }

  // Chain rule: (f∘g)'' = f'(g) g'' + f''(g) g' g'^T.
  Jet2 Apply(T f, T df, T ddf) const {
    Jet2 r(f);
    for (int i = 0; i < N; ++i) {
      r.d[i] = df * d[i];
      for (int j = 0; j < N; ++j) r.h[i][j] = df * h[i][j] + ddf * d[i] * d[j];
    }
    return r;
  }

  Jet2& operator+=(const Jet2& b) {
    v += b.v;
    for (int i = 0; i < N; ++i) {
      d[i] += b.d[i];
      for (int j = 0; j < N; ++j) h[i][j] += b.h[i][j];
    }
    return *this;
  }
  Jet2& operator-=(const Jet2& b) {
    v -= b.v;
    for (int i = 0; i < N; ++i) {
      d[i] -= b.d[i];
      for (int j = 0; j < N; ++j) h[i][j] -= b.h[i][j];
    }
    return *this;
  }
  Jet2& operator*=(T s) {
    v *= s;
    for (int i = 0; i < N; ++i) {
      d[i] *= s;
      for (int j = 0; j < N; ++j) h[i][j] *= s;
    }
    return *this;
  }
  friend Jet2 operator*(const Jet2& a, const Jet2& b) {
    Jet2 r(a.v * b.v);
    for (int i = 0; i < N; ++i) {
      r.d[i] = a.v * b.d[i] + a.d[i] * b.v;
      for (int j = 0; j < N; ++j) {
        r.h[i][j] = a.v * b.h[i][j] + a.h[i][j] * b.v + a.d[i] * b.d[j] + a.d[j] * b.d[i];
      }
    }
    return r;
  }
};

// Operators shared by both jet kinds, written once.
#define EDDY_JET_COMMON_OPERATORS(JetT)                            \
  template <typename T, int N>                                     \
  JetT<T, N> operator+(JetT<T, N> a, const JetT<T, N>& b) {        \
    return a += b;                                                 \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator-(JetT<T, N> a, const JetT<T, N>& b) {        \
    return a -= b;                                                 \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator-(JetT<T, N> a) {                             \
    return a *= T(-1);                                             \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator+(JetT<T, N> a, T b) {                        \
    a.v += b;                                                      \
    return a;                                                      \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator+(T b, JetT<T, N> a) {                        \
    a.v += b;                                                      \
    return a;                                                      \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator-(JetT<T, N> a, T b) {                        \
    a.v -= b;                                                      \
    return a;                                                      \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator-(T b, const JetT<T, N>& a) {                 \
    return -a + b;                                                 \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator*(JetT<T, N> a, T s) {                        \
    return a *= s;                                                 \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator*(T s, JetT<T, N> a) {                        \
    return a *= s;                                                 \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator/(JetT<T, N> a, T s) {                        \
    return a *= (T(1) / s);                                        \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> Reciprocal(const JetT<T, N>& a) {                     \
    const T inv = T(1) / a.v;                                      \
    return a.Apply(inv, -inv * inv, T(2) * inv * inv * inv);       \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> operator/(const JetT<T, N>& a, const JetT<T, N>& b) { \
    return a * Reciprocal(b);                                      \
  }                                                                \
  template <typename T, int N>                                     \
  JetT<T, N> Sqrt(const JetT<T, N>& a) {                           \
    const T s = std::sqrt(a.v);                                    \
    return a.Apply(s, T(0.5) / s, T(-0.25) / (s * a.v));           \
  }                                                                \
  template <typename T, int N>                                     \
  T ValueOf(const JetT<T, N>& a) {                                 \
    return a.v;                                                    \
  }

EDDY_JET_COMMON_OPERATORS(Jet1)
EDDY_JET_COMMON_OPERATORS(Jet2)
#undef EDDY_JET_COMMON_OPERATORS

// Plain scalars take part in the same generic code.
inline float ValueOf(float a) { return a; }
inline double ValueOf(double a) { return a; }
inline float Sqrt(float a) { return std::sqrt(a); }
inline double Sqrt(double a) { return std::sqrt(a); }
inline float Reciprocal(float a) { return 1.0f / a; }
inline double Reciprocal(double a) { return 1.0 / a; }

// ScalarOf<S>::type is the underlying floating-point type of S.
template <typename S>
struct ScalarOf {
  using type = typename S::Scalar;
};
template <>
struct ScalarOf<float> {
  using type = float;
};
template <>
struct ScalarOf<double> {
  using type = double;
};
template <typename S>
using ScalarOfT = typename ScalarOf<S>::type;

}  // namespace eddy

#endif  // EDDY_SERVER_FIELD_JET_H_
