// The two ways eddy-view runs, over the same scene code:
//   RunWindowed  — an SDL2 window with a GL 3.3 core context, keys and mouse;
//   RunOffscreen — an EGL surfaceless context, N frames to DIR/frame_NNNN.png.
// Both draw through ViewerScene and SceneRenderer into the renderer's own
// framebuffer, so the window, its screenshots and offscreen frames match.

#ifndef EDDY_CLIENT_VIEW_VIEWER_H_
#define EDDY_CLIENT_VIEW_VIEWER_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "client/view/camera.h"
#include "client/view/frame.h"
#include "client/view/options.h"
#include "client/view/scene_renderer.h"
#include "client/view/session_link.h"
#include "client/view/trails.h"

namespace eddy::view {

// What is drawn: the latest snapshot, its trails, the camera, the outlines
// of the session's bounds and obstacles, and the overlay.
// REQUIRES: used on the render thread (the one with the GL context).
class ViewerScene {
 public:
  ViewerScene(const ViewOptions& options, SessionLink* link, SceneRenderer* renderer);

  // Takes the link's latest snapshot if it is new and uploads its points
  // (and trails); rebuilds the outlines once the session config is known.
  // Returns true if anything changed.
  bool Update();
  // Draws into the renderer's framebuffer at its current size.
  void Draw();

  Camera& camera() { return camera_; }
  void ResetCamera();
  void ToggleTrails();
  bool trails() const { return show_trails_; }

  // Writes the last Draw() to DIR/screenshot_NNNN.png (the first free
  // number) and returns the path.
  absl::StatusOr<std::string> SaveScreenshot(const std::string& dir);

 private:
  void UploadTrails();

  const ViewOptions& options_;
  SessionLink* link_;
  SceneRenderer* renderer_;
  Camera camera_;
  TrailHistory history_;
  std::shared_ptr<const Frame> frame_;
  bool show_trails_;
  double speed_scale_ = 0;  // smoothed 98th-percentile speed
  bool outlines_have_session_ = false;
  int screenshot_counter_ = 0;
};

// Returns the process exit code: 0 on success, 1 if the session was not
// found or no snapshot arrived (offscreen), 2 if no GL context could be
// made. Errors go to stderr.
int RunOffscreen(const ViewOptions& options);
int RunWindowed(const ViewOptions& options);

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_VIEWER_H_
