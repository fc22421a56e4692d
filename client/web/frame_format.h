// The binary WebSocket frame eddy-web sends a browser for each snapshot.
//
// One WebSocket binary message = a 104-byte header, then the positions
// exactly as eddy.v1.Snapshot.positions encodes them, zero padding to a
// multiple of 4 bytes, then the speeds as Snapshot.speed encodes them (if
// the header says so). Every number is little-endian.
//
//   offset size  field
//        0    4  magic "EDWF"
//        4    2  version (1)
//        6    2  header size in bytes (104; a reader skips what it does not know)
//        8    8  u64 sequence         Snapshot.sequence
//       16    8  i64 step             Snapshot.step
//       24    8  f64 time             simulated seconds
//       32    8  u64 skipped          snapshots this browser missed before this
//                                     one: eddyd's skips for the gateway's
//                                     stream plus the gateway's own for this
//                                     browser (latest wins)
//       40    8  u64 total_particles  particles in the session
//       48    4  u32 particle_count   particles in this frame (n)
//       52    1  u8  encoding         1 = float32, 2 = quantized16
//       53    1  u8  dimension        2 or 3 (z = 0 in 2D)
//       54    1  u8  flags            bit 0: speeds follow the positions
//       55    1  reserved (0)
//       56   24  f32 bounds min x, y, z, max x, y, z (quantisation range)
//       80    4  f32 max_speed        quantized16 speeds: q / 65535 * max_speed
//       84    4  u32 positions_bytes  n * 12 (float32) or n * 6 (quantized16)
//       88    8  u64 stride           frame particle i = session particle i * stride
//       96    8  f64 density_cv       Snapshot.density_cv (how unevenly the
//                                     particles fill the domain box)
//      104       positions, padding to 4, speeds (n * 4 or n * 2 bytes)
//
// quantized16 positions decode as x = min.x + q / 65535 * (max.x - min.x).
//
// The header is made per browser (its skipped count differs), the body
// once per snapshot and shared by every browser (FrameBody).

#ifndef EDDY_CLIENT_WEB_FRAME_FORMAT_H_
#define EDDY_CLIENT_WEB_FRAME_FORMAT_H_

#include <array>
#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::web {

inline constexpr size_t kFrameHeaderBytes = 104;
inline constexpr uint16_t kFrameVersion = 1;

struct FrameHeader {
  uint64_t sequence = 0;
  int64_t step = 0;
  double time = 0;
  uint64_t skipped = 0;
  uint64_t total_particles = 0;
  uint32_t particle_count = 0;
  uint8_t encoding = 1;  // 1 = float32, 2 = quantized16 (eddy.v1.Encoding values)
  uint8_t dimension = 3;
  bool has_speed = false;
  std::array<float, 3> bounds_min{};
  std::array<float, 3> bounds_max{};
  float max_speed = 0;
  uint32_t positions_bytes = 0;
  uint64_t stride = 1;
  double density_cv = 0;

  bool operator==(const FrameHeader& other) const;
};

// The header and body of `snapshot`, checked: DATA_LOSS when its byte
// fields do not hold particle_count entries of its encoding.
struct SnapshotFrame {
  FrameHeader header;  // skipped = the snapshot's own
  std::string body;    // positions, padding, speeds
};
absl::StatusOr<SnapshotFrame> MakeSnapshotFrame(const v1::Snapshot& snapshot);

std::array<char, kFrameHeaderBytes> EncodeFrameHeader(const FrameHeader& header);

// Parses the first kFrameHeaderBytes of `bytes` (tests and tools; the page
// has its own reader in viewer.js). INVALID_ARGUMENT for a short buffer, a
// wrong magic or an unknown version.
absl::StatusOr<FrameHeader> DecodeFrameHeader(absl::string_view bytes);

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_FRAME_FORMAT_H_
