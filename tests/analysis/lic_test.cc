#include "server/analysis/lic.h"

#include <cmath>
#include <cstring>
#include <functional>
#include <thread>
#include <utility>
#include <vector>

#include "gtest/gtest.h"
#include "server/field/analytic.h"
#include "server/field/curl.h"
#include "server/util/rng.h"

namespace eddy {
namespace {

LicImage MustRender(const VelocityField<double, 2>& field, const LicParams& p) {
  absl::StatusOr<LicImage> img = RenderLic(field, p);
  EXPECT_TRUE(img.ok()) << img.status();
  return img.ok() ? *std::move(img) : LicImage();
}

// Pearson correlation of paired samples.
double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// Correlation between each pixel and its neighbour (di, dj) pixels away.
double NeighbourCorrelation(const LicImage& img, int di, int dj) {
  std::vector<double> a, b;
  for (int j = 0; j + dj < img.height; ++j) {
    for (int i = 0; i + di < img.width; ++i) {
      a.push_back(img.intensity[j * img.width + i]);
      b.push_back(img.intensity[(j + dj) * img.width + i + di]);
    }
  }
  return Correlation(a, b);
}

TEST(Lic, OutputHasTheRequestedSizeAndRange) {
  const RotationField<double, 2> field(glm::dvec2(0), glm::dvec3(0, 0, 1), 2.0);
  LicParams p;
  p.width = 37;
  p.height = 23;
  p.min = {-1, -2};
  p.max = {3, 2};
  const LicImage img = MustRender(field, p);
  EXPECT_EQ(img.width, 37);
  EXPECT_EQ(img.height, 23);
  ASSERT_EQ(img.intensity.size(), 37u * 23u);
  ASSERT_EQ(img.speed.size(), 37u * 23u);
  for (float v : img.intensity) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
  // Row 0 is the top: pixel (0, 0) has its centre at (min x + dx/2, max y − dy/2).
  const double x = -1 + 0.5 * 4.0 / 37, y = 2 - 0.5 * 4.0 / 23;
  EXPECT_FLOAT_EQ(img.speed[0], static_cast<float>(2 * std::hypot(x, y)));
  EXPECT_EQ(LicToGray8(img).size(), 37u * 23u);
}

TEST(Lic, ContrastStretchGivesTheRequestedMeanAndSpread) {
  const CurlNoise2<double> field(CurlNoiseParams{});
  LicParams p;
  p.width = p.height = 96;
  p.contrast_std = 0.15;
  const LicImage img = MustRender(field, p);
  double sum = 0, sum2 = 0;
  for (float v : img.intensity) sum += v, sum2 += v * v;
  const double n = img.intensity.size();
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.5, 0.01);
  EXPECT_NEAR(sd, 0.15, 0.01);  // clamping at 0 and 1 (> 3.3σ) barely matters

  p.contrast_std = 0;  // raw convolution: averaging shrinks the spread
  const LicImage raw = MustRender(field, p);
  double rsum = 0, rsum2 = 0;
  for (float v : raw.intensity) rsum += v, rsum2 += v * v;
  EXPECT_LT(std::sqrt(rsum2 / n - (rsum / n) * (rsum / n)), 0.1);
}

TEST(Lic, IsDeterministicAndSeeded) {
  const CurlNoise2<double> field(CurlNoiseParams{});
  LicParams p;
  p.width = p.height = 48;
  const LicImage a = MustRender(field, p);
  const LicImage b = MustRender(field, p);
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.speed, b.speed);
  p.seed = 1;
  const LicImage c = MustRender(field, p);
  EXPECT_NE(a.intensity, c.intensity);
  EXPECT_EQ(a.speed, c.speed);
}

TEST(Lic, ZeroFieldKeepsTheNoiseTexture) {
  const UniformField<double, 2> field(glm::dvec2(0));
  LicParams p;
  p.width = 7;
  p.height = 5;
  p.contrast_std = 0;
  const LicImage img = MustRender(field, p);
  SplitMix64 rng(p.seed);  // the texture is drawn in row-major order
  for (float v : img.intensity) EXPECT_EQ(v, static_cast<float>(rng.NextDouble()));
  for (float s : img.speed) EXPECT_EQ(s, 0.0f);
}

TEST(Lic, UniformFlowAlongXSmearsAlongRowsOnly) {
  const UniformField<double, 2> field(glm::dvec2(1, 0));
  LicParams p;
  p.width = p.height = 96;
  const LicImage img = MustRender(field, p);
  const double along = NeighbourCorrelation(img, 1, 0);
  const double across = NeighbourCorrelation(img, 0, 1);
  EXPECT_GT(along, 0.9);
  EXPECT_LT(std::abs(across), 0.1);
}

TEST(Lic, DiagonalFlowInAStretchedImageFollowsPixelSpaceDirection) {
  // World (1, 1) flow in a box twice as wide as tall, on a square image:
  // in pixels the flow moves 1 right per 2 up... i.e. along (1, −2) (rows
  // go down).
  const UniformField<double, 2> field(glm::dvec2(1, 1));
  LicParams p;
  p.width = p.height = 96;
  p.min = {0, 0};
  p.max = {2, 1};
  const LicImage img = MustRender(field, p);
  EXPECT_GT(NeighbourCorrelation(img, 1, 0), 0.0);  // sanity
  // Moving 2 px up and 1 px right stays on the streak (≈ 2.2 px along it);
  // moving 1 px up and 2 px left (perpendicular) leaves it.
  std::vector<double> a, b, c, d;
  for (int j = 2; j < 96; ++j) {
    for (int i = 2; i < 94; ++i) {
      a.push_back(img.intensity[j * 96 + i]);
      b.push_back(img.intensity[(j - 2) * 96 + i + 1]);
      c.push_back(img.intensity[j * 96 + i]);
      d.push_back(img.intensity[(j - 1) * 96 + i - 2]);
    }
  }
  EXPECT_GT(Correlation(a, b), 0.7);
  EXPECT_LT(Correlation(c, d), 0.3);
}

TEST(Lic, RotationCorrelatesAlongCirclesNotAcross) {
  const RotationField<double, 2> field(glm::dvec2(0), glm::dvec3(0, 0, 1), 1.0);
  LicParams p;
  p.width = p.height = 128;
  p.min = {-1, -1};
  p.max = {1, 1};
  const LicImage img = MustRender(field, p);
  // Pairs 3 px apart along the circle through each pixel, or along its radius.
  std::vector<double> a, tangential, b, radial;
  for (int j = 0; j < 128; ++j) {
    for (int i = 0; i < 128; ++i) {
      const double x = i + 0.5 - 64, y = j + 0.5 - 64;
      const double r = std::hypot(x, y);
      if (r < 20 || r > 56) continue;
      const double angle = 3 / r;
      const int ti = static_cast<int>(std::floor(64 + x * std::cos(angle) - y * std::sin(angle)));
      const int tj = static_cast<int>(std::floor(64 + x * std::sin(angle) + y * std::cos(angle)));
      const int ri = static_cast<int>(std::floor(64 + x * (r + 3) / r));
      const int rj = static_cast<int>(std::floor(64 + y * (r + 3) / r));
      a.push_back(img.intensity[j * 128 + i]);
      tangential.push_back(img.intensity[tj * 128 + ti]);
      b.push_back(img.intensity[j * 128 + i]);
      radial.push_back(img.intensity[rj * 128 + ri]);
    }
  }
  const double along = Correlation(a, tangential), across = Correlation(b, radial);
  EXPECT_GT(along, 0.6);
  EXPECT_LT(std::abs(across), 0.15);
}

TEST(Lic, StepperAndKernelVariantsRender) {
  const CurlNoise2<double> field(CurlNoiseParams{});
  LicParams p;
  p.width = p.height = 32;
  const LicImage base = MustRender(field, p);
  p.stepper = LicStepper::kRk2;
  const LicImage rk2 = MustRender(field, p);
  p.kernel = LicKernel::kBox;
  const LicImage box = MustRender(field, p);
  p.half_length = 0;  // no trace: the (stretched) noise itself
  const LicImage none = MustRender(field, p);
  EXPECT_NE(base.intensity, rk2.intensity);
  EXPECT_NE(rk2.intensity, box.intensity);
  EXPECT_NE(box.intensity, none.intensity);
}

TEST(Lic, CancellationIsPolledPerRow) {
  const CurlNoise2<double> field(CurlNoiseParams{});
  LicParams p;
  p.width = p.height = 64;
  int polls = 0;
  const absl::StatusOr<LicImage> img = RenderLic(field, p, [&polls] { return ++polls == 3; });
  EXPECT_EQ(img.status().code(), absl::StatusCode::kCancelled) << img.status();
  EXPECT_EQ(polls, 3);

  // Once per row while the field is sampled, once per row while rendering.
  polls = 0;
  EXPECT_TRUE(RenderLic(field, p, [&polls] { return ++polls > 1000; }).ok());
  EXPECT_EQ(polls, 128);
  p.field_sampling = LicFieldSampling::kExact;
  polls = 0;
  EXPECT_TRUE(RenderLic(field, p, [&polls] { return ++polls > 1000; }).ok());
  EXPECT_EQ(polls, 64);
}

// The fast path (the field sampled at pixel centres, interpolated) draws
// the picture of the exact definition: on the default request of a 2D
// field and of a 3D slice, pixel intensities correlate >= 0.99, and the
// speed image is the exact field's at pixel centres.
TEST(Lic, PixelSampledFieldMatchesTheExactField) {
  auto compare = [](const LicImage& fast, const LicImage& exact) {
    ASSERT_EQ(fast.intensity.size(), exact.intensity.size());
    const std::vector<double> a(fast.intensity.begin(), fast.intensity.end());
    const std::vector<double> b(exact.intensity.begin(), exact.intensity.end());
    EXPECT_GE(Correlation(a, b), 0.99);
    for (size_t k = 0; k < fast.speed.size(); ++k) {
      ASSERT_NEAR(fast.speed[k], exact.speed[k], 1e-6 * (1 + exact.speed[k]));
    }
  };
  LicParams p;  // the defaults: 256^2, L = 10 px, step 1 px, bounds [-2, 2]^2
  LicParams exact = p;
  exact.field_sampling = LicFieldSampling::kExact;
  CurlNoiseParams curl;
  curl.fbm.frequency = 0.5;
  const CurlNoise2<double> field2(curl);
  compare(MustRender(field2, p), MustRender(field2, exact));

  const CurlNoise3<double> field3(curl);
  const absl::StatusOr<LicImage> fast3 = RenderLicSlice(field3, LicSlice(), p);
  const absl::StatusOr<LicImage> exact3 = RenderLicSlice(field3, LicSlice(), exact);
  ASSERT_TRUE(fast3.ok() && exact3.ok());
  compare(*fast3, *exact3);
}

TEST(Lic, RejectsBadParams) {
  const UniformField<double, 2> field(glm::dvec2(1, 0));
  auto message = [&](const LicParams& p) {
    const absl::Status s = RenderLic(field, p).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    return std::string(s.message());
  };
  LicParams p;
  p.width = 0;
  EXPECT_EQ(message(p), "lic.width = 0 is out of range [1, 4096]");
  p = LicParams();
  p.height = 4097;
  EXPECT_EQ(message(p), "lic.height = 4097 is out of range [1, 4096]");
  p = LicParams();
  p.max[1] = -2;
  EXPECT_EQ(message(p), "lic.max[1] = -2 must be > lic.min[1] = -2");
  p = LicParams();
  p.step = 0;
  EXPECT_EQ(message(p), "lic.step = 0 is out of range (0, 100]");
  p = LicParams();
  p.half_length = 1000;
  p.step = 0.01;
  EXPECT_EQ(message(p), "lic.half_length / lic.step = 100000 is out of range [0, 10000]");
  p = LicParams();
  p.contrast_std = 0.6;
  EXPECT_EQ(message(p), "lic.contrast_std = 0.6 is out of range [0, 0.5]");
  p = LicParams();
  p.time = INFINITY;
  EXPECT_EQ(message(p), "lic.time = inf must be finite");
}

// ---------------------------------------------------------------------------
// LicRenderer: the phases over rows that callers split across threads.

// Renders with the rows split into the bands [cuts[b], cuts[b + 1]), each
// band of a phase on a thread of its own (started last band first).
LicImage RenderInBands(LicRenderer renderer, const std::vector<int>& cuts) {
  auto run = [&cuts](const std::function<void(int, int)>& phase) {
    std::vector<std::thread> threads;
    for (size_t b = cuts.size() - 1; b-- > 0;) {
      threads.emplace_back([&phase, &cuts, b] { phase(cuts[b], cuts[b + 1]); });
    }
    for (std::thread& t : threads) t.join();
  };
  run([&renderer](int begin, int end) { renderer.SampleRows(begin, end); });
  run([&renderer](int begin, int end) { renderer.TraceRows(begin, end); });
  return std::move(renderer).Finish();
}

bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Uneven bands (single rows among them) on concurrent threads give the
// image of one band (RenderLic) bit for bit: 2D fields and 3D slices, the
// sampled field and the exact one.
TEST(LicRenderer, BandsOnThreadsGiveTheBitsOfOneBand) {
  CurlNoiseParams curl;
  curl.fbm.frequency = 0.5;
  const CurlNoise2<double> field2(curl);
  const CurlNoise3<double> field3(curl);
  LicSlice slice;
  slice.origin = {0.1, -0.2, 0.3};
  slice.v_axis = {0, 1, 1};
  LicParams p;
  p.width = 96;
  p.height = 61;
  const std::vector<int> cuts = {0, 1, 17, 18, 40, 61};
  for (LicFieldSampling sampling : {LicFieldSampling::kPixelCentres, LicFieldSampling::kExact}) {
    SCOPED_TRACE(static_cast<int>(sampling));
    p.field_sampling = sampling;
    const LicImage one2 = MustRender(field2, p);
    absl::StatusOr<LicRenderer> r2 = LicRenderer::Create(field2, p);
    ASSERT_TRUE(r2.ok()) << r2.status();
    EXPECT_EQ(r2->samples_field(), sampling == LicFieldSampling::kPixelCentres);
    const LicImage bands2 = RenderInBands(*std::move(r2), cuts);
    EXPECT_TRUE(SameBits(bands2.intensity, one2.intensity));
    EXPECT_TRUE(SameBits(bands2.speed, one2.speed));

    const absl::StatusOr<LicImage> one3 = RenderLicSlice(field3, slice, p);
    absl::StatusOr<LicRenderer> r3 = LicRenderer::CreateSlice(field3, slice, p);
    ASSERT_TRUE(one3.ok() && r3.ok()) << one3.status() << r3.status();
    const LicImage bands3 = RenderInBands(*std::move(r3), cuts);
    EXPECT_TRUE(SameBits(bands3.intensity, one3->intensity));
    EXPECT_TRUE(SameBits(bands3.speed, one3->speed));
    EXPECT_FALSE(SameBits(bands3.intensity, bands2.intensity));  // a different picture
  }
}

TEST(LicRenderer, CreateValidatesLikeRenderLic) {
  const UniformField<double, 2> field2(glm::dvec2(1, 0));
  const UniformField<double, 3> field3(glm::dvec3(1, 0, 0));
  LicParams p;
  p.step = 0;
  absl::Status s = LicRenderer::Create(field2, p).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "lic.step = 0 is out of range (0, 100]");
  s = LicRenderer::CreateSlice(field3, LicSlice(), p).status();
  EXPECT_EQ(s.message(), "lic.step = 0 is out of range (0, 100]");
  LicSlice slice;
  slice.u_axis = {0, 0, 0};
  s = LicRenderer::CreateSlice(field3, slice, LicParams()).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "slice.u_axis has length 0; it must be > 1e-12");
}

// ---------------------------------------------------------------------------
// Slices of 3D fields.

TEST(LicSlice, ProjectsOntoThePlane) {
  // A 3D uniform flow (1, 0, 5) seen in the xy plane is the 2D flow (1, 0).
  const UniformField<double, 3> field3(glm::dvec3(1, 0, 5));
  const UniformField<double, 2> field2(glm::dvec2(1, 0));
  LicParams p;
  p.width = p.height = 40;
  LicSlice slice;
  slice.v_axis = {0, 2, 0};  // normalised
  const absl::StatusOr<LicImage> s = RenderLicSlice(field3, slice, p);
  ASSERT_TRUE(s.ok()) << s.status();
  const LicImage flat = MustRender(field2, p);
  EXPECT_EQ(s->intensity, flat.intensity);
  EXPECT_EQ(s->speed, flat.speed);  // in-plane speed 1, not |(1, 0, 5)|
}

TEST(LicSlice, TiltedPlaneUsesGramSchmidtAxes) {
  // v_axis (1, 1, 0) with u_axis x becomes y; the plane z = 0.3 of a
  // rotation about z is the 2D rotation.
  const RotationField<double, 3> field3(glm::dvec3(0), glm::dvec3(0, 0, 1), 1.0);
  const RotationField<double, 2> field2(glm::dvec2(0), glm::dvec3(0, 0, 1), 1.0);
  LicParams p;
  p.width = p.height = 40;
  LicSlice slice;
  slice.origin = {0, 0, 0.3};
  slice.v_axis = {1, 1, 0};
  const absl::StatusOr<LicImage> s = RenderLicSlice(field3, slice, p);
  ASSERT_TRUE(s.ok()) << s.status();
  const LicImage flat = MustRender(field2, p);
  ASSERT_EQ(s->intensity.size(), flat.intensity.size());
  for (size_t i = 0; i < flat.speed.size(); ++i) {
    EXPECT_NEAR(s->speed[i], flat.speed[i], 1e-6);
  }
  EXPECT_GT(Correlation(std::vector<double>(s->intensity.begin(), s->intensity.end()),
                        std::vector<double>(flat.intensity.begin(), flat.intensity.end())),
            0.99);
}

TEST(LicSlice, RejectsDegenerateAxes) {
  const UniformField<double, 3> field(glm::dvec3(1, 0, 0));
  LicSlice slice;
  slice.u_axis = {0, 0, 0};
  absl::Status s = RenderLicSlice(field, slice, LicParams()).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "slice.u_axis has length 0; it must be > 1e-12");
  slice = LicSlice();
  slice.v_axis = {-3, 0, 0};
  s = RenderLicSlice(field, slice, LicParams()).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("slice.v_axis is zero or parallel to slice.u_axis"),
            absl::string_view::npos)
      << s;
  slice = LicSlice();
  slice.origin[1] = NAN;
  s = RenderLicSlice(field, slice, LicParams()).status();
  EXPECT_EQ(s.message(), "slice.origin[1] = nan must be finite");
}

}  // namespace
}  // namespace eddy
