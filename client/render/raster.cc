#include "client/render/raster.h"

#include <algorithm>
#include <cmath>

namespace eddy::render {
namespace {

// Distance from p to the segment a-b.
double SegmentDistance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  const double length2 = dx * dx + dy * dy;
  double t = length2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / length2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (ax + t * dx), py - (ay + t * dy));
}

double Quantile(std::vector<float> values, double q) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

}  // namespace

void DrawLine(Image& image, double x0, double y0, double x1, double y1, Rgb color, double width,
              double alpha) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) {
    return;
  }
  const double half = std::max(width, 0.5) / 2;
  // Clip to the image (plus the line's half width) so that huge
  // coordinates cost nothing.
  if (!ClipSegment(-half - 1, -half - 1, image.width() + half + 1, image.height() + half + 1, &x0,
                   &y0, &x1, &y1)) {
    return;
  }
  const int xa = static_cast<int>(std::floor(std::min(x0, x1) - half - 1));
  const int xb = static_cast<int>(std::ceil(std::max(x0, x1) + half + 1));
  const int ya = static_cast<int>(std::floor(std::min(y0, y1) - half - 1));
  const int yb = static_cast<int>(std::ceil(std::max(y0, y1) + half + 1));
  for (int y = std::max(ya, 0); y <= std::min(yb, image.height() - 1); ++y) {
    for (int x = std::max(xa, 0); x <= std::min(xb, image.width() - 1); ++x) {
      const double d = SegmentDistance(x + 0.5, y + 0.5, x0, y0, x1, y1);
      // Coverage ramps over one pixel across the edge.
      const double coverage = std::clamp(half + 0.5 - d, 0.0, 1.0);
      if (coverage > 0) image.Blend(x, y, color, coverage * alpha);
    }
  }
}

void DrawDashedLine(Image& image, double x0, double y0, double x1, double y1, Rgb color,
                    double width, double dash, double gap, double* phase) {
  const double length = std::hypot(x1 - x0, y1 - y0);
  if (!(length > 0) || !(dash > 0)) return;
  const double period = dash + gap;
  const double ux = (x1 - x0) / length, uy = (y1 - y0) / length;
  double p = phase != nullptr ? *phase : 0;
  for (double s = 0; s < length;) {
    const bool in_dash = p < dash;
    const double run = std::min(length - s, (in_dash ? dash : period) - p);
    if (in_dash) {
      DrawLine(image, x0 + ux * s, y0 + uy * s, x0 + ux * (s + run), y0 + uy * (s + run), color,
               width);
    }
    s += run;
    p = std::fmod(p + run, period);
  }
  if (phase != nullptr) *phase = p;
}

void FillDisc(Image& image, double cx, double cy, double radius, Rgb color, double alpha) {
  const int xa = static_cast<int>(std::floor(cx - radius - 1));
  const int xb = static_cast<int>(std::ceil(cx + radius + 1));
  const int ya = static_cast<int>(std::floor(cy - radius - 1));
  const int yb = static_cast<int>(std::ceil(cy + radius + 1));
  for (int y = std::max(ya, 0); y <= std::min(yb, image.height() - 1); ++y) {
    for (int x = std::max(xa, 0); x <= std::min(xb, image.width() - 1); ++x) {
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
      const double coverage = std::clamp(radius + 0.5 - d, 0.0, 1.0);
      if (coverage > 0) image.Blend(x, y, color, coverage * alpha);
    }
  }
}

void DrawArrow(Image& image, double x0, double y0, double x1, double y1, Rgb color, double width,
               double head) {
  const double length = std::hypot(x1 - x0, y1 - y0);
  if (!(length > 0)) return;
  const double ux = (x1 - x0) / length, uy = (y1 - y0) / length;
  head = std::min(head, length);
  // The shaft stops at the head's base; the head is a filled triangle.
  const double bx = x1 - ux * head, by = y1 - uy * head;
  DrawLine(image, x0, y0, bx, by, color, width);
  const double half_base = head * 0.5;
  const double lx = bx - uy * half_base, ly = by + ux * half_base;
  const double rx = bx + uy * half_base, ry = by - ux * half_base;
  const int xa = static_cast<int>(std::floor(std::min({x1, lx, rx})));
  const int xb = static_cast<int>(std::ceil(std::max({x1, lx, rx})));
  const int ya = static_cast<int>(std::floor(std::min({y1, ly, ry})));
  const int yb = static_cast<int>(std::ceil(std::max({y1, ly, ry})));
  auto edge = [](double ax, double ay, double bx2, double by2, double px, double py) {
    return (bx2 - ax) * (py - ay) - (by2 - ay) * (px - ax);
  };
  for (int y = std::max(ya, 0); y <= std::min(yb, image.height() - 1); ++y) {
    for (int x = std::max(xa, 0); x <= std::min(xb, image.width() - 1); ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double e0 = edge(x1, y1, lx, ly, px, py);
      const double e1 = edge(lx, ly, rx, ry, px, py);
      const double e2 = edge(rx, ry, x1, y1, px, py);
      if ((e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0)) {
        image.Set(x, y, color);
      }
    }
  }
}

void FillRect(Image& image, int x0, int y0, int x1, int y1, Rgb color) {
  for (int y = std::max(y0, 0); y < std::min(y1, image.height()); ++y) {
    for (int x = std::max(x0, 0); x < std::min(x1, image.width()); ++x) image.Set(x, y, color);
  }
}

bool ClipSegment(double xmin, double ymin, double xmax, double ymax, double* x0, double* y0,
                 double* x1, double* y1) {
  const double dx = *x1 - *x0, dy = *y1 - *y0;
  double t0 = 0, t1 = 1;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {*x0 - xmin, xmax - *x0, *y0 - ymin, ymax - *y0};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0) {
      t0 = std::max(t0, r);
    } else {
      t1 = std::min(t1, r);
    }
    if (t0 > t1) return false;
  }
  const double ox = *x0, oy = *y0;
  *x0 = ox + t0 * dx;
  *y0 = oy + t0 * dy;
  *x1 = ox + t1 * dx;
  *y1 = oy + t1 * dy;
  return true;
}

Accumulator::Accumulator(int width, int height)
    : width_(width),
      height_(height),
      density_(static_cast<size_t>(width) * height, 0.0f),
      weighted_scalar_(static_cast<size_t>(width) * height, 0.0f) {}

void Accumulator::AddPoint(double x, double y, double weight, double scalar) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  // Bilinear splat around the pixel centres.
  const double fx = x - 0.5, fy = y - 0.5;
  const int ix = static_cast<int>(std::floor(fx));
  const int iy = static_cast<int>(std::floor(fy));
  const double tx = fx - ix, ty = fy - iy;
  const double w[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
  const int px[4] = {ix, ix + 1, ix, ix + 1};
  const int py[4] = {iy, iy, iy + 1, iy + 1};
  for (int k = 0; k < 4; ++k) {
    if (px[k] < 0 || py[k] < 0 || px[k] >= width_ || py[k] >= height_) continue;
    const size_t i = Index(px[k], py[k]);
    density_[i] += static_cast<float>(weight * w[k]);
    weighted_scalar_[i] += static_cast<float>(weight * w[k] * scalar);
  }
}

void Accumulator::AddLine(double x0, double y0, double x1, double y1, double weight,
                          double scalar) {
  if (!ClipSegment(-1, -1, width_ + 1, height_ + 1, &x0, &y0, &x1, &y1)) return;
  const double length = std::hypot(x1 - x0, y1 - y0);
  const int samples = std::max(1, static_cast<int>(std::ceil(length * 2)));
  const double per_sample = weight * std::max(length, 0.5) / samples;
  for (int s = 0; s < samples; ++s) {
    const double t = (s + 0.5) / samples;
    AddPoint(x0 + t * (x1 - x0), y0 + t * (y1 - y0), per_sample, scalar);
  }
}

double Accumulator::ScalarMean(int x, int y) const {
  const size_t i = Index(x, y);
  return density_[i] > 0 ? weighted_scalar_[i] / density_[i] : 0.0;
}

double Accumulator::DensityQuantile(double q) const {
  std::vector<float> nonzero;
  for (float d : density_) {
    if (d > 0) nonzero.push_back(d);
  }
  return Quantile(std::move(nonzero), q);
}

double Accumulator::ScalarQuantile(double q) const {
  std::vector<float> means;
  for (size_t i = 0; i < density_.size(); ++i) {
    if (density_[i] > 0) means.push_back(weighted_scalar_[i] / density_[i]);
  }
  return Quantile(std::move(means), q);
}

Image ToneMapTrails(const Accumulator& accumulator, Rgb background, bool color_by_density) {
  Image image(accumulator.width(), accumulator.height(), 3);
  image.Fill(background);
  const double d_max = accumulator.DensityQuantile(0.995);
  if (!(d_max > 0)) return image;
  const double k = d_max / 64;
  const double norm = std::log1p(d_max / k);
  const double s_lo = accumulator.ScalarQuantile(0.02);
  const double s_hi = accumulator.ScalarQuantile(0.98);
  const double s_span = s_hi > s_lo ? s_hi - s_lo : 1.0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const double d = accumulator.Density(x, y);
      if (d <= 0) continue;
      const double brightness = std::min(1.0, std::log1p(d / k) / norm);
      const double s = std::clamp((accumulator.ScalarMean(x, y) - s_lo) / s_span, 0.0, 1.0);
      const Rgb hue = Viridis(0.15 + 0.85 * (color_by_density ? brightness : s));
      image.Set(x, y, Mix(background, hue, brightness));
    }
  }
  return image;
}

}  // namespace eddy::render
