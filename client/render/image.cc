#include "client/render/image.h"

#include <algorithm>
#include <cmath>

namespace eddy::render {
namespace {

uint8_t ToByte(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

uint8_t Luma(Rgb c) { return ToByte(0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b); }

}  // namespace

bool operator==(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

Rgb Mix(Rgb a, Rgb b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  return {ToByte(a.r + t * (b.r - a.r)), ToByte(a.g + t * (b.g - a.g)),
          ToByte(a.b + t * (b.b - a.b))};
}

Rgb Scale(Rgb c, double factor) {
  factor = std::clamp(factor, 0.0, 1.0);
  return {ToByte(c.r * factor), ToByte(c.g * factor), ToByte(c.b * factor)};
}

Image::Image(int width, int height, int channels, uint8_t fill)
    : width_(width),
      height_(height),
      channels_(channels),
      data_(static_cast<size_t>(width) * height * channels, fill) {}

void Image::Set(int x, int y, Rgb c) {
  if (!Contains(x, y)) return;
  uint8_t* p = &data_[(static_cast<size_t>(y) * width_ + x) * channels_];
  if (channels_ == 1) {
    p[0] = Luma(c);
  } else {
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
}

Rgb Image::Get(int x, int y) const {
  if (!Contains(x, y)) return {};
  const uint8_t* p = &data_[(static_cast<size_t>(y) * width_ + x) * channels_];
  if (channels_ == 1) return {p[0], p[0], p[0]};
  return {p[0], p[1], p[2]};
}

void Image::Blend(int x, int y, Rgb c, double alpha) {
  if (!Contains(x, y) || alpha <= 0) return;
  Set(x, y, Mix(Get(x, y), c, alpha));
}

void Image::Fill(Rgb c) {
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) Set(x, y, c);
  }
}

void Image::Paste(const Image& source, int x, int y) {
  for (int j = 0; j < source.height(); ++j) {
    for (int i = 0; i < source.width(); ++i) Set(x + i, y + j, source.Get(i, j));
  }
}

}  // namespace eddy::render
