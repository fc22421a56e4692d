// The LIC tracer's SIMD kernels (server/analysis/lic_kernels.h) against
// their formulas written out in scalar double code, on every SIMD target
// the machine runs, bit for bit; and whole pictures on every target.

#include "server/analysis/lic_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "server/analysis/lic.h"
#include "server/field/analytic.h"
#include "server/field/curl.h"
#include "server/field/simd.h"
#include "server/util/rng.h"

namespace eddy {
namespace {

// Every test leaves the process on the best target.
class LicKernels : public ::testing::Test {
 protected:
  void TearDown() override { ASSERT_TRUE(UseSimdTarget(SimdTarget::kAuto).ok()); }
};

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// A width × height grid of `channels` random floats per pixel in [-1, 1),
// with pixel (1, 0) zero (no direction there).
std::vector<float> RandomGrid(int width, int height, int channels, uint64_t seed) {
  std::vector<float> v(static_cast<size_t>(width) * height * channels);
  SplitMix64 rng(seed);
  for (float& x : v) x = static_cast<float>(2 * rng.NextDouble() - 1);
  for (int c = 0; c < channels; ++c) v[channels + c] = 0;
  return v;
}

// lic_kernels.h's bilinear value, literally.
double Bilinear(const std::vector<float>& v, int width, int height, int channels, int channel,
                double x, double y) {
  const double cx = std::clamp(x - 0.5, 0.0, width - 1.0);
  const double cy = std::clamp(y - 0.5, 0.0, height - 1.0);
  const int i0 = static_cast<int>(cx), j0 = static_cast<int>(cy);
  const int i1 = std::min(i0 + 1, width - 1), j1 = std::min(j0 + 1, height - 1);
  const double fx = cx - i0, fy = cy - j0;
  auto at = [&](int i, int j) { return double{v[(j * width + i) * channels + channel]}; };
  const double top = at(i0, j0) + fx * (at(i1, j0) - at(i0, j0));
  const double bottom = at(i0, j1) + fx * (at(i1, j1) - at(i0, j1));
  return top + fy * (bottom - top);
}

// Streamline lanes with owned arrays (RoundUpToLicBlock(n) each).
struct Lanes {
  explicit Lanes(size_t n) : storage(12, std::vector<double>(RoundUpToLicBlock(n))) {
    lanes.n = n;
    lanes.px = storage[0].data();
    lanes.py = storage[1].data();
    for (int s = 0; s < 4; ++s) {
      lanes.kx[s] = storage[2 + s].data();
      lanes.ky[s] = storage[6 + s].data();
    }
    lanes.sum = storage[10].data();
    lanes.weight = storage[11].data();
    live.assign(RoundUpToLicBlock(n), 1.0);
    lanes.live = live.data();
  }
  std::vector<std::vector<double>> storage;
  std::vector<double> live;
  LicLanes lanes;
};

// Points over a 7 × 5 grid: inside, on centres, on the border and beyond
// it (clamped), at the zero pixel; 21 of them (two blocks and a part).
Lanes TestLanes(uint64_t seed) {
  SplitMix64 rng(seed);
  Lanes l(21);
  for (size_t t = 0; t < l.lanes.n; ++t) {
    l.lanes.px[t] = -1 + 9 * rng.NextDouble();
    l.lanes.py[t] = -1 + 7 * rng.NextDouble();
    for (int s = 0; s < 4; ++s) {
      l.lanes.kx[s][t] = 2 * rng.NextDouble() - 1;
      l.lanes.ky[s][t] = 2 * rng.NextDouble() - 1;
    }
    l.lanes.sum[t] = rng.NextDouble();
    l.lanes.weight[t] = 1 + rng.NextDouble();
  }
  l.lanes.px[0] = 0.5, l.lanes.py[0] = 0.5;  // a centre
  l.lanes.px[1] = 1.5, l.lanes.py[1] = 0.5;  // the zero pixel's centre
  l.lanes.px[2] = 7.0, l.lanes.py[2] = 5.0;  // the far corner
  l.live[3] = 0;                             // already stopped
  return l;
}

TEST_F(LicKernels, SampledStageIsTheSignedUnitBilinearVelocity) {
  const int w = 7, h = 5;
  const std::vector<float> q = RandomGrid(w, h, 2, 11);
  const LicGrid grid{q.data(), w, h};
  for (SimdTarget target : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(target));
    ASSERT_TRUE(UseSimdTarget(target).ok());
    for (int stage : {0, 2}) {
      Lanes l = TestLanes(5);
      const Lanes before = TestLanes(5);
      const double c = 0.5, sign = -1;
      LicSampledStage(grid, stage, c, sign, &l.lanes);
      for (size_t t = 0; t < l.lanes.n; ++t) {
        SCOPED_TRACE(t);
        double x = before.lanes.px[t], y = before.lanes.py[t];
        if (stage > 0) {
          x = x + c * before.lanes.kx[stage - 1][t];
          y = y + c * before.lanes.ky[stage - 1][t];
        }
        const double qx = Bilinear(q, w, h, 2, 0, x, y), qy = Bilinear(q, w, h, 2, 1, x, y);
        const double n = std::sqrt(qx * qx + qy * qy);
        const bool found = n > 0 && std::isfinite(n);
        EXPECT_TRUE(SameBits(l.lanes.kx[stage][t], found ? qx / n * sign : 0.0));
        EXPECT_TRUE(SameBits(l.lanes.ky[stage][t], found ? qy / n * sign : 0.0));
        EXPECT_EQ(l.live[t], found ? before.live[t] : 0.0);
      }
      if (stage == 0) {
        EXPECT_EQ(l.live[1], 0.0);  // the zero pixel has no direction
      }
    }
  }
}

TEST_F(LicKernels, DirectionsStopWhereTheVelocityIsZeroOrNotFinite) {
  const std::vector<double> qx = {3, 0, INFINITY, NAN, -1e-100, 1e300, 0, 1e-170};
  const std::vector<double> qy = {-4, 0, 1, 0, 0, 1e300, 2, 0};
  for (SimdTarget target : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(target));
    ASSERT_TRUE(UseSimdTarget(target).ok());
    Lanes l(qx.size());
    LicDirections(qx.data(), qy.data(), 1, -1.0, &l.lanes);
    // |q| of (1e300, 1e300) overflows, of (1e-170, 0) underflows to 0.
    const std::vector<double> live = {1, 0, 0, 0, 1, 0, 1, 0};
    for (size_t t = 0; t < qx.size(); ++t) {
      SCOPED_TRACE(t);
      EXPECT_EQ(l.live[t], live[t]);
      const double n = std::sqrt(qx[t] * qx[t] + qy[t] * qy[t]);
      EXPECT_TRUE(SameBits(l.lanes.kx[1][t], live[t] != 0 ? qx[t] / n * -1.0 : 0.0));
      EXPECT_TRUE(SameBits(l.lanes.ky[1][t], live[t] != 0 ? qy[t] / n * -1.0 : 0.0));
    }
    EXPECT_EQ(l.lanes.kx[1][0], -0.6);
    EXPECT_EQ(l.lanes.ky[1][0], 0.8);
  }
}

TEST_F(LicKernels, AdvanceStepsSumsTheNoiseAndStopsOutsideTheImage) {
  const int w = 7, h = 5;
  const std::vector<float> noise = RandomGrid(w, h, 1, 12);
  const LicGrid grid{noise.data(), w, h};
  for (SimdTarget target : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(target));
    for (bool rk4 : {false, true}) {
      ASSERT_TRUE(UseSimdTarget(target).ok());
      Lanes l = TestLanes(6);
      const Lanes before = TestLanes(6);
      const double step = 0.75, wk = 0.3;
      LicAdvance(grid, rk4, step, wk, &l.lanes);
      int stopped_outside = 0;
      for (size_t t = 0; t < l.lanes.n; ++t) {
        SCOPED_TRACE(t);
        const LicLanes& b = before.lanes;
        double x, y;
        if (rk4) {
          x = b.px[t] +
              (step / 6) * (b.kx[0][t] + 2.0 * b.kx[1][t] + 2.0 * b.kx[2][t] + b.kx[3][t]);
          y = b.py[t] +
              (step / 6) * (b.ky[0][t] + 2.0 * b.ky[1][t] + 2.0 * b.ky[2][t] + b.ky[3][t]);
        } else {
          x = b.px[t] + step * b.kx[1][t];
          y = b.py[t] + step * b.ky[1][t];
        }
        EXPECT_TRUE(SameBits(l.lanes.px[t], x));
        EXPECT_TRUE(SameBits(l.lanes.py[t], y));
        const bool inside = x >= 0 && x <= w && y >= 0 && y <= h;
        const bool live = inside && before.live[t] != 0;
        stopped_outside += !inside;
        EXPECT_EQ(l.live[t], live ? 1.0 : 0.0);
        const double sum = live ? b.sum[t] + wk * Bilinear(noise, w, h, 1, 0, x, y) : b.sum[t];
        EXPECT_TRUE(SameBits(l.lanes.sum[t], sum));
        EXPECT_TRUE(SameBits(l.lanes.weight[t], live ? b.weight[t] + wk : b.weight[t]));
      }
      EXPECT_GT(stopped_outside, 0);
    }
  }
}

// Whole pictures (a width that is no multiple of the block, streamlines
// leaving the image and stopping at a zero of the field) on every target.
TEST_F(LicKernels, EveryTargetDrawsTheScalarTargetsPicture) {
  CurlNoiseParams curl;
  curl.fbm.frequency = 0.5;
  const CurlNoise2<double> noise2(curl);
  const CurlNoise3<double> noise3(curl);
  const RotationField<double, 2> rotation(glm::dvec2(0.125, 0), glm::dvec3(0, 0, 1), 1.0);
  auto render_all = [&] {
    std::vector<LicImage> images;
    LicParams p;
    p.width = 53;
    p.height = 37;
    for (LicStepper stepper : {LicStepper::kRk4, LicStepper::kRk2}) {
      for (LicFieldSampling sampling :
           {LicFieldSampling::kPixelCentres, LicFieldSampling::kExact}) {
        p.stepper = stepper;
        p.field_sampling = sampling;
        images.push_back(*RenderLic(noise2, p));
        images.push_back(*RenderLic(rotation, p));
        images.push_back(*RenderLicSlice(noise3, LicSlice(), p));
      }
    }
    return images;
  };
  ASSERT_TRUE(UseSimdTarget(SimdTarget::kScalar).ok());
  const std::vector<LicImage> scalar = render_all();
  for (SimdTarget target : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(target));
    ASSERT_TRUE(UseSimdTarget(target).ok());
    const std::vector<LicImage> images = render_all();
    for (size_t k = 0; k < images.size(); ++k) {
      SCOPED_TRACE(k);
      ASSERT_EQ(images[k].intensity.size(), scalar[k].intensity.size());
      EXPECT_EQ(std::memcmp(images[k].intensity.data(), scalar[k].intensity.data(),
                            scalar[k].intensity.size() * sizeof(float)),
                0);
      EXPECT_EQ(std::memcmp(images[k].speed.data(), scalar[k].speed.data(),
                            scalar[k].speed.size() * sizeof(float)),
                0);
    }
  }
}

}  // namespace
}  // namespace eddy
