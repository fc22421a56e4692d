#include "server/field/fbm.h"

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "server/field/curl.h"
#include "server/field/fade.h"
#include "server/field/fbm_kernels.h"
#include "server/field/jet.h"
#include "server/field/noise.h"
#include "server/field/permutation.h"
#include "server/util/rng.h"
#include "tests/field/random_point.h"

namespace eddy {
namespace {

// Four bands with every feature on: per-band weights and a turbulence
// region with per-band gains.
FbmParams WeightedWithRegion(Spectrum spectrum) {
  FbmParams p;
  p.octaves = 4;
  p.frequency = 0.7;
  p.lacunarity = 2.3;
  p.spectrum = spectrum;
  p.gain = 0.6;
  p.exponent = 5.0 / 6.0;
  p.amplitude = 1.3;
  p.band_weights = {1.0, 0.5, 2.0, 0.75};
  p.region.enabled = true;
  p.region.center = {0.5, -0.25, 0.3};
  p.region.radius = 1.2;
  p.region.falloff = 0.9;
  p.region.band_gain = {1.0, 3.0, 0.5, 6.0};
  return p;
}

// The fBm value as fbm.h's comment specifies it, written from the comment
// alone (its own shift table, amplitudes and region blend).
template <typename T, int D>
T DocumentedFbm(const FbmParams& params, const Permutation& perm, const std::array<T, D>& x,
                bool has_time, T w) {
  const double shift[4] = {0.3183098861837907, 0.5772156649015329, 0.7071067811865476,
                           0.2360679774997897};
  const auto& r = params.region;
  T s = 0;
  if (r.enabled) {
    T r2 = 0;
    for (int k = 0; k < D; ++k) {
      const T d = x[k] - T(r.center[k]);
      r2 += d * d;
    }
    const T u = (T(r.radius) - std::sqrt(r2)) * T(1 / r.falloff) + T(0.5);
    s = r2 <= 0 ? T(1) : u <= 0 ? T(0) : u >= 1 ? T(1) : QuinticFade(u);
  }
  T value = 0;
  for (int i = 0; i < params.octaves; ++i) {
    const T f = T(params.frequency * std::pow(params.lacunarity, i));
    const double a =
        params.spectrum == Spectrum::kGain
            ? params.amplitude * std::pow(params.gain, i)
            : params.amplitude * std::pow(params.lacunarity, -(params.exponent + 1) * i);
    const double c = params.band_weights.empty() ? 1.0 : params.band_weights[i];
    const T g = T(r.band_gain.empty() ? r.gain_inside : r.band_gain[i]);
    std::array<T, 4> q{};
    for (int k = 0; k < D; ++k) q[k] = x[k] * f + T(i) * T(shift[k]);
    q[D] = w + T(i) * T(shift[D]);
    T band;
    if (D == 2) {
      band = has_time ? Noise3(perm, q[0], q[1], q[2], params.fade)
                      : Noise2(perm, q[0], q[1], params.fade);
    } else {
      band = has_time ? Noise4(perm, q[0], q[1], q[2], q[3], params.fade)
                      : Noise3(perm, q[0], q[1], q[2], params.fade);
    }
    band = band * T(a * c);
    if (r.enabled) band = band * (s * (g - T(1)) + T(1));
    value += band;
  }
  return value;
}

template <typename T, int D>
void ExpectFbmNoiseFollowsDocumentedFormula() {
  const Permutation perm(17);
  SplitMix64 rng(18);
  for (const Spectrum spectrum : {Spectrum::kGain, Spectrum::kPowerLaw}) {
    for (const NoiseFade fade : {NoiseFade::kQuintic, NoiseFade::kNonic}) {
      FbmParams params = WeightedWithRegion(spectrum);
      params.fade = fade;
      ASSERT_TRUE(ValidateFbmParams(params).ok());
      const FbmBands<T> bands(params);
      for (int i = 0; i < 300; ++i) {
        const glm::dvec3 p = RandomPoint(rng, 3);
        std::array<T, D> x;
        for (int k = 0; k < D; ++k) x[k] = T(p[k]);
        const T w = T(rng.NextDouble() * 10) * T(1 / 2.5);  // t * T(1 / time_scale)
        ASSERT_EQ(FbmNoise<D>(bands, perm, x, false, T(0)),
                  (DocumentedFbm<T, D>(params, perm, x, false, T(0))))
            << i;
        ASSERT_EQ(FbmNoise<D>(bands, perm, x, true, w),
                  (DocumentedFbm<T, D>(params, perm, x, true, w)))
            << i;
        // On jets (as when gradients are asked for) the value is the same.
        using J = Jet1<T, D>;
        std::array<J, D> xj;
        for (int k = 0; k < D; ++k) xj[k] = J::Variable(x[k], k);
        ASSERT_EQ(FbmNoise<D>(bands, perm, xj, false, T(0)).v,
                  (DocumentedFbm<T, D>(params, perm, x, false, T(0))))
            << i;
        ASSERT_EQ(FbmNoise<D>(bands, perm, xj, true, w).v,
                  (DocumentedFbm<T, D>(params, perm, x, true, w)))
            << i;
      }
    }
  }
}

TEST(Fbm, ValuesFollowDocumentedFormulaBitForBitOnScalarsAndJets2D) {
  ExpectFbmNoiseFollowsDocumentedFormula<double, 2>();
  ExpectFbmNoiseFollowsDocumentedFormula<float, 2>();
}

TEST(Fbm, ValuesFollowDocumentedFormulaBitForBitOnScalarsAndJets3D) {
  ExpectFbmNoiseFollowsDocumentedFormula<double, 3>();
  ExpectFbmNoiseFollowsDocumentedFormula<float, 3>();
}

TEST(Fbm, BandAmplitudesFollowTheSpectrum) {
  FbmParams p;
  p.octaves = 5;
  p.amplitude = 2;
  p.gain = 0.25;
  std::vector<double> a = BandAmplitudes(p);
  ASSERT_EQ(a.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(a[i], 2 * std::pow(0.25, i)) << i;
  // Power law: the velocity of band i, a_i f_i, falls as f_i^-exponent.
  p.spectrum = Spectrum::kPowerLaw;
  p.lacunarity = 3;
  p.exponent = 0.5;
  a = BandAmplitudes(p);
  for (int i = 1; i < 5; ++i) {
    EXPECT_NEAR((a[i] * std::pow(3.0, i)) / (a[i - 1] * std::pow(3.0, i - 1)), std::pow(3.0, -0.5),
                1e-14)
        << i;
  }
  EXPECT_EQ(a[0], 2.0);
}

TEST(Fbm, RegionBlendIsOneInsideZeroOutsideAndSmoothBetween) {
  FbmParams params = WeightedWithRegion(Spectrum::kGain);
  const FbmBands<double> bands(params);
  const std::array<double, 3> c = {0.5, -0.25, 0.3};
  auto at = [&](double radius, const glm::dvec3& dir) {
    const glm::dvec3 u = glm::normalize(dir);
    return std::array<double, 3>{c[0] + radius * u.x, c[1] + radius * u.y, c[2] + radius * u.z};
  };
  auto blend = [&](const std::array<double, 3>& x) { return FbmRegionBlend<double, 3>(bands, x); };
  SplitMix64 rng(23);
  using J = Jet1<double, 3>;
  const double h = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 dir = RandomPoint(rng, 1);
    // radius 1.2, falloff 0.9: s = 1 up to 0.75, 0 from 1.65, 1/2 at 1.2.
    EXPECT_EQ(blend(at(0.7 * rng.NextDouble(), dir)), 1.0);
    EXPECT_EQ(blend(at(1.66 + rng.NextDouble(), dir)), 0.0);
    EXPECT_NEAR(blend(at(1.2, dir)), 0.5, 1e-15);
    // In the shell the jet gradient matches central differences.
    const std::array<double, 3> x = at(0.8 + 0.8 * rng.NextDouble(), dir);
    const J s = FbmRegionBlend<J, 3>(
        bands, std::array<J, 3>{J::Variable(x[0], 0), J::Variable(x[1], 1), J::Variable(x[2], 2)});
    EXPECT_EQ(s.v, blend(x));
    for (int k = 0; k < 3; ++k) {
      std::array<double, 3> xp = x, xm = x;
      xp[k] += h;
      xm[k] -= h;
      const double fd = (blend(xp) - blend(xm)) / (2 * h);
      ASSERT_NEAR(s.d[k], fd, 1e-7) << i << " axis " << k;
    }
  }
}

// FbmGradient3 (the point kernel) equals FbmNoise on jets to rounding, and
// the SIMD FbmGradientBlock equals FbmGradient3 bit for bit, with the region
// on (simd_test checks every target).
template <typename T>
void ExpectKernelsAgree(double tolerance) {
  const FbmParams params = WeightedWithRegion(Spectrum::kPowerLaw);
  const FbmBands<T> bands(params);
  const Permutation p0(3), p1(4);
  const Permutation* const perms[2] = {&p0, &p1};
  SplitMix64 rng(24);
  constexpr int kN = 50;  // less than a full block
  T x[kN], y[kN], z[kN];
  for (int i = 0; i < kN; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 2.5);
    x[i] = T(q.x), y[i] = T(q.y), z[i] = T(q.z);
  }
  FbmBlock<T> block;
  block.SetPoints(kN, x, y, z);
  FbmGradientBlock(bands, perms, 2, 3, /*has_time=*/false, T(0), &block);
  using J = Jet1<T, 3>;
  for (int i = 0; i < kN; ++i) {
    T value[2];
    glm::vec<3, T> gradient[2];
    FbmGradient3<T, 2>(bands, perms, glm::vec<3, T>(x[i], y[i], z[i]), value, gradient);
    for (int c = 0; c < 2; ++c) {
      ASSERT_EQ(block.value[c][i], value[c]) << i;
      for (int k = 0; k < 3; ++k) ASSERT_EQ(block.gradient[c][k][i], gradient[c][k]) << i;
      const J jet = FbmNoise<3>(
          bands, *perms[c],
          std::array<J, 3>{J::Variable(x[i], 0), J::Variable(y[i], 1), J::Variable(z[i], 2)}, false,
          T(0));
      ASSERT_NEAR(value[c], jet.v, tolerance) << i;
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(gradient[c][k], jet.d[k], 10 * tolerance) << i;
    }
  }
}

TEST(Fbm, PointKernelMatchesJetsAndBlockKernelMatchesPointKernel) {
  ExpectKernelsAgree<double>(1e-13);
  ExpectKernelsAgree<float>(2e-5);
}

// RMS of one band's velocity over a large box (many lattice cells).
double BandRms(const CurlNoiseParams& base, int band) {
  CurlNoiseParams p = base;
  p.only_band = band;
  const CurlNoise3<double> field(p);
  SplitMix64 rng(99);
  double sum = 0;
  const int n = 40000;
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 v = field.Velocity(RandomPoint(rng, 40), 0);
    sum += glm::dot(v, v);
  }
  return std::sqrt(sum / n);
}

TEST(Fbm, KolmogorovSpectrumVelocityBandsFallAsLacunarityToMinusFiveSixths) {
  CurlNoiseParams p;
  p.seed = 21;
  p.fbm.octaves = 4;
  p.fbm.frequency = 0.5;
  p.fbm.lacunarity = 2.0;
  p.fbm.spectrum = Spectrum::kPowerLaw;
  p.fbm.exponent = 5.0 / 6.0;
  const double expected = std::pow(2.0, -5.0 / 6.0);
  double prev = BandRms(p, 0);
  for (int band = 1; band < 4; ++band) {
    const double rms = BandRms(p, band);
    // Sampling 40000 points over >= 40 cells: statistical error ~1-2%.
    EXPECT_NEAR(rms / prev / expected, 1.0, 0.04) << "band " << band;
    prev = rms;
  }
}

TEST(Fbm, InvalidParamsNameTheField) {
  auto expect_error = [](const FbmParams& p, const std::string& needle) {
    const absl::Status s = ValidateFbmParams(p, "fbm.");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << needle;
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
  };
  EXPECT_TRUE(ValidateFbmParams(WeightedWithRegion(Spectrum::kGain)).ok());
  FbmParams p;
  p.octaves = 13;
  expect_error(p, "fbm.octaves = 13 is out of range [1, 12]");
  p = FbmParams();
  p.frequency = 1e4;
  p.octaves = 12;
  expect_error(p, "fbm.frequency * lacunarity^(octaves-1) = ");
  p = FbmParams();
  p.spectrum = Spectrum::kPowerLaw;
  p.exponent = 5;
  expect_error(p, "fbm.exponent = 5");
  p = FbmParams();
  p.fade = static_cast<NoiseFade>(7);
  expect_error(p, "fbm.fade = 7 is unknown");
  p = WeightedWithRegion(Spectrum::kGain);
  p.band_weights.push_back(1);
  expect_error(p, "fbm.band_weights has 5 entries");
  p = WeightedWithRegion(Spectrum::kGain);
  p.region.falloff = 2.5;  // > 2 * radius
  expect_error(p, "fbm.region.falloff = 2.5");
  p = WeightedWithRegion(Spectrum::kGain);
  p.region.band_gain[2] = -1;
  expect_error(p, "fbm.region.band_gain[2] = -1");
}

}  // namespace
}  // namespace eddy
