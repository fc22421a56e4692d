// Log-log line plots (a convergence study: log10 error against log10 h),
// drawn either as SVG text or as a raster Image with the built-in font.
// Both backends share one layout, so the SVG and the PNG of a plot agree.
//
// Example:
//   LogLogPlot plot;
//   plot.title = "circle, 1 lap";
//   plot.series.push_back({"rk4", {0.39, 0.2, 0.1}, {1e-3, 6e-5, 4e-6}});
//   std::string svg = RenderPlotSvg(plot);
//   Image png = RenderPlotImage(plot);

#ifndef EDDY_CLIENT_RENDER_PLOT_H_
#define EDDY_CLIENT_RENDER_PLOT_H_

#include <string>
#include <vector>

#include "client/render/image.h"

namespace eddy::render {

// One curve: points (x[i], y[i]) in data units (both > 0; the plot takes
// log10). Non-finite or non-positive points are left out.
struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  // Per point (empty = none): drawn as an open ring instead of a dot, e.g.
  // a row a fit left out.
  std::vector<bool> hollow;
};

struct LogLogPlot {
  std::string title;
  std::string x_label = "log10 h";
  std::string y_label = "log10 error";
  std::vector<PlotSeries> series;
  // Dashed reference lines of these slopes (in decades per decade), drawn
  // through a common anchor above the data so orders can be read off.
  std::vector<double> reference_slopes = {1, 2, 4};
  int width = 960;  // pixels (SVG user units); the legend takes the right part
  int height = 560;
};

// A self-contained SVG document: one <polyline> per series (with a
// data-series attribute and a <title> naming it), its points as circles
// (hollow ones white-filled with data-hollow="1"), a legend, axes with ticks
// at the log10 values, and dashed reference slopes.
std::string RenderPlotSvg(const LogLogPlot& plot);

// The same plot as an RGB image of plot.width x plot.height.
Image RenderPlotImage(const LogLogPlot& plot);

// The series colours (Okabe & Ito's colour-blind-safe palette), cycled.
Rgb SeriesColor(size_t index);

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_PLOT_H_
