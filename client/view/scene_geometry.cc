#include "client/view/scene_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/render/colormap.h"
#include "glm/glm.hpp"

namespace eddy::view {
namespace {

constexpr render::Rgb kBoundsColor{70, 74, 96};
constexpr render::Rgb kObstacleColor{225, 228, 235};
constexpr render::Rgb kTextColor{232, 232, 236};
constexpr render::Rgb kDimTextColor{160, 164, 178};
constexpr render::Rgb kWarnColor{255, 150, 70};
constexpr render::Rgb kErrorColor{255, 90, 90};

SceneVertex Vertex(const glm::vec3& p, render::Rgb c, uint8_t alpha) {
  return SceneVertex{p.x, p.y, p.z, c.r, c.g, c.b, alpha};
}

void AddSegment(const glm::vec3& a, const glm::vec3& b, render::Rgb c, uint8_t alpha,
                std::vector<SceneVertex>* out) {
  out->push_back(Vertex(a, c, alpha));
  out->push_back(Vertex(b, c, alpha));
}

// A circle of `radius` about `center` in the plane spanned by u and v.
void AddCircle(const glm::vec3& center, float radius, const glm::vec3& u, const glm::vec3& v,
               render::Rgb c, uint8_t alpha, std::vector<SceneVertex>* out) {
  constexpr int kSegments = 72;
  for (int i = 0; i < kSegments; ++i) {
    const float a0 = 2 * static_cast<float>(M_PI) * i / kSegments;
    const float a1 = 2 * static_cast<float>(M_PI) * (i + 1) / kSegments;
    AddSegment(center + radius * (std::cos(a0) * u + std::sin(a0) * v),
               center + radius * (std::cos(a1) * u + std::sin(a1) * v), c, alpha, out);
  }
}

void AddBox(const glm::vec3& lo, const glm::vec3& hi, bool flat, render::Rgb c, uint8_t alpha,
            std::vector<SceneVertex>* out) {
  auto corner = [&](int i) {
    return glm::vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
  };
  for (int i = 0; i < 8; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int j = i | (1 << axis);
      if (j == i) continue;
      if (flat && (axis == 2 || (i & 4))) continue;  // 2D: the z = lo rectangle only
      AddSegment(corner(i), corner(j), c, alpha, out);
    }
  }
}

// The points where the plane n·x = d cuts the edges of [lo, hi], ordered
// around their centroid (the polygon of the plane inside the box).
std::vector<glm::vec3> PlaneInBox(const glm::vec3& n, float d, const glm::vec3& lo,
                                  const glm::vec3& hi, bool flat) {
  std::vector<glm::vec3> points;
  auto corner = [&](int i) {
    return glm::vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, flat ? 0.0f : (i & 4 ? hi.z : lo.z));
  };
  const int corners = flat ? 4 : 8;
  for (int i = 0; i < corners; ++i) {
    for (int axis = 0; axis < (flat ? 2 : 3); ++axis) {
      const int j = i | (1 << axis);
      if (j == i) continue;
      const glm::vec3 a = corner(i), b = corner(j);
      const float da = glm::dot(n, a) - d, db = glm::dot(n, b) - d;
      if ((da < 0) == (db < 0) || da == db) continue;
      points.push_back(a + (da / (da - db)) * (b - a));
    }
  }
  if (points.size() < 2) return {};
  glm::vec3 centroid(0);
  for (const glm::vec3& p : points) centroid += p;
  centroid /= static_cast<float>(points.size());
  const glm::vec3 helper = std::fabs(n.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
  const glm::vec3 u = glm::normalize(glm::cross(n, helper));
  const glm::vec3 v = glm::cross(n, u);
  std::sort(points.begin(), points.end(), [&](const glm::vec3& a, const glm::vec3& b) {
    return std::atan2(glm::dot(a - centroid, v), glm::dot(a - centroid, u)) <
           std::atan2(glm::dot(b - centroid, v), glm::dot(b - centroid, u));
  });
  return points;
}

glm::vec3 ToVec(const v1::Vec3& v) {
  return glm::vec3(static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
}

std::string Count(uint64_t n) {
  if (n >= 10000000) return absl::StrFormat("%.1fM", n / 1e6);
  if (n >= 100000) return absl::StrFormat("%.0fk", n / 1e3);
  return absl::StrCat(n);
}

}  // namespace

double SpeedPercentile(const Frame& frame) {
  if (frame.speed.empty()) return 0;
  const size_t step = std::max<size_t>(1, frame.speed.size() / 4096);
  std::vector<float> sample;
  sample.reserve(frame.speed.size() / step + 1);
  for (size_t i = 0; i < frame.speed.size(); i += step) sample.push_back(frame.speed[i]);
  const size_t k = sample.size() * 98 / 100;
  std::nth_element(sample.begin(), sample.begin() + k, sample.end());
  return sample[k];
}

render::Rgb SpeedColor(float speed, double speed_scale) {
  const double t = speed_scale > 0 ? speed / speed_scale : 0.5;
  return render::Viridis(0.12 + 0.88 * std::clamp(t, 0.0, 1.0));
}

std::vector<SceneVertex> PointVertices(const Frame& frame, double speed_scale) {
  std::vector<SceneVertex> out(frame.count());
  for (size_t i = 0; i < out.size(); ++i) {
    const render::Rgb c = SpeedColor(frame.speed.empty() ? 0 : frame.speed[i], speed_scale);
    out[i] = SceneVertex{frame.positions[i * 3],
                         frame.positions[i * 3 + 1],
                         frame.positions[i * 3 + 2],
                         c.r,
                         c.g,
                         c.b,
                         255};
  }
  return out;
}

std::vector<SceneVertex> TrailVertices(const TrailHistory& history, const Frame& frame,
                                       double speed_scale) {
  std::vector<SceneVertex> out;
  const int filled = history.filled();
  if (filled < 2 || history.particles() != frame.count()) return out;
  out.reserve(history.particles() * (filled - 1) * 2);
  for (size_t i = 0; i < history.particles(); ++i) {
    for (int age = 0; age + 1 < filled; ++age) {
      const float* newer = history.Position(i, age);
      const float* older = history.Position(i, age + 1);
      if (!IsContinuous(older, newer, frame)) break;  // older segments belong to a previous life
      const render::Rgb c = SpeedColor(history.Speed(i, age), speed_scale);
      const float fade_new = 1.0f - static_cast<float>(age) / filled;
      const float fade_old = 1.0f - static_cast<float>(age + 1) / filled;
      out.push_back(SceneVertex{newer[0], newer[1], newer[2], c.r, c.g, c.b,
                                static_cast<uint8_t>(200 * fade_new)});
      out.push_back(SceneVertex{older[0], older[1], older[2], c.r, c.g, c.b,
                                static_cast<uint8_t>(200 * fade_old)});
    }
  }
  return out;
}

std::vector<SceneVertex> OutlineVertices(const v1::SessionConfig* config, const Frame& frame) {
  std::vector<SceneVertex> out;
  const bool flat = frame.dimension == 2;
  glm::vec3 lo(frame.bounds_min[0], frame.bounds_min[1], frame.bounds_min[2]);
  glm::vec3 hi(frame.bounds_max[0], frame.bounds_max[1], frame.bounds_max[2]);
  if (flat) lo.z = hi.z = 0;
  AddBox(lo, hi, flat, kBoundsColor, 200, &out);
  if (config == nullptr) return out;

  for (const v1::FieldTerm& term : config->field().terms()) {
    if (term.kind() != v1::FIELD_KIND_CURL_NOISE && term.kind() != v1::FIELD_KIND_NOISE_VECTOR) {
      continue;
    }
    for (const v1::Shape& shape : term.curl().obstacles().shapes()) {
      glm::vec3 center = ToVec(shape.center());
      if (flat) center.z = 0;
      switch (shape.kind()) {
        case v1::SHAPE_KIND_SPHERE: {
          const float r = static_cast<float>(shape.radius());
          const glm::vec3 x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
          AddCircle(center, r, x, y, kObstacleColor, 230, &out);
          if (flat) break;
          // A wire globe: meridians every 45 degrees and two more parallels.
          for (int m = 0; m < 4; ++m) {
            const float a = static_cast<float>(M_PI) * m / 4;
            AddCircle(center, r, std::cos(a) * x + std::sin(a) * y, z, kObstacleColor, 200, &out);
          }
          for (float lat : {-0.7854f, 0.7854f}) {
            AddCircle(center + r * std::sin(lat) * z, r * std::cos(lat), x, y, kObstacleColor, 200,
                      &out);
          }
          break;
        }
        case v1::SHAPE_KIND_BOX: {
          glm::vec3 h = ToVec(shape.half_extents());
          if (flat) h.z = 0;
          AddBox(center - h, center + h, flat, kObstacleColor, 230, &out);
          break;
        }
        case v1::SHAPE_KIND_PLANE: {
          glm::vec3 n = ToVec(shape.normal());
          if (flat) n.z = 0;
          if (glm::length(n) == 0) break;
          n = glm::normalize(n);  // the offset is for the normalised normal
          const std::vector<glm::vec3> poly =
              PlaneInBox(n, static_cast<float>(shape.offset()), lo, hi, flat);
          // A segment in 2D, a closed polygon in 3D.
          const size_t edges = poly.size() == 2 ? 1 : poly.size();
          for (size_t i = 0; i < edges; ++i) {
            AddSegment(poly[i], poly[(i + 1) % poly.size()], kObstacleColor, 230, &out);
          }
          break;
        }
        default:
          break;
      }
    }
  }
  return out;
}

std::vector<OverlayLine> OverlayText(const std::string& session_id, const Frame* frame,
                                     const LinkStatus& status, bool trails, absl::Time now) {
  std::vector<OverlayLine> lines;
  if (frame != nullptr) {
    lines.push_back(
        {absl::StrFormat("session %s   step %d   t = %.3f s   density CV %.4f", session_id,
                         frame->step, frame->time, frame->density_cv),
         kTextColor});
    lines.push_back({absl::StrFormat("%.0f frames/s received   %d dropped   %s / %s particles%s",
                                     status.received_fps, status.dropped, Count(frame->count()),
                                     Count(frame->total_particles), trails ? "   trails" : ""),
                     kDimTextColor});
  } else {
    lines.push_back({absl::StrCat("session ", session_id), kTextColor});
  }

  const double retry = std::max(0.0, absl::ToDoubleSeconds(status.retry_at - now));
  switch (status.state) {
    case LinkState::kConnecting:
      lines.push_back({"connecting...", kWarnColor});
      break;
    case LinkState::kStreaming:
      if (status.session.has_value()) {
        const v1::Session& s = *status.session;
        std::string state;
        switch (s.run_state()) {
          case v1::RUN_STATE_PAUSED:
            state = "paused";
            break;
          case v1::RUN_STATE_AS_FAST_AS_POSSIBLE:
            state =
                absl::StrFormat("running as fast as possible (%.0f steps/s)", s.measured_rate());
            break;
          default:
            state = absl::StrFormat("running at %.3g steps/s", s.target_rate());
            break;
        }
        lines.push_back(
            {state, s.run_state() == v1::RUN_STATE_PAUSED ? kWarnColor : kDimTextColor});
      }
      break;
    case LinkState::kDisconnected:
      lines.push_back({absl::StrFormat("disconnected - reconnecting in %.1fs", retry), kWarnColor});
      lines.push_back({status.error, kWarnColor});
      break;
    case LinkState::kNotFound:
      lines.push_back({absl::StrFormat("session %s not found (deleted?) - retrying in %.1fs",
                                       session_id, retry),
                       kErrorColor});
      break;
  }
  if (!status.notice.empty() && now - status.notice_time < absl::Seconds(3)) {
    lines.push_back({status.notice, kTextColor});
  }
  return lines;
}

}  // namespace eddy::view
