// Image: an 8-bit raster, gray or RGB, row 0 at the top. The common currency
// of eddy's drawing code (PNG writing, colour maps, plots, trails).
//
// Example:
//   eddy::render::Image image(640, 480, 3);
//   image.Fill({12, 12, 16});
//   image.Set(10, 20, {255, 255, 255});

#ifndef EDDY_CLIENT_RENDER_IMAGE_H_
#define EDDY_CLIENT_RENDER_IMAGE_H_

#include <cstdint>
#include <vector>

namespace eddy::render {

// An 8-bit sRGB colour.
struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

bool operator==(Rgb a, Rgb b);

// Linear interpolation a + t (b - a), t clamped to [0, 1], rounded.
Rgb Mix(Rgb a, Rgb b, double t);
// Each channel times `factor` (clamped to [0, 1]).
Rgb Scale(Rgb c, double factor);

class Image {
 public:
  Image() = default;
  // REQUIRES: width, height >= 0; channels is 1 (gray) or 3 (RGB).
  Image(int width, int height, int channels, uint8_t fill = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  // width * height * channels bytes, row-major, interleaved.
  const std::vector<uint8_t>& data() const { return data_; }
  std::vector<uint8_t>& data() { return data_; }

  bool Contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }

  // Pixel access; out-of-range coordinates are ignored by Set/Blend and
  // read as black by Get. Gray images store the Rec. 709 luma of a colour
  // and return it in all three channels.
  void Set(int x, int y, Rgb c);
  Rgb Get(int x, int y) const;
  // Over-composites c with opacity alpha in [0, 1].
  void Blend(int x, int y, Rgb c, double alpha);
  void Fill(Rgb c);
  // Copies `source` with its top-left pixel at (x, y); what falls outside
  // this image is dropped.
  void Paste(const Image& source, int x, int y);

 private:
  int width_ = 0, height_ = 0, channels_ = 1;
  std::vector<uint8_t> data_;
};

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_IMAGE_H_
