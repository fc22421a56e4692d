// Line plots — log-log (a convergence study: log10 error against log10 h)
// or linear (a time series; an equal-aspect phase plane) — drawn either as
// SVG text or as a raster Image with the built-in font, alone or as a grid
// of small panels (small multiples). Both backends share one layout, so the
// SVG and the PNG of a plot agree.
//
// Example:
//   Plot plot;
//   plot.title = "circle, 1 lap";
//   plot.series.push_back({"rk4", {0.39, 0.2, 0.1}, {1e-3, 6e-5, 4e-6}});
//   std::string svg = RenderPlotSvg(plot);
//   Image png = RenderPlotImage(plot);
//
//   Plot orbit;  // a phase plane: x against v, a circle stays round
//   orbit.axes = PlotAxes::kLinear;
//   orbit.equal_aspect = true;

#ifndef EDDY_CLIENT_RENDER_PLOT_H_
#define EDDY_CLIENT_RENDER_PLOT_H_

#include <string>
#include <vector>

#include "client/render/image.h"

namespace eddy::render {

// One curve: points (x[i], y[i]) in data units. Log-log plots leave out
// non-positive points (they take log10); every plot leaves out non-finite
// ones.
struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  // Per point (empty = none): drawn as an open ring instead of a dot, e.g.
  // a row a fit left out.
  std::vector<bool> hollow;
  // A dot at each point; false draws the line alone.
  bool dots = true;
  // A dashed gray guide (e.g. an exact solution) instead of a palette
  // colour, without dots; guides take no palette colour from the data.
  bool dashed = false;
};

enum class PlotAxes {
  kLogLog,  // both axes log10 of the data; ticks in decades
  kLinear,  // both axes in data units
};

struct Plot {
  std::string title;
  // A second, smaller line under the title (a panel's annotation); empty =
  // none.
  std::string subtitle;
  std::string x_label = "log10 h";
  std::string y_label = "log10 error";
  PlotAxes axes = PlotAxes::kLogLog;
  // Linear axes only: a data unit spans as many pixels along x as along y
  // (the ranges widen to fit), so a circle is drawn round.
  bool equal_aspect = false;
  // The legend, right of the plot area; false gives the area that width.
  bool legend = true;
  std::vector<PlotSeries> series;
  // Log-log only: dashed reference lines of these slopes (in decades per
  // decade), drawn parallel to the series closest in slope so orders can
  // be read off.
  std::vector<double> reference_slopes = {1, 2, 4};
  int width = 960;  // pixels (SVG user units)
  int height = 560;
};

// A self-contained SVG document: one <polyline> per series (with a
// data-series attribute and a <title> naming it; guides have
// class="guide"), its points as circles (hollow ones white-filled with
// data-hollow="1"), a legend, axes with ticks, and dashed reference slopes
// (class="reference").
std::string RenderPlotSvg(const Plot& plot);

// The same plot as an RGB image of plot.width x plot.height.
Image RenderPlotImage(const Plot& plot);

// Small multiples: panels in rows of `columns`, each a whole Plot (its own
// title, subtitle and axes) drawn at panel_width x panel_height (the
// panels' own width and height are ignored), under an optional title band.
struct PlotGrid {
  std::string title;
  int columns = 2;  // >= 1
  int panel_width = 400;
  int panel_height = 400;
  std::vector<Plot> panels;  // row-major
};

// The grid's size in pixels: columns x panel_width wide (fewer columns if
// there are fewer panels), rows x panel_height high plus the title band.
int PlotGridWidth(const PlotGrid& grid);
int PlotGridHeight(const PlotGrid& grid);

// One SVG document: each panel is a <g data-panel="i"> translated to its
// cell, holding what RenderPlotSvg draws for it.
std::string RenderPlotGridSvg(const PlotGrid& grid);
// The same as an RGB image of PlotGridWidth x PlotGridHeight.
Image RenderPlotGridImage(const PlotGrid& grid);

// The series colours (Okabe & Ito's colour-blind-safe palette), cycled.
Rgb SeriesColor(size_t index);

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_PLOT_H_
