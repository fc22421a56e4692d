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

// A series in axis units (log10 of the data on log-log axes), finite
// points only.
struct AxisSeries {
  std::string name;
  std::vector<double> lx, ly;
  std::vector<bool> hollow;
  bool dots = true, dashed = false;
  Rgb color;
};

// Where everything goes, shared by both backends.
struct Layout {
  double left, top, right, bottom;  // plot area in pixels
  double x0, x1, y0, y1;            // visible ranges in axis units
  std::vector<double> x_ticks, y_ticks;
  std::vector<AxisSeries> series;
  int title_scale = 2, subtitle_scale = 2;  // font scales of the PNG text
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

// Ticks at multiples of a step chosen for at most `max_ticks` over
// [lo, hi]: {0.25, 0.5, 1, 2, 5, ...} decades on log axes, 1, 2 or 5 times
// a power of ten on linear ones.
std::vector<double> Ticks(double lo, double hi, bool log, int max_ticks) {
  const double span = hi - lo;
  double step = 0.25;
  if (log) {
    for (double candidate : {0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0}) {
      step = candidate;
      if (span / candidate <= max_ticks) break;
    }
  } else {
    const double magnitude = std::pow(10.0, std::floor(std::log10(span / max_ticks)));
    for (double m : {1.0, 2.0, 5.0, 10.0}) {
      step = m * magnitude;
      if (span / step <= max_ticks) break;
    }
  }
  std::vector<double> ticks;
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; k += 1) {
    const double t = k * step;
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

// Least-squares slope of ly on lx; NaN with fewer than two points.
double FitSlope(const AxisSeries& s) {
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

int LegendWidth(const Plot& plot) {
  if (!plot.legend) return 0;
  size_t longest = 4;
  for (const PlotSeries& s : plot.series) longest = std::max(longest, s.name.size());
  return static_cast<int>(longest) * 12 + 44;
}

// Scale 2 if `text` fits in `width` pixels at scale 2, else 1.
int FittingScale(const std::string& text, double width) {
  return TextWidth(text, 2) <= width ? 2 : 1;
}

// Each series in axis units with its colour: guides gray, the others the
// palette in order.
std::vector<AxisSeries> ToAxisUnits(const Plot& plot) {
  const bool log = plot.axes == PlotAxes::kLogLog;
  std::vector<AxisSeries> all;
  size_t palette = 0;
  for (const PlotSeries& s : plot.series) {
    AxisSeries a{s.name, {}, {}, {}, s.dots && !s.dashed, s.dashed,
                 s.dashed ? kReference : SeriesColor(palette++)};
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      if (log && (!(s.x[i] > 0) || !(s.y[i] > 0))) continue;
      a.lx.push_back(log ? std::log10(s.x[i]) : s.x[i]);
      a.ly.push_back(log ? std::log10(s.y[i]) : s.y[i]);
      a.hollow.push_back(i < s.hollow.size() && s.hollow[i]);
    }
    all.push_back(std::move(a));
  }
  return all;
}

// Widens [*lo, *hi] about its centre to `span`.
void Widen(double* lo, double* hi, double span) {
  const double centre = 0.5 * (*lo + *hi);
  *lo = centre - 0.5 * span;
  *hi = centre + 0.5 * span;
}

Layout MakeLayout(const Plot& plot) {
  const bool log = plot.axes == PlotAxes::kLogLog;
  Layout l;
  l.left = 78;
  l.right = plot.width - LegendWidth(plot) - 24;
  l.title_scale = FittingScale(plot.title, plot.width - 16);
  l.subtitle_scale = FittingScale(plot.subtitle, plot.width - 16);
  l.top = plot.title.empty() ? 24 : 44;
  if (!plot.subtitle.empty()) l.top += 20;
  l.bottom = plot.height - 56;
  l.series = ToAxisUnits(plot);

  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const AxisSeries& s : l.series) {
    for (size_t i = 0; i < s.lx.size(); ++i) {
      xmin = std::min(xmin, s.lx[i]);
      xmax = std::max(xmax, s.lx[i]);
      ymin = std::min(ymin, s.ly[i]);
      ymax = std::max(ymax, s.ly[i]);
    }
  }
  if (log) {
    if (!(xmin <= xmax)) xmin = -3, xmax = 0, ymin = -6, ymax = 0;  // no data
    if (xmax - xmin < 0.5) xmin -= 0.25, xmax += 0.25;
    if (ymax - ymin < 1) ymin -= 0.5, ymax += 0.5;
    // Room above the data for the reference anchor, and margins.
    const double xpad = 0.15 * (xmax - xmin), ypad = 0.06 * (ymax - ymin);
    l.x0 = xmin - xpad;
    l.x1 = xmax + xpad;
    l.y0 = ymin - ypad - 0.5;
    l.y1 = ymax + ypad;
  } else {
    if (!(xmin <= xmax)) xmin = 0, xmax = 1, ymin = 0, ymax = 1;  // no data
    // A flat range gets a unit (or 10% of its size) around it.
    if (!(xmax - xmin > 0)) Widen(&xmin, &xmax, std::max(1.0, 0.2 * std::abs(xmin)));
    if (!(ymax - ymin > 0)) Widen(&ymin, &ymax, std::max(1.0, 0.2 * std::abs(ymin)));
    const double xpad = 0.05 * (xmax - xmin), ypad = 0.05 * (ymax - ymin);
    l.x0 = xmin - xpad;
    l.x1 = xmax + xpad;
    l.y0 = ymin - ypad;
    l.y1 = ymax + ypad;
    if (plot.equal_aspect) {
      // The larger of the two data units per pixel, on both axes.
      const double per_pixel =
          std::max((l.x1 - l.x0) / (l.right - l.left), (l.y1 - l.y0) / (l.bottom - l.top));
      Widen(&l.x0, &l.x1, per_pixel * (l.right - l.left));
      Widen(&l.y0, &l.y1, per_pixel * (l.bottom - l.top));
    }
  }
  // About one tick per 70 pixels across and 50 up, 4 to 8 of them.
  l.x_ticks = Ticks(l.x0, l.x1, log, std::clamp(static_cast<int>((l.right - l.left) / 70), 4, 8));
  l.y_ticks = Ticks(l.y0, l.y1, log, std::clamp(static_cast<int>((l.bottom - l.top) / 50), 4, 8));
  if (!log) return l;

  // Each reference slope runs parallel to the series whose fitted slope is
  // closest to it, half a decade below that series and over its h range,
  // so an order can be read off by eye.
  for (double slope : plot.reference_slopes) {
    const AxisSeries* best = nullptr;
    double best_gap = INFINITY;
    for (const AxisSeries& ls : l.series) {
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

// The plot's elements, in its own pixel coordinates; `id` makes its clip
// path's name unique within a document.
void WriteSvgBody(std::ostream& s, const Plot& plot, const std::string& id) {
  const Layout l = MakeLayout(plot);
  s << "<defs><clipPath id=\"" << id << "\"><rect x=\"" << l.left << "\" y=\"" << l.top
    << "\" width=\"" << l.right - l.left << "\" height=\"" << l.bottom - l.top
    << "\"/></clipPath></defs>\n";
  const double centre = plot.legend ? (l.left + l.right) / 2 : plot.width / 2.0;
  if (!plot.title.empty()) {
    s << "<text x=\"" << centre << "\" y=\"26\" text-anchor=\"middle\" font-size=\""
      << (l.title_scale == 2 ? 16 : 11) << "\" font-weight=\"bold\">" << XmlEscape(plot.title)
      << "</text>\n";
  }
  if (!plot.subtitle.empty()) {
    s << "<text class=\"subtitle\" x=\"" << centre << "\" y=\"" << (plot.title.empty() ? 26 : 46)
      << "\" text-anchor=\"middle\" font-size=\"" << (l.subtitle_scale == 2 ? 13 : 10) << "\">"
      << XmlEscape(plot.subtitle) << "</text>\n";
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
    s << "<text class=\"x-tick\" x=\"" << l.PixelX(t) << "\" y=\"" << l.bottom + 18
      << "\" text-anchor=\"middle\">" << FormatTick(t) << "</text>\n";
  }
  for (double t : l.y_ticks) {
    s << "<text class=\"y-tick\" x=\"" << l.left - 8 << "\" y=\"" << l.PixelY(t) + 4
      << "\" text-anchor=\"end\">" << FormatTick(t) << "</text>\n";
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
  // Curves: guides first, under the data.
  s << "<g clip-path=\"url(#" << id
    << ")\" fill=\"none\" stroke-width=\"2\" stroke-linejoin=\"round\">\n";
  for (bool guides : {true, false}) {
    for (const AxisSeries& ls : l.series) {
      if (ls.dashed != guides) continue;
      const std::string color = Hex(ls.color);
      s << "<polyline data-series=\"" << XmlEscape(ls.name) << "\" stroke=\"" << color
        << (ls.dashed ? "\" class=\"guide\" stroke-width=\"1.5\" stroke-dasharray=\"6 5" : "")
        << "\" points=\"";
      for (size_t k = 0; k < ls.lx.size(); ++k) {
        s << (k ? " " : "") << l.PixelX(ls.lx[k]) << ',' << l.PixelY(ls.ly[k]);
      }
      s << "\"><title>" << XmlEscape(ls.name) << "</title></polyline>\n";
      for (size_t k = 0; ls.dots && k < ls.lx.size(); ++k) {
        s << "<circle cx=\"" << l.PixelX(ls.lx[k]) << "\" cy=\"" << l.PixelY(ls.ly[k])
          << (ls.hollow[k]
                  ? "\" r=\"3.5\" data-hollow=\"1\" fill=\"#ffffff\" stroke-width=\"1.5\" stroke=\""
                  : "\" r=\"3\" stroke=\"none\" fill=\"")
          << color << "\"/>\n";
      }
    }
  }
  s << "</g>\n";
  if (!plot.legend) return;
  const double lx = l.right + 16;
  const double ly = l.top + 4;
  s << "<g>\n";
  for (size_t i = 0; i < l.series.size(); ++i) {
    const double y = ly + kLegendRow * static_cast<double>(i) + 8;
    s << "<line x1=\"" << lx << "\" y1=\"" << y << "\" x2=\"" << lx + 24 << "\" y2=\"" << y
      << "\" stroke=\"" << Hex(l.series[i].color) << "\" stroke-width=\"2.5\""
      << (l.series[i].dashed ? " stroke-dasharray=\"6 5\"" : "") << "/>\n";
    s << "<text x=\"" << lx + 32 << "\" y=\"" << y + 4 << "\" fill=\"" << Hex(kInk) << "\">"
      << XmlEscape(l.series[i].name) << "</text>\n";
  }
  s << "</g>\n";
}

void OpenSvg(std::ostream& s, int width, int height) {
  s.precision(6);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << ' ' << height
    << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"13\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

void DrawCentred(Image& image, double centre, int y, const std::string& text, int scale) {
  DrawText(image, static_cast<int>(centre) - TextWidth(text, scale) / 2, y, text, kInk, scale);
}

// A polyline clipped to the plot area: solid, or dashed with one dash
// pattern running along the whole line (so short segments, a sampled
// circle's, still show dashes).
void DrawCurve(Image& image, const Layout& l, const AxisSeries& ls) {
  constexpr double kDash = 6, kGap = 5;
  double phase = 0;  // distance along the current dash + gap period
  for (size_t k = 0; k + 1 < ls.lx.size(); ++k) {
    double x0 = l.PixelX(ls.lx[k]), y0 = l.PixelY(ls.ly[k]);
    double x1 = l.PixelX(ls.lx[k + 1]), y1 = l.PixelY(ls.ly[k + 1]);
    if (!ClipSegment(l.left, l.top, l.right, l.bottom, &x0, &y0, &x1, &y1)) continue;
    if (!ls.dashed) {
      DrawLine(image, x0, y0, x1, y1, ls.color, 2.0);
      continue;
    }
    DrawDashedLine(image, x0, y0, x1, y1, ls.color, 1.5, kDash, kGap, &phase);
  }
  for (size_t k = 0; ls.dots && k < ls.lx.size(); ++k) {
    const double x = l.PixelX(ls.lx[k]), y = l.PixelY(ls.ly[k]);
    if (x < l.left || x > l.right || y < l.top || y > l.bottom) continue;
    FillDisc(image, x, y, ls.hollow[k] ? 3.5 : 3, ls.color);
    if (ls.hollow[k]) FillDisc(image, x, y, 2, kPaper);
  }
}

}  // namespace

Rgb SeriesColor(size_t index) { return kPalette[index % (sizeof kPalette / sizeof kPalette[0])]; }

std::string RenderPlotSvg(const Plot& plot) {
  std::ostringstream s;
  OpenSvg(s, plot.width, plot.height);
  WriteSvgBody(s, plot, "area");
  s << "</svg>\n";
  return s.str();
}

Image RenderPlotImage(const Plot& plot) {
  const Layout l = MakeLayout(plot);
  Image image(plot.width, plot.height, 3);
  image.Fill(kPaper);
  const int scale = 2;
  const int small = 1;
  const double centre = plot.legend ? (l.left + l.right) / 2 : plot.width / 2.0;
  if (!plot.title.empty()) DrawCentred(image, centre, 12, plot.title, l.title_scale);
  if (!plot.subtitle.empty()) {
    DrawCentred(image, centre, plot.title.empty() ? 12 : 34, plot.subtitle, l.subtitle_scale);
  }
  for (double t : l.x_ticks) {
    DrawLine(image, l.PixelX(t), l.top, l.PixelX(t), l.bottom, kGrid);
    DrawCentred(image, l.PixelX(t), static_cast<int>(l.bottom) + 8, FormatTick(t), scale);
  }
  for (double t : l.y_ticks) {
    DrawLine(image, l.left, l.PixelY(t), l.right, l.PixelY(t), kGrid);
    const std::string label = FormatTick(t);
    DrawText(image, static_cast<int>(l.left) - 8 - TextWidth(label, scale),
             static_cast<int>(l.PixelY(t)) - TextHeight(scale) / 2, label, kInk, scale);
  }
  DrawCentred(image, (l.left + l.right) / 2, plot.height - 22, plot.x_label, scale);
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
  for (bool guides : {true, false}) {
    for (const AxisSeries& ls : l.series) {
      if (ls.dashed == guides) DrawCurve(image, l, ls);
    }
  }
  if (!plot.legend) return image;
  const int lx = static_cast<int>(l.right) + 16;
  const int ly = static_cast<int>(l.top) + 4;
  for (size_t i = 0; i < l.series.size(); ++i) {
    const int y = ly + kLegendRow * static_cast<int>(i) + 8;
    if (l.series[i].dashed) {
      DrawDashedLine(image, lx, y, lx + 24, y, l.series[i].color, 2.5, 6, 5);
    } else {
      DrawLine(image, lx, y, lx + 24, y, l.series[i].color, 2.5);
    }
    DrawText(image, lx + 32, y - TextHeight(scale) / 2, l.series[i].name, kInk, scale);
  }
  return image;
}

namespace {

constexpr int kGridTitleBand = 40;  // pixels above the panels when the grid has a title

int GridColumns(const PlotGrid& grid) {
  return std::max(1, std::min(grid.columns, static_cast<int>(grid.panels.size())));
}

int GridRows(const PlotGrid& grid) {
  const int columns = GridColumns(grid);
  return std::max(1, (static_cast<int>(grid.panels.size()) + columns - 1) / columns);
}

int TitleBand(const PlotGrid& grid) { return grid.title.empty() ? 0 : kGridTitleBand; }

// Panel i sized to the grid's cell.
Plot Panel(const PlotGrid& grid, size_t i) {
  Plot panel = grid.panels[i];
  panel.width = grid.panel_width;
  panel.height = grid.panel_height;
  return panel;
}

}  // namespace

int PlotGridWidth(const PlotGrid& grid) { return GridColumns(grid) * grid.panel_width; }

int PlotGridHeight(const PlotGrid& grid) {
  return TitleBand(grid) + GridRows(grid) * grid.panel_height;
}

std::string RenderPlotGridSvg(const PlotGrid& grid) {
  std::ostringstream s;
  OpenSvg(s, PlotGridWidth(grid), PlotGridHeight(grid));
  if (!grid.title.empty()) {
    s << "<text x=\"" << PlotGridWidth(grid) / 2.0
      << "\" y=\"27\" text-anchor=\"middle\" font-size=\"18\" font-weight=\"bold\">"
      << XmlEscape(grid.title) << "</text>\n";
  }
  const int columns = GridColumns(grid);
  for (size_t i = 0; i < grid.panels.size(); ++i) {
    const int x = static_cast<int>(i % columns) * grid.panel_width;
    const int y = TitleBand(grid) + static_cast<int>(i / columns) * grid.panel_height;
    s << "<g data-panel=\"" << i << "\" transform=\"translate(" << x << ',' << y << ")\">\n";
    WriteSvgBody(s, Panel(grid, i), "area" + std::to_string(i));
    s << "</g>\n";
  }
  s << "</svg>\n";
  return s.str();
}

Image RenderPlotGridImage(const PlotGrid& grid) {
  Image image(PlotGridWidth(grid), PlotGridHeight(grid), 3);
  image.Fill(kPaper);
  if (!grid.title.empty()) {
    DrawCentred(image, image.width() / 2.0, 12, grid.title,
                FittingScale(grid.title, image.width() - 16));
  }
  const int columns = GridColumns(grid);
  for (size_t i = 0; i < grid.panels.size(); ++i) {
    image.Paste(RenderPlotImage(Panel(grid, i)), static_cast<int>(i % columns) * grid.panel_width,
                TitleBand(grid) + static_cast<int>(i / columns) * grid.panel_height);
  }
  return image;
}

}  // namespace eddy::render
