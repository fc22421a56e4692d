// Raster drawing on an Image: anti-aliased lines of any width, dashed
// lines, discs, arrows, rectangles; and an additive Accumulator for
// particle trails (density plus a density-weighted scalar such as speed).
// Coordinates are in pixels with (0, 0) the top-left corner of the top-left
// pixel; pixel (i, j) has its centre at (i + 0.5, j + 0.5).

#ifndef EDDY_CLIENT_RENDER_RASTER_H_
#define EDDY_CLIENT_RENDER_RASTER_H_

#include <vector>

#include "client/render/colormap.h"
#include "client/render/image.h"

namespace eddy::render {

// A line of `width` pixels from (x0, y0) to (x1, y1) with round caps,
// coverage-blended over the image (opacity `alpha` in [0, 1]).
void DrawLine(Image& image, double x0, double y0, double x1, double y1, Rgb color,
              double width = 1.0, double alpha = 1.0);

// The same line drawn in dashes of `dash` pixels separated by `gap` pixels.
// With `phase` (how far into a dash + gap period the line starts, updated
// to where it ends), the pattern runs on across the segments of a polyline;
// null starts with a dash.
void DrawDashedLine(Image& image, double x0, double y0, double x1, double y1, Rgb color,
                    double width, double dash, double gap, double* phase = nullptr);

// A filled disc, anti-aliased at the edge.
void FillDisc(Image& image, double cx, double cy, double radius, Rgb color, double alpha = 1.0);

// A line from tail to tip with a filled triangular head of `head` pixels.
void DrawArrow(Image& image, double x0, double y0, double x1, double y1, Rgb color,
               double width = 1.0, double head = 5.0);

// Fills the pixels whose centres lie in [x0, x1) x [y0, y1).
void FillRect(Image& image, int x0, int y0, int x1, int y1, Rgb color);

// Clips the segment to [xmin, xmax] x [ymin, ymax] (Liang-Barsky); false if
// nothing is left.
bool ClipSegment(double xmin, double ymin, double xmax, double ymax, double* x0, double* y0,
                 double* x1, double* y1);

// Accumulator: additive splatting of points and lines, for trails. Each
// pixel holds a density (sum of weights) and the weighted sum of a scalar,
// so that ScalarMean() is the density-weighted average of that scalar.
class Accumulator {
 public:
  Accumulator(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }

  // Adds `weight` at (x, y), split bilinearly over the four nearest pixels.
  void AddPoint(double x, double y, double weight, double scalar);
  // Adds a line with `weight` per pixel of length (sampled every half pixel),
  // so the total deposited is weight * length.
  void AddLine(double x0, double y0, double x1, double y1, double weight, double scalar);

  double Density(int x, int y) const { return density_[Index(x, y)]; }
  // The density-weighted mean scalar at a pixel; 0 where nothing landed.
  double ScalarMean(int x, int y) const;

  // The q-quantile (q in [0, 1]) of the non-zero densities; 0 if all zero.
  double DensityQuantile(double q) const;
  // The q-quantile of the per-pixel mean scalar over non-zero pixels.
  double ScalarQuantile(double q) const;

 private:
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * width_ + x; }

  int width_, height_;
  std::vector<float> density_;
  std::vector<float> weighted_scalar_;
};

// Tone-maps an Accumulator into an RGB image for a dark background: the
// brightness is log(1 + d / k) / log(1 + d_max / k) with d_max the 99.5th
// percentile density (k = d_max / 64, so faint trails stay visible), and
// the hue is viridis of the mean scalar over its 2nd..98th percentile
// range, starting at 0.15 so slow trails are not lost in the background.
// With color_by_density the hue is viridis of the brightness instead.
Image ToneMapTrails(const Accumulator& accumulator, Rgb background, bool color_by_density = false);

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_RASTER_H_
