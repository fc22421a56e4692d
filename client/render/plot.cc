#include "client/render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "client/common/xml_escape.h"
#include "client/render/font.h"
#include "client/render/raster.h"

namespace eddy::render {

using client::XmlEscape;
namespace {

// Okabe & Ito (2008), without the yellow that vanishes on white.
constexpr Rgb kPalette[] = {{0, 114, 178}, {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
                            {230, 159, 0}, {86, 180, 233}, {0, 0, 0}};
constexpr Rgb kInk = {40, 40, 40};
constexpr Rgb kGrid = {228, 228, 228};
constexpr Rgb kReference = {150, 150, 150};
constexpr Rgb kPaper = {255, 255, 255};  // the background

// A series in log10 units, finite points only.
struct LogSeries {
  std::string name;
  std::vector<double> lx, ly;
  std::vector<bool> hollow;
};

// Where everything goes, shared by both backends.
struct Layout {
  double left, top, right, bottom;  // plot area in pixels
  double x0, x1, y0, y1;            // visible log10 ranges
  std::vector<double> x_ticks, y_ticks;
  std::vector<LogSeries> series;
  // Reference lines clipped to the plot area, in pixels.
  struct Reference {
    double slope;
    double px0, py0, px1, py1;
    bool visible;
  };
  std::vector<Reference> references;

  double PixelX(double lx) const { return left + (lx - x0) / (x1 - x0) * (right - left); }
  double PixelY(double ly) const { return bottom - (ly - y0) / (y1 - y0) * (bottom - top); }
};

// Ticks at multiples of a step in {0.25, 0.5, 1, 2, 5, ...} decades chosen
// for about 4..8 ticks over [lo, hi].
std::vector<double> Ticks(double lo, double hi) {
  const double span = hi - lo;
  double step = 0.25;
  for (double candidate : {0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0}) {
    step = candidate;
    if (span / candidate <= 8) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 ? 0.0 : t);
  }
  return ticks;
}

// Least-squares slope of ly on lx; NaN with fewer than two points.
double FitSlope(const LogSeries& s) {
  const size_t n = s.lx.size();
  if (n < 2) return NAN;
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) mx += s.lx[i], my += s.ly[i];
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < n; ++i) {
    sxy += (s.lx[i] - mx) * (s.ly[i] - my);
    sxx += (s.lx[i] - mx) * (s.lx[i] - mx);
  }
  return sxx > 0 ? sxy / sxx : NAN;
}

std::string FormatTick(double v) {
  char buffer[32];
  if (std::abs(v - std::round(v)) < 1e-9) {
    std::snprintf(buffer, sizeof buffer, "%.0f", v);
  } else {
    std::snprintf(buffer, sizeof buffer, "%.3g", v);
  }
  return buffer;
}

std::string FormatSlope(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "slope %g", s);
  return buffer;
}

// The legend sits right of the plot area, one row per series; its width
// fits the longest name in the PNG font (12 px per character at scale 2).
constexpr int kLegendRow = 22;

int LegendWidth(const LogLogPlot& plot) {
  size_t longest = 4;
  for (const PlotSeries& s : plot.series) longest = std::max(longest, s.name.size());
  return static_cast<int>(longest) * 12 + 44;
}

Layout MakeLayout(const LogLogPlot& plot) {
  Layout l;
  l.left = 78;
  l.top = plot.title.empty() ? 24 : 44;
  l.right = plot.width - LegendWidth(plot) - 24;
  l.bottom = plot.height - 56;

  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const PlotSeries& s : plot.series) {
    LogSeries ls{s.name, {}, {}, {}};
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!(s.x[i] > 0) || !(s.y[i] > 0) || !std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        continue;
      }
      ls.lx.push_back(std::log10(s.x[i]));
      ls.ly.push_back(std::log10(s.y[i]));
      ls.hollow.push_back(i < s.hollow.size() && s.hollow[i]);
      xmin = std::min(xmin, ls.lx.back());
      xmax = std::max(xmax, ls.lx.back());
      ymin = std::min(ymin, ls.ly.back());
      ymax = std::max(ymax, ls.ly.back());
    }
    l.series.push_back(std::move(ls));
  }
  if (!(xmin <= xmax)) xmin = -3, xmax = 0, ymin = -6, ymax = 0;  // no data
  if (xmax - xmin < 0.5) xmin -= 0.25, xmax += 0.25;
  if (ymax - ymin < 1) ymin -= 0.5, ymax += 0.5;
  // Room above the data for the reference anchor, and margins.
  const double xpad = 0.15 * (xmax - xmin), ypad = 0.06 * (ymax - ymin);
  l.x0 = xmin - xpad;
  l.x1 = xmax + xpad;
  l.y0 = ymin - ypad - 0.5;
  l.y1 = ymax + ypad;
  l.x_ticks = Ticks(l.x0, l.x1);
  l.y_ticks = Ticks(l.y0, l.y1);

  // Each reference slope runs parallel to the series whose fitted slope is
  // closest to it, half a decade below that series and over its h range,
  // so an order can be read off by eye.
  for (double slope : plot.reference_slopes) {
    const LogSeries* best = nullptr;
    double best_gap = INFINITY;
    for (const LogSeries& ls : l.series) {
      const double fit = FitSlope(ls);
      if (std::isfinite(fit) && std::abs(fit - slope) < best_gap) {
        best_gap = std::abs(fit - slope);
        best = &ls;
      }
    }
    double ax0 = xmin, ax1 = xmax, ay0 = ymin;
    if (best != nullptr) {
      const size_t k = std::min_element(best->lx.begin(), best->lx.end()) - best->lx.begin();
      ax0 = best->lx[k];
      ax1 = *std::max_element(best->lx.begin(), best->lx.end());
      ay0 = best->ly[k] - 0.5;
    }
    double px0 = l.PixelX(ax0), py0 = l.PixelY(ay0);
    double px1 = l.PixelX(ax1), py1 = l.PixelY(ay0 + slope * (ax1 - ax0));
    const bool visible = ClipSegment(l.left, l.top, l.right, l.bottom, &px0, &py0, &px1, &py1);
    l.references.push_back({slope, px0, py0, px1, py1, visible});
  }
  return l;
}

std::string Hex(Rgb c) {
  char buffer[8];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", c.r, c.g, c.b);
  return buffer;
}

}  // namespace

Rgb SeriesColor(size_t index) { return kPalette[index % (sizeof kPalette / sizeof kPalette[0])]; }

std::string RenderPlotSvg(const LogLogPlot& plot) {
  const Layout l = MakeLayout(plot);
  std::ostringstream s;
  s.precision(6);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << plot.width << "\" height=\""
    << plot.height << "\" viewBox=\"0 0 " << plot.width << ' ' << plot.height
    << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"13\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<defs><clipPath id=\"area\"><rect x=\"" << l.left << "\" y=\"" << l.top << "\" width=\""
    << l.right - l.left << "\" height=\"" << l.bottom - l.top << "\"/></clipPath></defs>\n";
  if (!plot.title.empty()) {
    s << "<text x=\"" << (l.left + l.right) / 2 << "\" y=\"26\" text-anchor=\"middle\" "
      << "font-size=\"16\" font-weight=\"bold\">" << XmlEscape(plot.title) << "</text>\n";
  }
  // Grid and ticks.
  s << "<g stroke=\"" << Hex(kGrid) << "\" stroke-width=\"1\">\n";
  for (double t : l.x_ticks) {
    s << "<line x1=\"" << l.PixelX(t) << "\" y1=\"" << l.top << "\" x2=\"" << l.PixelX(t)
      << "\" y2=\"" << l.bottom << "\"/>\n";
  }
  for (double t : l.y_ticks) {
    s << "<line x1=\"" << l.left << "\" y1=\"" << l.PixelY(t) << "\" x2=\"" << l.right << "\" y2=\""
      << l.PixelY(t) << "\"/>\n";
  }
  s << "</g>\n<g fill=\"" << Hex(kInk) << "\">\n";
  for (double t : l.x_ticks) {
    s << "<text x=\"" << l.PixelX(t) << "\" y=\"" << l.bottom + 18 << "\" text-anchor=\"middle\">"
      << FormatTick(t) << "</text>\n";
  }
  for (double t : l.y_ticks) {
    s << "<text x=\"" << l.left - 8 << "\" y=\"" << l.PixelY(t) + 4 << "\" text-anchor=\"end\">"
      << FormatTick(t) << "</text>\n";
  }
  s << "<text x=\"" << (l.left + l.right) / 2 << "\" y=\"" << plot.height - 14
    << "\" text-anchor=\"middle\">" << XmlEscape(plot.x_label) << "</text>\n";
  s << "<text transform=\"translate(20," << (l.top + l.bottom) / 2
    << ") rotate(-90)\" text-anchor=\"middle\">" << XmlEscape(plot.y_label) << "</text>\n";
  s << "</g>\n";
  s << "<rect x=\"" << l.left << "\" y=\"" << l.top << "\" width=\"" << l.right - l.left
    << "\" height=\"" << l.bottom - l.top << "\" fill=\"none\" stroke=\"" << Hex(kInk) << "\"/>\n";
  // Reference slopes.
  s << "<g stroke=\"" << Hex(kReference) << "\" stroke-width=\"1.2\" stroke-dasharray=\"6 5\" "
    << "fill=\"none\">\n";
  for (const Layout::Reference& r : l.references) {
    if (!r.visible) continue;
    s << "<line class=\"reference\" x1=\"" << r.px0 << "\" y1=\"" << r.py0 << "\" x2=\"" << r.px1
      << "\" y2=\"" << r.py1 << "\"/>\n";
  }
  s << "</g>\n<g fill=\"" << Hex(kReference) << "\" font-size=\"11\">\n";
  for (const Layout::Reference& r : l.references) {
    if (!r.visible) continue;
    s << "<text x=\"" << r.px0 - 4 << "\" y=\"" << r.py0 + 4 << "\" text-anchor=\"end\">"
      << FormatSlope(r.slope) << "</text>\n";
  }
  s << "</g>\n";
  // Curves.
  s << "<g clip-path=\"url(#area)\" fill=\"none\" stroke-width=\"2\" stroke-linejoin=\"round\">\n";
  for (size_t i = 0; i < l.series.size(); ++i) {
    const LogSeries& ls = l.series[i];
    const std::string color = Hex(SeriesColor(i));
    s << "<polyline data-series=\"" << XmlEscape(ls.name) << "\" stroke=\"" << color << "\" points=\"";
    for (size_t k = 0; k < ls.lx.size(); ++k) {
      s << (k ? " " : "") << l.PixelX(ls.lx[k]) << ',' << l.PixelY(ls.ly[k]);
    }
    s << "\"><title>" << XmlEscape(ls.name) << "</title></polyline>\n";
    for (size_t k = 0; k < ls.lx.size(); ++k) {
      s << "<circle cx=\"" << l.PixelX(ls.lx[k]) << "\" cy=\"" << l.PixelY(ls.ly[k])
        << (ls.hollow[k] ? "\" r=\"3.5\" data-hollow=\"1\" fill=\"#ffffff\" stroke-width=\"1.5\" stroke=\""
                         : "\" r=\"3\" stroke=\"none\" fill=\"")
        << color << "\"/>\n";
    }
  }
  s << "</g>\n";
  // Legend.
  const double lx = l.right + 16;
  const double ly = l.top + 4;
  s << "<g>\n";
  for (size_t i = 0; i < l.series.size(); ++i) {
    const double y = ly + kLegendRow * static_cast<double>(i) + 8;
    s << "<line x1=\"" << lx << "\" y1=\"" << y << "\" x2=\"" << lx + 24 << "\" y2=\"" << y
      << "\" stroke=\"" << Hex(SeriesColor(i)) << "\" stroke-width=\"2.5\"/>\n";
    s << "<text x=\"" << lx + 32 << "\" y=\"" << y + 4 << "\" fill=\"" << Hex(kInk) << "\">"
      << XmlEscape(l.series[i].name) << "</text>\n";
  }
  s << "</g>\n</svg>\n";
  return s.str();
}

Image RenderPlotImage(const LogLogPlot& plot) {
  const Layout l = MakeLayout(plot);
  Image image(plot.width, plot.height, 3);
  image.Fill(kPaper);
  const int scale = 2;
  const int small = 1;
  if (!plot.title.empty()) {
    const int w = TextWidth(plot.title, scale);
    DrawText(image, static_cast<int>((l.left + l.right) / 2) - w / 2, 12, plot.title, kInk, scale);
  }
  for (double t : l.x_ticks) {
    DrawLine(image, l.PixelX(t), l.top, l.PixelX(t), l.bottom, kGrid);
    const std::string label = FormatTick(t);
    DrawText(image, static_cast<int>(l.PixelX(t)) - TextWidth(label, scale) / 2,
             static_cast<int>(l.bottom) + 8, label, kInk, scale);
  }
  for (double t : l.y_ticks) {
    DrawLine(image, l.left, l.PixelY(t), l.right, l.PixelY(t), kGrid);
    const std::string label = FormatTick(t);
    DrawText(image, static_cast<int>(l.left) - 8 - TextWidth(label, scale),
             static_cast<int>(l.PixelY(t)) - TextHeight(scale) / 2, label, kInk, scale);
  }
  DrawText(image, static_cast<int>((l.left + l.right) / 2) - TextWidth(plot.x_label, scale) / 2,
           plot.height - 22, plot.x_label, kInk, scale);
  DrawTextVertical(image, 8,
                   static_cast<int>((l.top + l.bottom) / 2) - TextWidth(plot.y_label, scale) / 2,
                   plot.y_label, kInk, scale);
  DrawLine(image, l.left, l.top, l.right, l.top, kInk);
  DrawLine(image, l.left, l.bottom, l.right, l.bottom, kInk);
  DrawLine(image, l.left, l.top, l.left, l.bottom, kInk);
  DrawLine(image, l.right, l.top, l.right, l.bottom, kInk);
  for (const Layout::Reference& r : l.references) {
    if (!r.visible) continue;
    DrawDashedLine(image, r.px0, r.py0, r.px1, r.py1, kReference, 1.2, 6, 5);
    const std::string label = FormatSlope(r.slope);
    DrawText(image, static_cast<int>(r.px0) - 4 - TextWidth(label, small),
             static_cast<int>(r.py0) - TextHeight(small) / 2, label, kReference, small);
  }
  for (size_t i = 0; i < l.series.size(); ++i) {
    const LogSeries& ls = l.series[i];
    for (size_t k = 0; k < ls.lx.size(); ++k) {
      double x0 = l.PixelX(ls.lx[k]), y0 = l.PixelY(ls.ly[k]);
      if (k + 1 < ls.lx.size()) {
        double x1 = l.PixelX(ls.lx[k + 1]), y1 = l.PixelY(ls.ly[k + 1]);
        if (ClipSegment(l.left, l.top, l.right, l.bottom, &x0, &y0, &x1, &y1)) {
          DrawLine(image, x0, y0, x1, y1, SeriesColor(i), 2.0);
        }
      }
      FillDisc(image, l.PixelX(ls.lx[k]), l.PixelY(ls.ly[k]), ls.hollow[k] ? 3.5 : 3,
               SeriesColor(i));
      if (ls.hollow[k]) FillDisc(image, l.PixelX(ls.lx[k]), l.PixelY(ls.ly[k]), 2, kPaper);
    }
  }
  const int lx = static_cast<int>(l.right) + 16;
  const int ly = static_cast<int>(l.top) + 4;
  for (size_t i = 0; i < l.series.size(); ++i) {
    const int y = ly + kLegendRow * static_cast<int>(i) + 8;
    DrawLine(image, lx, y, lx + 24, y, SeriesColor(i), 2.5);
    DrawText(image, lx + 32, y - TextHeight(scale) / 2, l.series[i].name, kInk, scale);
  }
  return image;
}

}  // namespace eddy::render
