#include "server/field/fade.h"

#include <cmath>

#include "gtest/gtest.h"
#include "server/field/jet.h"

namespace eddy {
namespace {

TEST(Fade, NonicIsC4WithConsistentDerivatives) {
  EXPECT_EQ(NonicFade(0.0), 0.0);
  EXPECT_EQ(NonicFade(1.0), 1.0);
  EXPECT_NEAR(NonicFade(0.5), 0.5, 1e-15);  // symmetric: S(1-t) = 1 - S(t)
  const double h = 1e-5;
  for (double t = 0.05; t < 1; t += 0.05) {
    EXPECT_NEAR(DNonicFade(t), (NonicFade(t + h) - NonicFade(t - h)) / (2 * h), 1e-8);
    EXPECT_NEAR(DDNonicFade(t), (DNonicFade(t + h) - DNonicFade(t - h)) / (2 * h), 1e-6);
    // Coefficients up to 540 cancel: a few hundred ulps of 1.
    EXPECT_NEAR(NonicFade(1 - t), 1 - NonicFade(t), 1e-13);
  }
  // C4 at the ends: S(t) = 126 t^5 + ..., so the fourth forward difference
  // at 0 divided by e^4 is ~ S^(4)(2e) = 126 * 120 * 2e: it shrinks like e,
  // and halving e halves it (a C3 interpolant would leave it constant).
  auto d4 = [](double e) {
    return (NonicFade(4 * e) - 4 * NonicFade(3 * e) + 6 * NonicFade(2 * e) - 4 * NonicFade(e) +
            NonicFade(0.0)) /
           std::pow(e, 4);
  };
  EXPECT_NEAR(d4(1e-3) / d4(5e-4), 2.0, 0.05);  // the t^6 term shifts it by ~1%
  EXPECT_EQ(DNonicFade(0.0), 0.0);
  EXPECT_EQ(DDNonicFade(1.0), 0.0);
}

TEST(Fade, QuinticIsPerlinsC2InterpolantWithConsistentDerivatives) {
  EXPECT_EQ(QuinticFade(0.0), 0.0);
  EXPECT_EQ(QuinticFade(1.0), 1.0);
  EXPECT_EQ(QuinticFade(0.5), 0.5);
  const double h = 1e-5;
  for (double t = 0.05; t < 1; t += 0.05) {
    // 6t^5 - 15t^4 + 10t^3 expanded, independently of the Horner form; terms
    // up to 15 cancel, so a few ulps of 15.
    EXPECT_NEAR(QuinticFade(t), 6 * std::pow(t, 5) - 15 * std::pow(t, 4) + 10 * std::pow(t, 3),
                1e-14);
    EXPECT_NEAR(DQuinticFade(t), (QuinticFade(t + h) - QuinticFade(t - h)) / (2 * h), 1e-8);
    EXPECT_NEAR(DDQuinticFade(t), (DQuinticFade(t + h) - DQuinticFade(t - h)) / (2 * h), 1e-7);
    EXPECT_NEAR(QuinticFade(1 - t), 1 - QuinticFade(t), 1e-15);
  }
  // C2, not C3: the first and second derivatives vanish at both ends, the
  // third is 60 there.
  EXPECT_EQ(DQuinticFade(0.0), 0.0);
  EXPECT_EQ(DQuinticFade(1.0), 0.0);
  EXPECT_EQ(DDQuinticFade(0.0), 0.0);
  EXPECT_EQ(DDQuinticFade(1.0), 0.0);
  EXPECT_NEAR(DDQuinticFade(1e-4) / 1e-4, 60.0, 0.02);
}

TEST(Fade, CubicIsPerlins1985SmoothstepAndOnlyC1) {
  // 3t^2 - 2t^3: values at 0, 1/2, 1 are exact in binary.
  EXPECT_EQ(CubicFade(0.0), 0.0);
  EXPECT_EQ(CubicFade(0.5), 0.5);
  EXPECT_EQ(CubicFade(1.0), 1.0);
  // S'(t) = 6t(1 - t): 0 at both ends, 3/2 at the middle.
  EXPECT_EQ(DCubicFade(0.0), 0.0);
  EXPECT_EQ(DCubicFade(1.0), 0.0);
  EXPECT_EQ(DCubicFade(0.5), 1.5);
  // S''(t) = 6 - 12t: +6 and -6 at the ends (not 0: the noise is C1, not
  // C2), 0 at the middle.
  EXPECT_EQ(DDCubicFade(0.0), 6.0);
  EXPECT_EQ(DDCubicFade(1.0), -6.0);
  EXPECT_EQ(DDCubicFade(0.5), 0.0);
  const double h = 1e-5;
  for (double t = 0.05; t < 1; t += 0.05) {
    // The expanded polynomial, independently of the factored form: terms up
    // to 3 cancel, a few ulps of 3.
    EXPECT_NEAR(CubicFade(t), 3 * t * t - 2 * t * t * t, 1e-15);
    // Central differences of a cubic: the error is h^2/6 S''' = 2e-10
    // (S''' = -12), plus rounding 1e-16/h = 1e-11.
    EXPECT_NEAR(DCubicFade(t), (CubicFade(t + h) - CubicFade(t - h)) / (2 * h), 1e-9);
    // S' is quadratic: its central difference is exact up to rounding.
    EXPECT_NEAR(DDCubicFade(t), (DCubicFade(t + h) - DCubicFade(t - h)) / (2 * h), 1e-9);
    EXPECT_NEAR(CubicFade(1 - t), 1 - CubicFade(t), 1e-15);
  }
  // One-sided second differences at t = 0 see S''(0+): 6 - 12e exactly for
  // the cubic (so within 2e-3 at e = 1e-4), 60e for the quintic (its
  // S''(0) = 0), the values the noise's Hessian jumps by across a face.
  const double e = 1e-4;
  EXPECT_NEAR((CubicFade(2 * e) - 2 * CubicFade(e) + CubicFade(0.0)) / (e * e), 6.0, 2e-3);
  EXPECT_NEAR((QuinticFade(2 * e) - 2 * QuinticFade(e) + QuinticFade(0.0)) / (e * e), 0.0, 1e-2);
}

TEST(Fade, KindChoosesTheInterpolantOnScalarsAndJets) {
  using J2 = Jet2<double, 1>;
  for (double t = 0.1; t < 1; t += 0.2) {
    EXPECT_EQ(Fade(NoiseFade::kQuintic, t), QuinticFade(t));
    EXPECT_EQ(DFade(NoiseFade::kQuintic, t), DQuinticFade(t));
    EXPECT_EQ(DDFade(NoiseFade::kQuintic, t), DDQuinticFade(t));
    EXPECT_EQ(Fade(NoiseFade::kNonic, t), NonicFade(t));
    EXPECT_EQ(DFade(NoiseFade::kNonic, t), DNonicFade(t));
    EXPECT_EQ(DDFade(NoiseFade::kNonic, t), DDNonicFade(t));
    EXPECT_EQ(Fade(NoiseFade::kCubic, t), CubicFade(t));
    EXPECT_EQ(DFade(NoiseFade::kCubic, t), DCubicFade(t));
    EXPECT_EQ(DDFade(NoiseFade::kCubic, t), DDCubicFade(t));
    // A jet in s with t(s) = 3s: the chain rule scales the first derivative
    // by 3 and the second by 9.
    const J2 s = J2::Variable(t / 3, 0) * 3.0;
    for (const NoiseFade kind : {NoiseFade::kQuintic, NoiseFade::kNonic, NoiseFade::kCubic}) {
      const J2 f = Fade(kind, s);
      EXPECT_EQ(f.v, Fade(kind, s.v));
      EXPECT_NEAR(f.d[0], 3 * DFade(kind, s.v), 1e-12);
      EXPECT_NEAR(f.h[0][0], 9 * DDFade(kind, s.v), 1e-11);
    }
  }
}

}  // namespace
}  // namespace eddy
