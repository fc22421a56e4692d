// Frame: one snapshot decoded for drawing — float positions, speeds and the
// counters the overlay shows. DecodeSnapshot understands both encodings of
// eddy.v1.Snapshot (float32, and quantized16 scaled to the bounds).

#ifndef EDDY_CLIENT_VIEW_FRAME_H_
#define EDDY_CLIENT_VIEW_FRAME_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::view {

struct Frame {
  std::string session_id;
  uint64_t sequence = 0;
  int64_t step = 0;
  double time = 0;       // simulated seconds
  uint64_t skipped = 0;  // snapshots this viewer missed before this one
  int dimension = 3;     // 2 or 3
  uint64_t total_particles = 0;
  uint64_t stride = 1;
  std::array<float, 3> bounds_min{-2, -2, -2};
  std::array<float, 3> bounds_max{2, 2, 2};
  std::vector<float> positions;  // 3 per particle, world units
  std::vector<float> speed;      // 1 per particle (empty if not sent)
  double max_speed = 0;          // largest speed in `speed`
  double density_cv = 0;         // Snapshot.density_cv (how unevenly particles fill the box)

  size_t count() const { return positions.size() / 3; }
};

// Decodes `snapshot`. DATA_LOSS if a byte field does not hold
// particle_count entries of its encoding.
absl::StatusOr<Frame> DecodeSnapshot(const v1::Snapshot& snapshot);

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_FRAME_H_
