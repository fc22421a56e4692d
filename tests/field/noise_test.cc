#include "server/field/noise.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "gtest/gtest.h"
#include "server/field/jet.h"
#include "server/field/noise_kernels.h"
#include "server/field/permutation.h"
#include "server/util/rng.h"
#include "tests/field/random_point.h"

namespace eddy {
namespace {

// Ken Perlin's 2002 reference implementation (ImprovedNoise.java), ported
// line for line with its own copy of the table: the oracle for seed 0.
class ReferenceNoise {
 public:
  ReferenceNoise() {
    static const int permutation[] = {
        151, 160, 137, 91,  90,  15,  131, 13,  201, 95,  96,  53,  194, 233, 7,   225, 140, 36,
        103, 30,  69,  142, 8,   99,  37,  240, 21,  10,  23,  190, 6,   148, 247, 120, 234, 75,
        0,   26,  197, 62,  94,  252, 219, 203, 117, 35,  11,  32,  57,  177, 33,  88,  237, 149,
        56,  87,  174, 20,  125, 136, 171, 168, 68,  175, 74,  165, 71,  134, 139, 48,  27,  166,
        77,  146, 158, 231, 83,  111, 229, 122, 60,  211, 133, 230, 220, 105, 92,  41,  55,  46,
        245, 40,  244, 102, 143, 54,  65,  25,  63,  161, 1,   216, 80,  73,  209, 76,  132, 187,
        208, 89,  18,  169, 200, 196, 135, 130, 116, 188, 159, 86,  164, 100, 109, 198, 173, 186,
        3,   64,  52,  217, 226, 250, 124, 123, 5,   202, 38,  147, 118, 126, 255, 82,  85,  212,
        207, 206, 59,  227, 47,  16,  58,  17,  182, 189, 28,  42,  223, 183, 170, 213, 119, 248,
        152, 2,   44,  154, 163, 70,  221, 153, 101, 155, 167, 43,  172, 9,   129, 22,  39,  253,
        19,  98,  108, 110, 79,  113, 224, 232, 178, 185, 112, 104, 218, 246, 97,  228, 251, 34,
        242, 193, 238, 210, 144, 12,  191, 179, 162, 241, 81,  51,  145, 235, 249, 14,  239, 107,
        49,  192, 214, 31,  181, 199, 106, 157, 184, 84,  204, 176, 115, 121, 50,  45,  127, 4,
        150, 254, 138, 236, 205, 93,  222, 114, 67,  29,  24,  72,  243, 141, 128, 195, 78,  66,
        215, 61,  156, 180};
    for (int i = 0; i < 256; i++) p[256 + i] = p[i] = permutation[i];
  }
  double noise(double x, double y, double z) const {
    int X = (int)std::floor(x) & 255, Y = (int)std::floor(y) & 255, Z = (int)std::floor(z) & 255;
    x -= std::floor(x);
    y -= std::floor(y);
    z -= std::floor(z);
    double u = fade(x), v = fade(y), w = fade(z);
    int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z, B = p[X + 1] + Y, BA = p[B] + Z,
        BB = p[B + 1] + Z;
    return lerp(
        w,
        lerp(v, lerp(u, grad(p[AA], x, y, z), grad(p[BA], x - 1, y, z)),
             lerp(u, grad(p[AB], x, y - 1, z), grad(p[BB], x - 1, y - 1, z))),
        lerp(v, lerp(u, grad(p[AA + 1], x, y, z - 1), grad(p[BA + 1], x - 1, y, z - 1)),
             lerp(u, grad(p[AB + 1], x, y - 1, z - 1), grad(p[BB + 1], x - 1, y - 1, z - 1))));
  }

  // Perlin 1985's interpolation on the same lattice, table and gradients,
  // written independently of noise.h's nested lerps: the sum over the eight
  // corners c of the tensor-product weight prod_k s_k(c) (s_k = S(f_k) if
  // c_k = 1, else 1 - S(f_k), S(t) = 3t^2 - 2t^3) times the corner's
  // gradient dotted with f - c. Equal to the lerps up to rounding.
  double noise_1985(double x, double y, double z) const {
    const double f[3] = {x - std::floor(x), y - std::floor(y), z - std::floor(z)};
    const int cell[3] = {(int)std::floor(x) & 255, (int)std::floor(y) & 255,
                         (int)std::floor(z) & 255};
    double sum = 0;
    for (int c = 0; c < 8; ++c) {
      const int i = c & 1, j = (c >> 1) & 1, k = (c >> 2) & 1;
      const int hash = p[p[p[cell[0] + i] + cell[1] + j] + cell[2] + k];
      double weight = 1;
      const int bits[3] = {i, j, k};
      for (int a = 0; a < 3; ++a) {
        const double s = 3 * f[a] * f[a] - 2 * f[a] * f[a] * f[a];
        weight *= bits[a] ? s : 1 - s;
      }
      sum += weight * grad(hash, f[0] - i, f[1] - j, f[2] - k);
    }
    return sum;
  }

 private:
  static double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
  static double lerp(double t, double a, double b) { return a + t * (b - a); }
  static double grad(int hash, double x, double y, double z) {
    int h = hash & 15;
    double u = h < 8 ? x : y, v = h < 4 ? y : h == 12 || h == 14 ? x : z;
    return ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v);
  }
  int p[512];
};

TEST(Noise3, ReferenceValueFromPaper) {
  const Permutation p(0);
  EXPECT_NEAR(Noise3(p, 3.14, 42.0, 7.0), 0.13691995878400012, 1e-15);
  EXPECT_NEAR(Noise3(p, glm::dvec3(3.14, 42, 7), nullptr), 0.13691995878400012, 1e-15);
}

TEST(Noise3, SeedZeroEqualsReferenceImplementationAtManyPoints) {
  const ReferenceNoise ref;
  const Permutation p(0);
  SplitMix64 rng(42);
  double max_err_generic = 0, max_err_kernel = 0, max_err_float = 0;
  for (int i = 0; i < 5000; ++i) {
    const glm::dvec3 x = RandomPoint(rng, i < 2500 ? 8.0 : 600.0);
    const double r = ref.noise(x.x, x.y, x.z);
    max_err_generic = std::max(max_err_generic, std::abs(Noise3(p, x.x, x.y, x.z) - r));
    max_err_kernel = std::max(max_err_kernel, std::abs(Noise3(p, x, nullptr) - r));
    if (i < 2500) {  // float keeps ~7 digits of a coordinate of magnitude 8
      const float f = Noise3(p, glm::vec3(x), nullptr);
      const double rf = ref.noise(float(x.x), float(x.y), float(x.z));
      max_err_float = std::max(max_err_float, std::abs(double(f) - rf));
    }
  }
  EXPECT_LT(max_err_generic, 1e-12);
  EXPECT_LT(max_err_kernel, 1e-12);
  EXPECT_LT(max_err_float, 1e-5);  // float rounding of ~30 operations on values <= 8
}

TEST(Noise3, SeedZeroEqualsReferenceImplementationBitForBit) {
  // Both forms of Noise3 perform the reference's operations in its order
  // (-ffp-contract=off), so a client can reproduce seed-0 values exactly.
  const ReferenceNoise ref;
  const Permutation p(0);
  SplitMix64 rng(43);
  for (int i = 0; i < 20000; ++i) {
    const glm::dvec3 x = RandomPoint(rng, i < 10000 ? 8.0 : 600.0);
    const double r = ref.noise(x.x, x.y, x.z);
    ASSERT_EQ(Noise3(p, x.x, x.y, x.z), r) << i;
    ASSERT_EQ(Noise3(p, x), r) << i;
  }
}

TEST(Noise, VectorFormsEqualScalarFormsBitForBit) {
  const Permutation p(5);
  SplitMix64 rng(44);
  for (int i = 0; i < 20000; ++i) {
    const glm::dvec3 a = RandomPoint(rng, 300), b = RandomPoint(rng, 300);
    ASSERT_EQ(Noise2(p, glm::dvec2(a.x, a.y)), Noise2(p, a.x, a.y)) << i;
    ASSERT_EQ(Noise3(p, a), Noise3(p, a.x, a.y, a.z)) << i;
    ASSERT_EQ(Noise4(p, glm::dvec4(a, b.x)), Noise4(p, a.x, a.y, a.z, b.x)) << i;
    const glm::vec3 f(a), g(b);
    ASSERT_EQ(Noise2(p, glm::vec2(f.x, f.y)), Noise2(p, f.x, f.y)) << i;
    ASSERT_EQ(Noise3(p, f), Noise3(p, f.x, f.y, f.z)) << i;
    ASSERT_EQ(Noise4(p, glm::vec4(f, g.x)), Noise4(p, f.x, f.y, f.z, g.x)) << i;
  }
}

// The analytic gradient of Noise<D> at x against central differences.
template <int D>
void ExpectGradientMatchesCentralDifferences(const Permutation& p, const glm::vec<D, double>& x) {
  const double h = 1e-6;
  glm::vec<D, double> g;
  Noise<D>(p, x, &g);
  for (int k = 0; k < D; ++k) {
    glm::vec<D, double> xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    const double fd = (Noise<D>(p, xp) - Noise<D>(p, xm)) / (2 * h);
    // Central difference error ~ h^2 |f'''| + eps/h: about 1e-9 here.
    ASSERT_NEAR(g[k], fd, 1e-7) << D << "D at axis " << k;
  }
}

TEST(Noise3, GradientMatchesCentralDifferences) {
  const Permutation p(7);
  SplitMix64 rng(3);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_NO_FATAL_FAILURE(ExpectGradientMatchesCentralDifferences<3>(p, RandomPoint(rng, 20)))
        << "point " << i;
  }
}

TEST(Noise2And4, GradientsMatchCentralDifferences) {
  const Permutation p(11);
  SplitMix64 rng(5);
  for (int i = 0; i < 500; ++i) {
    const glm::dvec3 a = RandomPoint(rng, 20);
    const glm::dvec3 b = RandomPoint(rng, 20);
    ASSERT_NO_FATAL_FAILURE(ExpectGradientMatchesCentralDifferences<2>(p, glm::dvec2(a.x, a.y)))
        << "point " << i;
    ASSERT_NO_FATAL_FAILURE(
        ExpectGradientMatchesCentralDifferences<4>(p, glm::dvec4(a.x, a.y, a.z, b.x)))
        << "point " << i;
  }
}

TEST(Noise3, HessianFromJetsMatchesDifferencesOfGradient) {
  const Permutation p(0);
  SplitMix64 rng(9);
  using J2 = Jet2<double, 3>;
  const double h = 1e-6;
  for (int i = 0; i < 300; ++i) {
    const glm::dvec3 x = RandomPoint(rng, 10);
    const J2 n = Noise3(p, J2::Variable(x.x, 0), J2::Variable(x.y, 1), J2::Variable(x.z, 2));
    glm::dvec3 g;
    EXPECT_NEAR(n.v, Noise3(p, x, &g), 1e-14);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(n.d[k], g[k], 1e-13);
    for (int j = 0; j < 3; ++j) {
      glm::dvec3 xp = x, xm = x, gp, gm;
      xp[j] += h;
      xm[j] -= h;
      Noise3(p, xp, &gp);
      Noise3(p, xm, &gm);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(n.h[k][j], (gp[k] - gm[k]) / (2 * h), 2e-6);
    }
  }
}

TEST(Noise3, NonicNoiseGradientAndHessianAreExactAndThirdDerivativeContinuous) {
  const Permutation p(3);
  SplitMix64 rng(21);
  using J2 = Jet2<double, 3>;
  auto hessian = [&](const glm::dvec3& x) {
    return Noise3(p, J2::Variable(x.x, 0), J2::Variable(x.y, 1), J2::Variable(x.z, 2),
                  NoiseFade::kNonic);
  };
  const double h = 1e-6;
  double worst_jump_nonic = 0, worst_jump_quintic = 0;
  for (int i = 0; i < 300; ++i) {
    glm::dvec3 x = RandomPoint(rng, 10);
    glm::dvec3 g;
    const double v = Noise3Gradient(p, Noise3Cell<double>(x, NoiseFade::kNonic), &g);
    const J2 n = hessian(x);
    ASSERT_NEAR(n.v, v, 1e-14);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(n.d[k], g[k], 1e-13);
    for (int k = 0; k < 3; ++k) {
      glm::dvec3 xp = x, xm = x;
      xp[k] += h;
      xm[k] -= h;
      ASSERT_NEAR(n.d[k],
                  (Noise3(p, xp.x, xp.y, xp.z, NoiseFade::kNonic) -
                   Noise3(p, xm.x, xm.y, xm.z, NoiseFade::kNonic)) /
                      (2 * h),
                  1e-7);
    }
    // Third derivative along an axis, by differences of the exact Hessian on
    // both sides of a lattice plane: continuous for nonic, jumps for quintic.
    const int axis = i % 3;
    x[axis] = std::round(x[axis]);
    const double d = 1e-4;
    auto third = [&](double sign, NoiseFade fade) {
      glm::dvec3 a = x, b = x;
      a[axis] += sign * d;
      b[axis] += sign * 2 * d;
      auto hess = [&](const glm::dvec3& q) {
        return Noise3(p, J2::Variable(q.x, 0), J2::Variable(q.y, 1), J2::Variable(q.z, 2), fade)
            .h[axis][axis];
      };
      return sign * (hess(b) - hess(a)) / d;
    };
    worst_jump_nonic = std::max(
        worst_jump_nonic, std::abs(third(1, NoiseFade::kNonic) - third(-1, NoiseFade::kNonic)));
    worst_jump_quintic = std::max(worst_jump_quintic, std::abs(third(1, NoiseFade::kQuintic) -
                                                               third(-1, NoiseFade::kQuintic)));
  }
  EXPECT_LT(worst_jump_nonic, 0.05);    // O(d) from the one-sided differences
  EXPECT_GT(worst_jump_quintic, 10.0);  // the quintic's third derivative jumps (±60 f')
}

TEST(Noise3, CubicFadeEqualsAnIndependentPerlin1985Interpolation) {
  const ReferenceNoise ref;
  const Permutation p(0);  // the reference's table
  SplitMix64 rng(85);
  double worst = 0;
  for (int i = 0; i < 5000; ++i) {
    const glm::dvec3 x = RandomPoint(rng, i < 2500 ? 8.0 : 600.0);
    const double r = ref.noise_1985(x.x, x.y, x.z);
    worst = std::max(worst, std::abs(Noise3(p, x.x, x.y, x.z, NoiseFade::kCubic) - r));
    glm::dvec3 g;
    worst = std::max(worst,
                     std::abs(Noise3Gradient(p, Noise3Cell<double>(x, NoiseFade::kCubic), &g) - r));
  }
  // Two orders of summation of terms of size <= 3, at fractions computed
  // from coordinates up to 600 (the fraction's own rounding is shared): a
  // few ulps of 3.
  EXPECT_LT(worst, 1e-14);
  // Different from the quintic's noise (the fade matters): at 3.14, 42, 7
  // only the x fade is not 0 or 1, and at 0.14 the fades differ by 0.031
  // (cubic 0.0533, quintic 0.0220).
  EXPECT_GT(std::abs(Noise3(p, 3.14, 42.0, 7.0, NoiseFade::kCubic) - 0.13691995878400012), 1e-3);
  // Zero at lattice points, as every gradient noise.
  for (int i = 0; i < 100; ++i) {
    const glm::dvec3 x = glm::round(RandomPoint(rng, 300));
    ASSERT_EQ(Noise3(p, x.x, x.y, x.z, NoiseFade::kCubic), 0.0) << i;
    ASSERT_EQ(Noise2(p, x.x, x.y, NoiseFade::kCubic), 0.0) << i;
    ASSERT_EQ(Noise4(p, x.x, x.y, x.z, x.x + x.y, NoiseFade::kCubic), 0.0) << i;
  }
}

TEST(Noise3, CubicFadeNoiseIsC1ItsHessianJumpsAcrossLatticeFaces) {
  const Permutation p(3);
  SplitMix64 rng(31);
  using J2 = Jet2<double, 3>;
  auto jet = [&](const glm::dvec3& q, NoiseFade fade) {
    return Noise3(p, J2::Variable(q.x, 0), J2::Variable(q.y, 1), J2::Variable(q.z, 2), fade);
  };
  auto value = [&](const glm::dvec3& q) { return Noise3(p, q.x, q.y, q.z, NoiseFade::kCubic); };
  const double h = 1e-6;
  double sum_jump2_cubic = 0, worst_jump_quintic = 0, worst_gradient_jump = 0;
  double worst_one_sided = 0;
  const int kPoints = 300;
  for (int i = 0; i < kPoints; ++i) {
    glm::dvec3 x = RandomPoint(rng, 10);
    // Inside a cell: the jets' gradient and Hessian are the derivatives of
    // the value (central differences, error h^2 |n'''| ~ 1e-11 plus
    // rounding 1e-16/h = 1e-10 and 1e-16/h^2... of the gradient: 1e-10).
    const J2 n = jet(x, NoiseFade::kCubic);
    glm::dvec3 g;
    ASSERT_NEAR(n.v, Noise3Gradient(p, Noise3Cell<double>(x, NoiseFade::kCubic), &g), 1e-14);
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(n.d[k], g[k], 1e-13);
      glm::dvec3 xp = x, xm = x;
      xp[k] += h;
      xm[k] -= h;
      ASSERT_NEAR(n.d[k], (value(xp) - value(xm)) / (2 * h), 1e-8);
      const J2 np = jet(xp, NoiseFade::kCubic), nm = jet(xm, NoiseFade::kCubic);
      for (int j = 0; j < 3; ++j) ASSERT_NEAR(n.h[j][k], (np.d[j] - nm.d[j]) / (2 * h), 1e-7);
    }
    // On a lattice face x_axis = integer.
    const int axis = i % 3;
    x[axis] = std::round(x[axis]);
    const double eps = 1e-9;
    glm::dvec3 lo = x, hi = x;
    lo[axis] -= eps;
    hi[axis] += eps;
    const J2 below = jet(lo, NoiseFade::kCubic), above = jet(hi, NoiseFade::kCubic);
    // C1: the exact gradient is continuous (it moves by |H| 2 eps ~ 1e-8).
    for (int k = 0; k < 3; ++k) {
      worst_gradient_jump = std::max(worst_gradient_jump, std::abs(below.d[k] - above.d[k]));
    }
    // One-sided differences of the value agree: each is ∂n/∂x_axis at the
    // face plus O(d) |n''| / 2 with |n''| <= ~20.
    const double d = 1e-5;
    glm::dvec3 xf = x, xb = x;
    xf[axis] += d;
    xb[axis] -= d;
    const double forward = (value(xf) - value(x)) / d, backward = (value(x) - value(xb)) / d;
    worst_one_sided = std::max(worst_one_sided, std::abs(forward - backward));
    // Not C2: ∂²n/∂x_axis² jumps. In the cell above the face the fade's
    // S''(0) = 6 multiplies the difference of the two corner layers, below
    // S''(1) = -6 does: a jump of O(6 |g|) that vanishes only by accident.
    const double jump = above.h[axis][axis] - below.h[axis][axis];
    sum_jump2_cubic += jump * jump;
    const J2 qa = jet(hi, NoiseFade::kQuintic), qb = jet(lo, NoiseFade::kQuintic);
    worst_jump_quintic =
        std::max(worst_jump_quintic, std::abs(qa.h[axis][axis] - qb.h[axis][axis]));
  }
  EXPECT_LT(worst_gradient_jump, 1e-6);
  EXPECT_LT(worst_one_sided, 1e-3);  // 2 * d * 20 / 2 = 2e-4, with margin
  // The RMS jump is O(1) (measured 5.5); 1 is far above anything continuous
  // could give (the quintic's below: its S''(0) = S''(1) = 0, so its
  // Hessian moves by |n'''| 2 eps ~ 1e-7).
  EXPECT_GT(std::sqrt(sum_jump2_cubic / kPoints), 1.0);
  EXPECT_LT(worst_jump_quintic, 1e-5);
}

TEST(Noise3, ContinuousAcrossLatticeCells) {
  // Value and gradient agree on both sides of every cell face (C1; the fade
  // makes the noise C2). Approach integer planes from both sides.
  const Permutation p(0);
  SplitMix64 rng(13);
  const double eps = 1e-9;
  for (int i = 0; i < 1000; ++i) {
    glm::dvec3 x = RandomPoint(rng, 30);
    const int axis = i % 3;
    x[axis] = std::round(x[axis]);
    glm::dvec3 lo = x, hi = x, glo, ghi;
    lo[axis] -= eps;
    hi[axis] += eps;
    const double vlo = Noise3(p, lo, &glo), vhi = Noise3(p, hi, &ghi);
    // |∇n| <= ~3, so values differ by at most ~6e-9 across 2e-9.
    ASSERT_NEAR(vlo, vhi, 1e-8) << i;
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(glo[k], ghi[k], 1e-6) << i;
  }
  // Noise vanishes at lattice points.
  EXPECT_EQ(Noise3(p, 3.0, -4.0, 250.0), 0.0);
}

TEST(Noise3, RangeAndNonTrivialVariance) {
  const Permutation p(5);
  SplitMix64 rng(17);
  double sum2 = 0, max_abs = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double v = Noise3(p, RandomPoint(rng, 50), nullptr);
    sum2 += v * v;
    max_abs = std::max(max_abs, std::abs(v));
  }
  EXPECT_LE(max_abs, 1.1);
  const double rms = std::sqrt(sum2 / n);
  EXPECT_GT(rms, 0.1);
  EXPECT_LT(rms, 0.5);
}

// Far coordinates: the wrapped coordinate of x, floor(x) mod 256 plus the
// fraction, computed with fmod (exact), for checking the lattice wrap.
template <typename T>
T Wrapped(T x) {
  const T f = std::floor(x);
  T cell = std::fmod(f, T(256));
  if (cell < 0) cell += T(256);
  return cell + (x - f);
}

// Far coordinates of both signs, past 2^53 and 2^63 and up to the largest
// value, with cells other than 0 where the format allows them.
template <typename T>
std::vector<T> FarCoordinates() {
  const T max = std::numeric_limits<T>::max();
  std::vector<T> xs = {T(1e20), T(-1e20), T(0x1p63), T(-0x1p63), T(0x1p62), max, -max};
  if constexpr (std::is_same_v<T, double>) {
    xs.push_back(-1e300);
    xs.push_back(0x1p55 + 40);     // cell 40: the spacing of doubles there is 8
    xs.push_back(-(0x1p55 + 40));  // cell 216
    xs.push_back(0x1p51 + 37.5);   // cell 37, fraction 0.5
  } else {
    xs.push_back(0x1p24f + 40);     // cell 40: the spacing of floats there is 2
    xs.push_back(-(0x1p24f + 40));  // cell 216
    xs.push_back(0x1p20f + 37.5f);  // cell 37, fraction 0.5
  }
  return xs;
}

// Noise at a far coordinate on each axis is finite and equals the noise at
// the wrapped coordinate (bit for bit: the cells and fractions are equal),
// for the generic noise in 2D, 3D and 4D and for the 3D kernel.
template <typename T>
void ExpectFarNoiseEqualsWrappedNoise() {
  const Permutation p(5);
  const T y = T(0.37), z = T(0.71), w = T(-0.45);
  for (const T x : FarCoordinates<T>()) {
    const T r = Wrapped(x);
    ASSERT_GE(r, T(0)) << x;
    ASSERT_LT(r, T(256)) << x;
    for (int axis = 0; axis < 4; ++axis) {
      glm::vec<4, T> far(y, z, w, T(0.2)), near = far;
      far[axis] = x;
      near[axis] = r;
      const T n4 = Noise4(p, far.x, far.y, far.z, far.w);
      EXPECT_TRUE(std::isfinite(n4)) << x << " axis " << axis;
      EXPECT_EQ(n4, Noise4(p, near.x, near.y, near.z, near.w)) << x << " axis " << axis;
      if (axis > 2) continue;
      const T n3 = Noise3(p, far.x, far.y, far.z);
      EXPECT_TRUE(std::isfinite(n3)) << x << " axis " << axis;
      EXPECT_EQ(n3, Noise3(p, near.x, near.y, near.z)) << x << " axis " << axis;
      glm::vec<3, T> g_far, g_near;
      const T k3 = Noise3(p, glm::vec<3, T>(far), &g_far);
      EXPECT_EQ(k3, Noise3(p, glm::vec<3, T>(near), &g_near)) << x << " axis " << axis;
      EXPECT_EQ(g_far, g_near) << x << " axis " << axis;
      EXPECT_TRUE(std::isfinite(g_far.x + g_far.y + g_far.z)) << x << " axis " << axis;
      if (axis > 1) continue;
      const T n2 = Noise2(p, far.x, far.y);
      EXPECT_TRUE(std::isfinite(n2)) << x << " axis " << axis;
      EXPECT_EQ(n2, Noise2(p, near.x, near.y)) << x << " axis " << axis;
    }
  }
}

TEST(Noise, FarCoordinatesWrapExactlyDouble) { ExpectFarNoiseEqualsWrappedNoise<double>(); }
TEST(Noise, FarCoordinatesWrapExactlyFloat) { ExpectFarNoiseEqualsWrappedNoise<float>(); }

TEST(Noise, FarCoordinatesKeepTheirCell) {
  // The cells themselves, so that a wrap to 0 everywhere would fail.
  double frac;
  EXPECT_EQ(noise_internal::Cell(0x1p55 + 40, &frac), 40);
  EXPECT_EQ(noise_internal::Cell(-(0x1p55 + 40), &frac), 216);
  EXPECT_EQ(noise_internal::Cell(0x1p51 + 37.5, &frac), 37);
  EXPECT_EQ(frac, 0.5);
  EXPECT_EQ(noise_internal::Cell(-0x1p63, &frac), 0);
  EXPECT_EQ(noise_internal::Cell(std::numeric_limits<double>::max(), &frac), 0);
  EXPECT_EQ(frac, 0.0);
  float ffrac;
  EXPECT_EQ(noise_internal::Cell(0x1p24f + 40, &ffrac), 40);
  EXPECT_EQ(noise_internal::Cell(-std::numeric_limits<float>::max(), &ffrac), 0);
}

TEST(Noise, NonFiniteCoordinatesHaveCellZeroAndNanNoise) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const double x : {inf, -inf, nan}) {
    double frac;
    EXPECT_EQ(noise_internal::Cell(x, &frac), 0) << x;
    EXPECT_TRUE(std::isnan(frac)) << x;
    float ffrac;
    EXPECT_EQ(noise_internal::Cell(static_cast<float>(x), &ffrac), 0) << x;
    EXPECT_TRUE(std::isnan(Noise3(Permutation(0), x, 0.5, 0.5))) << x;
  }
}


// The lecture's "nearest-neighbor linear gradients" against noise itself:
// every fade has f(0) = f'(0) = 0, so at a lattice point p the noise's
// analytic gradient is g_p, the corner's gradient; near p (within the
// half-cell around it) the nearest-gradient noise is exactly g_p · (x − p).
template <int D>
void CheckNearestGradientAgainstNoiseAtLatticePoints() {
  const Permutation perm(7);
  SplitMix64 rng(11);
  auto uniform = [&rng](double lo, double hi) { return lo + (hi - lo) * rng.NextDouble(); };
  for (int trial = 0; trial < 200; ++trial) {
    glm::vec<D, double> p;
    std::array<double, D> x;
    glm::vec<D, double> dx;
    for (int k = 0; k < D; ++k) {
      p[k] = std::floor(uniform(-300, 300));
      dx[k] = uniform(-0.49, 0.49);
      x[k] = p[k] + dx[k];
    }
    glm::vec<D, double> g;
    EXPECT_EQ(Noise<D>(perm, p, &g), 0);  // noise vanishes at lattice points
    std::array<double, D> gradient;
    const double value = NearestGradientNoise<D>(perm, x, &gradient);
    double expected = 0;
    for (int k = 0; k < D; ++k) {
      expected += g[k] * dx[k];
      EXPECT_EQ(gradient[k], g[k]) << D << "D, trial " << trial << ", axis " << k;
    }
    // x = p + dx rounds dx by up to half an ulp of |p| <= 300 (3e-14).
    EXPECT_NEAR(value, expected, 1e-12) << D << "D, trial " << trial;
  }
}

TEST(NearestGradientNoise, IsTheCornerGradientsLinearFunctionIn2D3D4D) {
  CheckNearestGradientAgainstNoiseAtLatticePoints<2>();
  CheckNearestGradientAgainstNoiseAtLatticePoints<3>();
  CheckNearestGradientAgainstNoiseAtLatticePoints<4>();
}

// Zero at lattice points, and discontinuous across a cell's mid-line:
// the limits from either side are g_p · (x − p) and g_q · (x − q) for the
// two different nearest points, while Perlin noise (any fade) is continuous.
TEST(NearestGradientNoise, JumpsAcrossMidLinesWhereNoiseIsContinuous) {
  const Permutation perm(0);
  int jumps = 0;
  for (int cell = 0; cell < 64; ++cell) {
    const double y = 0.3 + cell;  // a row across the mid-line x = cell + 1/2
    const double eps = 1e-9;
    const double left = NearestGradientNoise<2>(perm, {cell + 0.5 - eps, y});
    const double right = NearestGradientNoise<2>(perm, {cell + 0.5 + eps, y});
    if (std::abs(right - left) > 0.05) ++jumps;
    const double smooth_left = Noise2(perm, cell + 0.5 - eps, y);
    const double smooth_right = Noise2(perm, cell + 0.5 + eps, y);
    EXPECT_NEAR(smooth_left, smooth_right, 1e-8);  // |∇noise| <= ~3: O(eps)
    EXPECT_EQ(NearestGradientNoise<2>(perm, {static_cast<double>(cell), 5.0}), 0);
  }
  // The two corners' gradients differ at most mid-lines (8 directions).
  EXPECT_GT(jumps, 40);
}

}  // namespace
}  // namespace eddy
