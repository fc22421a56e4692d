#include "client/view/frame.h"

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace eddy::view {
namespace {

// The wire is little-endian; so are the hosts eddy supports (x86-64, arm64).
float ReadFloat(const char* p) {
  float v;
  std::memcpy(&v, p, 4);
  return v;
}

float ReadQuantized(const char* p, double lo, double hi) {
  uint16_t q;
  std::memcpy(&q, p, 2);
  return static_cast<float>(lo + q / 65535.0 * (hi - lo));
}

}  // namespace

absl::StatusOr<Frame> DecodeSnapshot(const v1::Snapshot& s) {
  Frame f;
  f.session_id = s.session_id();
  f.sequence = s.sequence();
  f.step = s.step();
  f.time = s.time();
  f.skipped = s.skipped();
  f.dimension = s.dimension() == 2 ? 2 : 3;
  f.total_particles = s.total_particles();
  f.stride = s.stride() == 0 ? 1 : s.stride();
  f.density_cv = s.density_cv();
  const v1::Vec3& lo = s.bounds().min();
  const v1::Vec3& hi = s.bounds().max();
  f.bounds_min = {static_cast<float>(lo.x()), static_cast<float>(lo.y()),
                  static_cast<float>(lo.z())};
  f.bounds_max = {static_cast<float>(hi.x()), static_cast<float>(hi.y()),
                  static_cast<float>(hi.z())};

  const bool quantized = s.encoding() == v1::ENCODING_QUANTIZED16;
  const size_t n = s.particle_count();
  const size_t width = quantized ? 2 : 4;
  if (s.positions().size() != n * 3 * width) {
    return absl::DataLossError(absl::StrCat("snapshot ", s.sequence(), ": positions hold ",
                                            s.positions().size(), " bytes, want ", n * 3 * width,
                                            " for ", n, " particles"));
  }
  const double lo3[3] = {lo.x(), lo.y(), lo.z()};
  const double hi3[3] = {hi.x(), hi.y(), hi.z()};
  f.positions.resize(n * 3);
  const char* p = s.positions().data();
  for (size_t i = 0; i < n * 3; ++i) {
    const int axis = static_cast<int>(i % 3);
    f.positions[i] =
        quantized ? ReadQuantized(p + i * 2, lo3[axis], hi3[axis]) : ReadFloat(p + i * 4);
  }
  if (f.dimension == 2) {
    for (size_t i = 0; i < n; ++i) f.positions[i * 3 + 2] = 0;
  }

  if (!s.speed().empty()) {
    if (s.speed().size() != n * width) {
      return absl::DataLossError(absl::StrCat("snapshot ", s.sequence(), ": speed holds ",
                                              s.speed().size(), " bytes, want ", n * width));
    }
    f.speed.resize(n);
    const char* q = s.speed().data();
    for (size_t i = 0; i < n; ++i) {
      f.speed[i] = quantized ? ReadQuantized(q + i * 2, 0, s.max_speed()) : ReadFloat(q + i * 4);
    }
    f.max_speed = n == 0 ? 0 : *std::max_element(f.speed.begin(), f.speed.end());
  }
  return f;
}

}  // namespace eddy::view
