// eddy_render: colour map, PNG round trip, drawing, font and plots.

#include <cmath>
#include <cstdio>
#include <string>

#include "client/render/colormap.h"
#include "client/render/font.h"
#include "client/render/image.h"
#include "client/render/plot.h"
#include "client/render/png.h"
#include "client/render/raster.h"
#include "gtest/gtest.h"

namespace eddy::render {
namespace {

// Matplotlib's viridis at 0, 0.5 and 1: #440154, #21918c, #fde725. The
// polynomial fit is good to a few levels of 255.
TEST(Viridis, MatchesReferenceAnchors) {
  const Rgb expected[3] = {{0x44, 0x01, 0x54}, {0x21, 0x91, 0x8c}, {0xfd, 0xe7, 0x25}};
  const double t[3] = {0, 0.5, 1};
  for (int i = 0; i < 3; ++i) {
    const Rgb c = Viridis(t[i]);
    EXPECT_NEAR(c.r, expected[i].r, 4) << "t = " << t[i];
    EXPECT_NEAR(c.g, expected[i].g, 4) << "t = " << t[i];
    EXPECT_NEAR(c.b, expected[i].b, 4) << "t = " << t[i];
  }
}

// Perceptual: luminance grows monotonically along the map.
TEST(Viridis, LuminanceIsMonotonic) {
  double previous = -1;
  for (const Rgb& c : ViridisTable()) {
    const double luma = 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
    EXPECT_GE(luma, previous - 0.75);
    previous = luma;
  }
  EXPECT_EQ(Viridis(NAN), Viridis(0));
  EXPECT_EQ(Viridis(7), Viridis(1));
}

TEST(HsvToRgb, EachSixthOfTheHueCircleBlendsTwoPrimaries) {
  // The corners of the six sectors, then their midpoints, at full
  // saturation and value; hue wraps.
  EXPECT_EQ(HsvToRgb(0, 1, 1), (Rgb{255, 0, 0}));
  EXPECT_EQ(HsvToRgb(1.0 / 6, 1, 1), (Rgb{255, 255, 0}));
  EXPECT_EQ(HsvToRgb(2.0 / 6, 1, 1), (Rgb{0, 255, 0}));
  EXPECT_EQ(HsvToRgb(3.0 / 6, 1, 1), (Rgb{0, 255, 255}));
  EXPECT_EQ(HsvToRgb(4.0 / 6, 1, 1), (Rgb{0, 0, 255}));
  EXPECT_EQ(HsvToRgb(5.0 / 6, 1, 1), (Rgb{255, 0, 255}));
  EXPECT_EQ(HsvToRgb(-1.0 / 6, 1, 1), (Rgb{255, 0, 255}));
  const Rgb mid[6] = {{255, 128, 0}, {128, 255, 0}, {0, 255, 128},
                      {0, 128, 255}, {128, 0, 255}, {255, 0, 128}};
  for (int k = 0; k < 6; ++k) EXPECT_EQ(HsvToRgb((k + 0.5) / 6, 1, 1), mid[k]) << k;
  // Saturation 0 is gray at the value; value scales every channel.
  EXPECT_EQ(HsvToRgb(0.3, 0, 0.5), (Rgb{128, 128, 128}));
  EXPECT_EQ(HsvToRgb(0, 1, 0.5), (Rgb{128, 0, 0}));
}

TEST(DirectionColor, HueFollowsDirectionValueFollowsMagnitude) {
  const Rgb east = DirectionColor(1, 0, 1);
  EXPECT_GT(east.r, 200);
  EXPECT_LT(east.b, 60);
  const Rgb west = DirectionColor(-1, 0, 1);
  EXPECT_LT(west.r, 60);
  EXPECT_GT(west.g, 200);
  EXPECT_GT(west.b, 200);
  const Rgb slow = DirectionColor(0.25, 0, 1);
  EXPECT_NEAR(slow.r, 0.25 * 255, 2);
  EXPECT_EQ(DirectionColor(0, 0, 1), (Rgb{0, 0, 0}));
  EXPECT_EQ(DirectionColor(1, 0, 0), (Rgb{0, 0, 0}));
}

TEST(Png, RoundTripsGrayAndRgb) {
  const std::string dir = ::testing::TempDir();
  for (int channels : {1, 3}) {
    Image image(37, 21, channels);
    for (int y = 0; y < image.height(); ++y) {
      for (int x = 0; x < image.width(); ++x) {
        image.Set(x, y,
                  {static_cast<uint8_t>(x * 7), static_cast<uint8_t>(y * 11),
                   static_cast<uint8_t>(x ^ y)});
      }
    }
    const std::string path = dir + "/round_trip_" + std::to_string(channels) + ".png";
    ASSERT_TRUE(WritePng(path, image).ok());
    absl::StatusOr<Image> back = ReadPng(path);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->width(), 37);
    EXPECT_EQ(back->height(), 21);
    EXPECT_EQ(back->channels(), channels);
    EXPECT_EQ(back->data(), image.data());
  }
}

TEST(Png, ReportsUnwritableAndUndecodableFiles) {
  EXPECT_EQ(WritePng("/nonexistent-dir/x.png", Image(4, 4, 1)).code(),
            absl::StatusCode::kUnavailable);
  EXPECT_EQ(WritePng(::testing::TempDir() + "/empty.png", Image()).code(),
            absl::StatusCode::kInvalidArgument);
  const std::string path = ::testing::TempDir() + "/not_a.png";
  FILE* f = std::fopen(path.c_str(), "wb");
  std::fputs("definitely not a png", f);
  std::fclose(f);
  EXPECT_EQ(ReadPng(path).status().code(), absl::StatusCode::kDataLoss);
}

TEST(Raster, LineCoversItsPixelsOnly) {
  Image image(20, 20, 1);
  DrawLine(image, 2, 10.5, 18, 10.5, {255, 255, 255}, 1.0);
  EXPECT_EQ(image.Get(10, 10).r, 255);
  EXPECT_EQ(image.Get(10, 5).r, 0);
  EXPECT_EQ(image.Get(0, 10).r, 0);
  // Far outside the image: clipped, nothing drawn, no crash.
  DrawLine(image, -1e12, -5, -1e11, -7, {255, 255, 255}, 3);
  EXPECT_EQ(image.Get(0, 0).r, 0);
}

TEST(Raster, ClipSegmentKeepsTheInsidePart) {
  double x0 = -10, y0 = 5, x1 = 20, y1 = 5;
  ASSERT_TRUE(ClipSegment(0, 0, 10, 10, &x0, &y0, &x1, &y1));
  EXPECT_DOUBLE_EQ(x0, 0);
  EXPECT_DOUBLE_EQ(x1, 10);
  double a = -5, b = -5, c = -1, d = -1;
  EXPECT_FALSE(ClipSegment(0, 0, 10, 10, &a, &b, &c, &d));
}

TEST(Accumulator, LinesDepositWeightTimesLength) {
  Accumulator acc(64, 64);
  acc.AddLine(10, 32, 50, 32, 1.0, 2.0);
  double total = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) total += acc.Density(x, y);
  }
  EXPECT_NEAR(total, 40.0, 1e-3);
  EXPECT_NEAR(acc.ScalarMean(30, 31), 2.0, 1e-5);
  const Image image = ToneMapTrails(acc, {0, 0, 0});
  EXPECT_GT(image.Get(30, 31).g, 0);
  EXPECT_EQ(image.Get(30, 5), (Rgb{0, 0, 0}));
}

TEST(Font, DrawsInkWithinItsBox) {
  Image image(100, 20, 1);
  DrawText(image, 2, 2, "H2O", {255, 255, 255}, 2);
  int ink = 0;
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 100; ++x) {
      if (image.Get(x, y).r) {
        ++ink;
        EXPECT_LT(x, 2 + TextWidth("H2O", 2));
        EXPECT_LT(y, 2 + TextHeight(2));
      }
    }
  }
  EXPECT_GT(ink, 40);
}

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(Plot, SvgHasOnePolylinePerSeriesAndDashedReferences) {
  LogLogPlot plot;
  plot.title = "test <plot>";
  plot.series.push_back({"euler", {0.4, 0.2, 0.1}, {1.0, 0.5, 0.25}, {}});
  plot.series.push_back({"rk4", {0.4, 0.2, 0.1}, {1e-3, 6.25e-5, 3.9e-6}, {}});
  plot.series.push_back({"broken", {0.4, 0.2}, {NAN, 0}, {}});
  plot.series[1].hollow = {true, false, true};  // e.g. rows a fit left out
  const std::string svg = RenderPlotSvg(plot);
  EXPECT_EQ(Count(svg, "<polyline"), 3);
  EXPECT_EQ(Count(svg, "data-hollow=\"1\""), 2);
  EXPECT_EQ(Count(svg, "<circle"), 6);  // the finite points only
  EXPECT_EQ(Count(svg, "data-series=\"euler\""), 1);
  EXPECT_EQ(Count(svg, "data-series=\"rk4\""), 1);
  EXPECT_EQ(Count(svg, "class=\"reference\""), 3);
  EXPECT_NE(svg.find("test &lt;plot&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  const Image image = RenderPlotImage(plot);
  EXPECT_EQ(image.width(), plot.width);
  EXPECT_EQ(image.height(), plot.height);
}

}  // namespace
}  // namespace eddy::render
