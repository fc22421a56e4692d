// The CPU half of drawing a session: vertices for particles (coloured by
// speed with viridis), fading trails, the bounds box and obstacle outlines
// (spheres, boxes, planes from the session config), and the overlay text.
// Pure functions of their inputs, so they are tested without a GL context;
// SceneRenderer uploads and draws what they build.

#ifndef EDDY_CLIENT_VIEW_SCENE_GEOMETRY_H_
#define EDDY_CLIENT_VIEW_SCENE_GEOMETRY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/time/time.h"
#include "client/render/image.h"
#include "client/view/frame.h"
#include "client/view/session_link.h"
#include "client/view/trails.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::view {

// One vertex of a point or line: world position and straight RGBA colour.
struct SceneVertex {
  float x, y, z;
  uint8_t r, g, b, a;
};
static_assert(sizeof(SceneVertex) == 16, "SceneVertex is uploaded as is");

// The picture's background; tests count pixels that differ from it.
inline constexpr render::Rgb kBackground{10, 11, 18};

// The speed mapped to the top of the colour map: the 98th percentile of
// (a sample of) the frame's speeds; 0 if the frame has none.
double SpeedPercentile(const Frame& frame);

// Viridis of speed / speed_scale, lifted off the dark end so that slow
// particles stay visible on the background.
render::Rgb SpeedColor(float speed, double speed_scale);

// One point per particle of `frame`.
std::vector<SceneVertex> PointVertices(const Frame& frame, double speed_scale);

// Line-list vertices (two per segment) for the trails in `history`: each
// segment coloured by the speed at its newer end and fading with age;
// segments where a particle jumped (periodic wrap, respawn) are left out.
std::vector<SceneVertex> TrailVertices(const TrailHistory& history, const Frame& frame,
                                       double speed_scale);

// Line-list vertices for the bounds box (a rectangle in 2D) and the
// obstacles of every curl-noise term of `config`: spheres as wire globes
// (circles in 2D), boxes as their edges, planes as their polygon inside the
// bounds (a segment in 2D).
std::vector<SceneVertex> OutlineVertices(const v1::SessionConfig* config, const Frame& frame);

// A line of overlay text and its colour.
struct OverlayLine {
  std::string text;
  render::Rgb color;
};

// The overlay: session id, step, simulated time, density CV; frames/s received,
// snapshots dropped, particles shown / total; the run state or the
// connection problem ("disconnected - reconnecting in 1.2s", "session ...
// not found"); the last key action for a few seconds.
std::vector<OverlayLine> OverlayText(const std::string& session_id, const Frame* frame,
                                     const LinkStatus& status, bool trails, absl::Time now);

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_SCENE_GEOMETRY_H_
