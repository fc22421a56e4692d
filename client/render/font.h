// A tiny built-in 5x7 bitmap font for labels on PNG plots and pictures.
// Covers digits, A-Z, space and the punctuation numbers and labels need
// (. , : ; + - = / ( ) [ ] % ' ^ _ < > ? ! * | #); lowercase letters are
// drawn as capitals and anything else as a hollow box. Each glyph cell is
// 6 x 8 units (one column and one row of spacing); `scale` multiplies it.

#ifndef EDDY_CLIENT_RENDER_FONT_H_
#define EDDY_CLIENT_RENDER_FONT_H_

#include <string_view>

#include "client/render/image.h"

namespace eddy::render {

// Width and height in pixels of `text` drawn at `scale` (>= 1).
int TextWidth(std::string_view text, int scale = 1);
int TextHeight(int scale = 1);

// Draws `text` with its top-left corner at (x, y).
void DrawText(Image& image, int x, int y, std::string_view text, Rgb color, int scale = 1);

// Draws `text` rotated 90 degrees counter-clockwise (reading bottom to top),
// with the top-left of its rotated box at (x, y); for vertical axis labels.
void DrawTextVertical(Image& image, int x, int y, std::string_view text, Rgb color, int scale = 1);

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_FONT_H_
