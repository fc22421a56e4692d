#include "client/files/ply.h"

#include <cstring>

#include "absl/strings/str_cat.h"
#include "client/files/little_endian.h"

namespace eddy::files {

std::string PlyPointCloud(const std::vector<float>& positions, const std::vector<float>& velocities,
                          const std::vector<float>& speed, const std::string& comment) {
  const size_t n = positions.size() / 3;
  const bool has_velocities = !velocities.empty(), has_speed = !speed.empty();
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  if (!comment.empty()) absl::StrAppend(&header, "comment ", comment, "\n");
  absl::StrAppend(&header, "element vertex ", n, "\n");
  for (const char* p : {"x", "y", "z"}) absl::StrAppend(&header, "property float ", p, "\n");
  if (has_velocities) {
    for (const char* p : {"vx", "vy", "vz"}) absl::StrAppend(&header, "property float ", p, "\n");
  }
  if (has_speed) header += "property float speed\n";
  header += "end_header\n";

  // Vertex i: its properties in header order, interleaved.
  const size_t floats = 3 + (has_velocities ? 3 : 0) + (has_speed ? 1 : 0);
  std::vector<float> body(n * floats);
  for (size_t i = 0; i < n; ++i) {
    float* v = &body[i * floats];
    std::memcpy(v, &positions[3 * i], 3 * sizeof(float));
    if (has_velocities) std::memcpy(v + 3, &velocities[3 * i], 3 * sizeof(float));
    if (has_speed) v[floats - 1] = speed[i];
  }
  return header + std::string(reinterpret_cast<const char*>(body.data()), body.size() * 4);
}

}  // namespace eddy::files
