#include "client/view/camera.h"

#include <algorithm>
#include <cmath>

#include "glm/gtc/matrix_transform.hpp"

namespace eddy::view {

void Camera::Fit(const glm::vec3& lo, const glm::vec3& hi, int dimension) {
  fitted_ = true;
  dimension_ = dimension;
  target_ = 0.5f * (lo + hi);
  glm::vec3 extent = hi - lo;
  if (dimension == 2) {
    target_.z = 0;
    extent.z = 0;
  }
  radius_ = std::max(1e-6, 0.5 * static_cast<double>(glm::length(extent)));
  yaw_ = 0.6;
  pitch_ = 0.45;
  // The bounding sphere fills the height with a small margin.
  distance_ = radius_ / std::sin(fov_y_ / 2) * 1.02;
  half_height_ = std::max(1e-6, 0.5 * extent.y * 1.05);
  half_width_ = std::max(1e-6, 0.5 * extent.x * 1.05);
  zoom_ = 1;
}

double Camera::HalfHeight2d(double aspect) const {
  return std::max(half_height_, half_width_ / std::max(1e-9, aspect)) * zoom_;
}

double Camera::UnitsPerPixel(int width, int height) const {
  const double h = std::max(1, height);
  const double aspect = std::max(1, width) / h;
  if (dimension_ == 2) return 2 * HalfHeight2d(aspect) / h;
  return 2 * EyeDistance(aspect) * std::tan(fov_y_ / 2) / h;
}

double Camera::EyeDistance(double aspect) const {
  return distance_ * std::max(1.0, 1.0 / std::max(aspect, 1e-6));
}

void Camera::Drag(double dx, double dy, int width, int height) {
  if (dimension_ == 2) {
    Pan(dx, dy, width, height);
    return;
  }
  yaw_ -= dx * 0.008;
  pitch_ = std::clamp(pitch_ + dy * 0.008, -1.55, 1.55);
}

void Camera::Pan(double dx, double dy, int width, int height) {
  const double u = UnitsPerPixel(width, height);
  if (dimension_ == 2) {
    target_.x -= static_cast<float>(dx * u);
    target_.y += static_cast<float>(dy * u);
    return;
  }
  const glm::mat4 view = View(static_cast<double>(std::max(1, width)) / std::max(1, height));
  const glm::vec3 right(view[0][0], view[1][0], view[2][0]);
  const glm::vec3 up(view[0][1], view[1][1], view[2][1]);
  target_ += static_cast<float>(-dx * u) * right + static_cast<float>(dy * u) * up;
}

void Camera::Zoom(double clicks) {
  const double factor = std::pow(1.15, -clicks);
  distance_ = std::clamp(distance_ * factor, radius_ * 0.02, radius_ * 50);
  zoom_ = std::clamp(zoom_ * factor, 1e-3, 50.0);
}

glm::mat4 Camera::View(double aspect) const {
  if (dimension_ == 2) {
    return glm::translate(glm::mat4(1), -target_);
  }
  const glm::vec3 dir(std::cos(pitch_) * std::cos(yaw_), std::cos(pitch_) * std::sin(yaw_),
                      std::sin(pitch_));
  const glm::vec3 eye = target_ + static_cast<float>(EyeDistance(aspect)) * dir;
  return glm::lookAt(eye, target_, glm::vec3(0, 0, 1));
}

glm::mat4 Camera::ViewProjection(double aspect) const {
  if (dimension_ == 2) {
    const double hh = HalfHeight2d(aspect);
    const double hw = hh * aspect;
    const float w = static_cast<float>(hw), h = static_cast<float>(hh);
    return glm::ortho(-w, w, -h, h, -1.0f, 1.0f) * View(aspect);
  }
  const double d = EyeDistance(aspect);
  const double near_plane = std::max(d - radius_ * 3, d * 0.01);
  const double far_plane = d + radius_ * 3;
  return glm::perspective(static_cast<float>(fov_y_), static_cast<float>(aspect),
                          static_cast<float>(near_plane), static_cast<float>(far_plane)) *
         View(aspect);
}

glm::vec2 Camera::DepthRange(double aspect) const {
  if (dimension_ == 2) return glm::vec2(0, 1);
  const double d = EyeDistance(aspect);
  return glm::vec2(static_cast<float>(d - radius_), static_cast<float>(d + radius_));
}

}  // namespace eddy::view
