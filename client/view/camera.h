// Camera: the view of a session's bounds. 3D: an orbit camera (yaw, pitch,
// distance about a target, perspective); 2D: pan and zoom (orthographic).
// Fit() frames the bounds; mouse gestures arrive in pixels.

#ifndef EDDY_CLIENT_VIEW_CAMERA_H_
#define EDDY_CLIENT_VIEW_CAMERA_H_

#include "glm/glm.hpp"

namespace eddy::view {

class Camera {
 public:
  // Frames the box [lo, hi] (dimension 2 or 3) and resets orbit angles.
  void Fit(const glm::vec3& lo, const glm::vec3& hi, int dimension);
  bool fitted() const { return fitted_; }
  int dimension() const { return dimension_; }

  // Left-drag by (dx, dy) pixels in a width x height viewport: orbit in 3D,
  // pan in 2D.
  void Drag(double dx, double dy, int width, int height);
  // Moves the target with the picture (the point under the cursor follows it).
  void Pan(double dx, double dy, int width, int height);
  // Wheel: `clicks` > 0 zooms in by 1.15 per click.
  void Zoom(double clicks);

  // World to clip space for a viewport of `aspect` = width / height (a
  // portrait viewport moves the 3D eye back so the width still fits).
  glm::mat4 ViewProjection(double aspect) const;
  // World to eye space (for depth cueing); eye looks down -z.
  glm::mat4 View(double aspect) const;
  // Eye-space depth range covering the fitted bounds at the current view.
  glm::vec2 DepthRange(double aspect) const;

 private:
  // World units per pixel at the target for a width x height viewport.
  double UnitsPerPixel(int width, int height) const;
  // 3D: eye to target; farther back in portrait viewports so the width fits.
  double EyeDistance(double aspect) const;
  // 2D: the visible half height for `aspect`, the fitted box at zoom 1.
  double HalfHeight2d(double aspect) const;

  bool fitted_ = false;
  int dimension_ = 3;
  glm::vec3 target_{0};
  double radius_ = 1;       // half the bounds diagonal
  double yaw_ = 0.6;        // radians about +z
  double pitch_ = 0.45;     // radians above the xy plane
  double distance_ = 4;     // 3D: eye to target
  double half_height_ = 1;  // 2D: world units from the centre to the top edge
  double half_width_ = 1;   // 2D: fitted half width (for aspect fitting)
  double zoom_ = 1;         // 2D: visible size / fitted size
  double fov_y_ = 0.7;      // radians
};

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_CAMERA_H_
