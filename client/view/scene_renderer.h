// SceneRenderer: draws a session view with OpenGL 3.3 core into its own
// multisampled framebuffer of the picture's size. The window and the
// offscreen mode both draw through it and read the same pixels back (the
// window blits them to the screen), so a screenshot, an offscreen frame and
// what is on the screen look the same.
//
// REQUIRES: every method runs on the thread whose GL 3.3 core context is
// current (the one Create() ran with).

#ifndef EDDY_CLIENT_VIEW_SCENE_RENDERER_H_
#define EDDY_CLIENT_VIEW_SCENE_RENDERER_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "client/render/image.h"
#include "client/view/camera.h"
#include "client/view/scene_geometry.h"

namespace eddy::view {

class SceneRenderer {
 public:
  // Compiles the shaders and builds the font texture. INTERNAL with the
  // compiler's log if a shader does not build.
  static absl::StatusOr<std::unique_ptr<SceneRenderer>> Create();
  ~SceneRenderer();

  // (Re)allocates the framebuffers for a width x height picture.
  void Resize(int width, int height);
  int width() const { return width_; }
  int height() const { return height_; }

  // Replace the geometry drawn by Draw().
  void SetPoints(const std::vector<SceneVertex>& vertices);
  void SetTrails(const std::vector<SceneVertex>& line_vertices);
  void SetOutlines(const std::vector<SceneVertex>& line_vertices);

  // Draws outlines, trails (if show_trails), points of `point_size` pixels
  // and the overlay into the framebuffer.
  void Draw(const Camera& camera, const std::vector<OverlayLine>& overlay, bool show_trails,
            float point_size);

  // The last Draw() as an RGB image, row 0 at the top.
  render::Image ReadPixels();
  // Copies the last Draw() to the default framebuffer (the window), scaled
  // to drawable_width x drawable_height.
  void PresentToWindow(int drawable_width, int drawable_height);

 private:
  SceneRenderer() = default;
  struct Gl;
  std::unique_ptr<Gl> gl_;
  int width_ = 0, height_ = 0;
};

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_SCENE_RENDERER_H_
