// Colour maps for scalars and vectors.
//
// Viridis (van der Walt & Smith, matplotlib 2015) is perceptually uniform,
// readable in gray and by people with the common colour-vision
// deficiencies; it is the default for every scalar picture eddy draws. The
// 256-entry table is generated at start-up from a degree-6 least-squares
// polynomial fit of the published map (per channel, in t in [0, 1]); it
// matches the reference table to within about 1/255.

#ifndef EDDY_CLIENT_RENDER_COLORMAP_H_
#define EDDY_CLIENT_RENDER_COLORMAP_H_

#include <array>
#include <string>

#include "client/render/image.h"

namespace eddy::render {

// The 256-entry viridis table, dark purple (t = 0) to yellow (t = 1).
const std::array<Rgb, 256>& ViridisTable();

// Viridis at t (clamped to [0, 1]; NaN maps to 0).
Rgb Viridis(double t);

// Gray ramp: black at 0, white at 1 (clamped).
Rgb GrayRamp(double t);

enum class ColorMap { kGray, kViridis };

// "gray" or "viridis"; false for anything else.
bool ParseColorMap(const std::string& name, ColorMap* map);
Rgb MapColor(ColorMap map, double t);

// HSV to RGB: hue in turns [0, 1) (wraps), saturation and value in [0, 1].
Rgb HsvToRgb(double hue, double saturation, double value);

// Direction/magnitude colouring of a 2D vector: hue = direction (east red,
// north chartreuse, west cyan, south violet), value = |v| / max_magnitude
// (clamped; black at rest). max_magnitude <= 0 gives black.
Rgb DirectionColor(double vx, double vy, double max_magnitude);

}  // namespace eddy::render

#endif  // EDDY_CLIENT_RENDER_COLORMAP_H_
