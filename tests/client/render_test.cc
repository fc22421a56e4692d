// eddy_render: colour map, PNG round trip, drawing, font and plots.

#include <cmath>
#include <cstdio>
#include <map>
#include <regex>
#include <string>
#include <utility>
#include <vector>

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

// A dashed line is ink and gaps; with a carried phase, two segments draw
// what one line over both draws (split at x = 8, inside the first gap).
TEST(Raster, DashedLinePatternRunsOnAcrossSegmentsWithAPhase) {
  const Rgb white{255, 255, 255};
  Image whole(24, 12, 1), pieces(24, 12, 1), restarted(24, 12, 1);
  DrawDashedLine(whole, 0, 6.5, 20, 6.5, white, 1.0, 6, 5);
  EXPECT_EQ(whole.Get(3, 6).r, 255);  // in the first dash [0, 6]
  EXPECT_EQ(whole.Get(8, 6).r, 0);    // in the gap [6, 11]
  EXPECT_EQ(whole.Get(14, 6).r, 255);  // in the second dash [11, 17]
  double phase = 0;
  DrawDashedLine(pieces, 0, 6.5, 8, 6.5, white, 1.0, 6, 5, &phase);
  EXPECT_DOUBLE_EQ(phase, 8);
  DrawDashedLine(pieces, 8, 6.5, 20, 6.5, white, 1.0, 6, 5, &phase);
  DrawDashedLine(restarted, 0, 6.5, 8, 6.5, white, 1.0, 6, 5);
  DrawDashedLine(restarted, 8, 6.5, 20, 6.5, white, 1.0, 6, 5);  // a dash again at 8
  for (int x = 0; x < 24; ++x) {
    EXPECT_EQ(pieces.Get(x, 6).r, whole.Get(x, 6).r) << x;
  }
  EXPECT_EQ(restarted.Get(9, 6).r, 255);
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
  Plot plot;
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

// The pixel coordinates of the first polyline named `series` in an SVG.
std::vector<std::pair<double, double>> PolylinePoints(const std::string& svg,
                                                      const std::string& series) {
  const std::regex polyline("data-series=\"" + series + "\"[^>]*points=\"([^\"]*)\"");
  std::smatch match;
  std::vector<std::pair<double, double>> points;
  if (!std::regex_search(svg, match, polyline)) return points;
  const std::string text = match[1];
  const std::regex point("(-?[0-9.e+-]+),(-?[0-9.e+-]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), point);
       it != std::sregex_iterator(); ++it) {
    points.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  }
  return points;
}

// Tick label -> its pixel coordinate along the axis ("x-tick" or "y-tick").
std::map<std::string, double> TickPositions(const std::string& svg, const std::string& axis) {
  const std::regex tick("class=\"" + axis + "\" x=\"([^\"]*)\" y=\"([^\"]*)\"[^>]*>([^<]*)<");
  std::map<std::string, double> ticks;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), tick); it != std::sregex_iterator();
       ++it) {
    ticks[(*it)[3]] = std::stod((*it)[axis == "x-tick" ? 1 : 2]);
  }
  return ticks;
}

TEST(Plot, LinearAxesPutPointsAtTheirTicks) {
  Plot plot;
  plot.axes = PlotAxes::kLinear;
  plot.series.push_back({"line", {0, 1, 2}, {0, 10, 20}, {}});
  const std::string svg = RenderPlotSvg(plot);
  const auto points = PolylinePoints(svg, "line");
  ASSERT_EQ(points.size(), 3u);
  const auto x_ticks = TickPositions(svg, "x-tick");
  const auto y_ticks = TickPositions(svg, "y-tick");
  ASSERT_TRUE(x_ticks.count("0") && x_ticks.count("1") && x_ticks.count("2")) << svg;
  ASSERT_TRUE(y_ticks.count("0") && y_ticks.count("10") && y_ticks.count("20")) << svg;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(points[k].first, x_ticks.at(std::to_string(k)), 0.01) << k;
    // A y label's baseline sits 4 px below its tick.
    EXPECT_NEAR(points[k].second, y_ticks.at(std::to_string(10 * k)) - 4, 0.01) << k;
  }
  // Linear axes take zero and negative values; log-log axes leave them out.
  EXPECT_EQ(Count(svg, "<circle"), 3);
  EXPECT_EQ(Count(svg, "class=\"reference\""), 0) << "no slope references on linear axes";
  plot.axes = PlotAxes::kLogLog;
  EXPECT_EQ(Count(RenderPlotSvg(plot), "<circle"), 2);
}

// The spread of the points' distances from their mean, max / min.
double RadiusRatio(const std::vector<std::pair<double, double>>& points) {
  double cx = 0, cy = 0;
  for (const auto& [x, y] : points) cx += x, cy += y;
  cx /= points.size();
  cy /= points.size();
  double lo = INFINITY, hi = 0;
  for (const auto& [x, y] : points) {
    lo = std::min(lo, std::hypot(x - cx, y - cy));
    hi = std::max(hi, std::hypot(x - cx, y - cy));
  }
  return hi / lo;
}

Plot UnitCircle(bool equal_aspect) {
  Plot plot;
  plot.axes = PlotAxes::kLinear;
  plot.equal_aspect = equal_aspect;
  plot.width = 900;  // a wide plot area: unequal scales would make an ellipse
  plot.height = 360;
  PlotSeries circle{"orbit", {}, {}, {}};
  for (int k = 0; k < 64; ++k) {
    circle.x.push_back(std::cos(2 * M_PI * k / 64));
    circle.y.push_back(std::sin(2 * M_PI * k / 64));
  }
  circle.dots = false;
  plot.series.push_back(circle);
  return plot;
}

TEST(Plot, EqualAspectDrawsACircleRound) {
  EXPECT_LT(RadiusRatio(PolylinePoints(RenderPlotSvg(UnitCircle(true)), "orbit")), 1.001);
  EXPECT_GT(RadiusRatio(PolylinePoints(RenderPlotSvg(UnitCircle(false)), "orbit")), 1.5);
  // The raster agrees: the circle's ink is as wide as it is tall (no
  // legend, whose line has the same colour).
  Plot plot = UnitCircle(true);
  plot.legend = false;
  const Image image = RenderPlotImage(plot);
  int x0 = image.width(), x1 = -1, y0 = image.height(), y1 = -1;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      if (!(image.Get(x, y) == SeriesColor(0))) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x);
      y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  ASSERT_GT(x1, x0);
  EXPECT_NEAR(x1 - x0, y1 - y0, 2);
  EXPECT_GT(y1 - y0, 150);
}

TEST(Plot, GuidesAreDashedGrayWithoutDotsAndLeaveThePaletteToTheData) {
  Plot plot = UnitCircle(true);
  plot.series[0].dashed = true;
  plot.series[0].name = "exact";
  plot.series.push_back({"path", {1, 0, -1}, {0, 1, 0}, {}});
  const std::string svg = RenderPlotSvg(plot);
  EXPECT_EQ(Count(svg, "class=\"guide\""), 1);
  EXPECT_EQ(Count(svg, "<circle"), 3) << "the path's dots only";
  EXPECT_NE(svg.find("data-series=\"path\" stroke=\"#0072b2\""), std::string::npos)
      << "the first data series gets the first palette colour";
  EXPECT_LT(svg.find("data-series=\"exact\""), svg.find("data-series=\"path\""))
      << "guides are drawn under the data";
}

TEST(PlotGrid, PanelsTileTheirCellsEachWithItsOwnTitles) {
  PlotGrid grid;
  grid.title = "three panels";
  grid.columns = 2;
  grid.panel_width = 300;
  grid.panel_height = 240;
  for (int i = 0; i < 3; ++i) {
    Plot panel = UnitCircle(true);
    panel.title = "panel " + std::to_string(i);
    panel.subtitle = "area factor 1.0" + std::to_string(i);
    panel.legend = false;
    grid.panels.push_back(panel);
  }
  EXPECT_EQ(PlotGridWidth(grid), 600);
  EXPECT_EQ(PlotGridHeight(grid), 40 + 2 * 240);
  const std::string svg = RenderPlotGridSvg(grid);
  EXPECT_NE(svg.find("data-panel=\"0\" transform=\"translate(0,40)\""), std::string::npos);
  EXPECT_NE(svg.find("data-panel=\"1\" transform=\"translate(300,40)\""), std::string::npos);
  EXPECT_NE(svg.find("data-panel=\"2\" transform=\"translate(0,280)\""), std::string::npos);
  EXPECT_EQ(Count(svg, "<clipPath id=\"area"), 3);
  EXPECT_EQ(Count(svg, "clipPath id=\"area1\""), 1) << "clip paths are unique per panel";
  for (int i = 0; i < 3; ++i) {
    EXPECT_NE(svg.find("area factor 1.0" + std::to_string(i)), std::string::npos) << i;
  }
  // Each panel's circle is round in its own cell.
  EXPECT_LT(RadiusRatio(PolylinePoints(svg, "orbit")), 1.001);
  const Image image = RenderPlotGridImage(grid);
  EXPECT_EQ(image.width(), 600);
  EXPECT_EQ(image.height(), 520);
  // The empty fourth cell stays paper; the third holds the circle's ink.
  int ink_in_third = 0, ink_in_fourth = 0;
  for (int y = 280; y < 520; ++y) {
    for (int x = 0; x < 600; ++x) {
      if (image.Get(x, y) == SeriesColor(0)) ++(x < 300 ? ink_in_third : ink_in_fourth);
    }
  }
  EXPECT_GT(ink_in_third, 100);
  EXPECT_EQ(ink_in_fourth, 0);
}

}  // namespace
}  // namespace eddy::render
