// Snapshots: the immutable state a session publishes, and its wire encoding.
//
// A Frame is copied from the simulation once per publication. Its wire
// bodies — serialized eddy.v1.Snapshot messages without the per-viewer
// `skipped` field — are encoded once per distinct viewer option set
// (stride, encoding, velocities, speed, chunk size) and shared by every
// viewer through ref-counted grpc::Slices. A viewer's message is the
// concatenation [header with `skipped`][shared body]: protobuf parses
// concatenated messages as one merged message, so the large payload is
// never copied per viewer. A snapshot over the viewer's message size cap
// has several bodies, its chunks, sent one after another.

#ifndef EDDY_SERVER_SERVICE_SNAPSHOT_H_
#define EDDY_SERVER_SERVICE_SNAPSHOT_H_

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/slice.h"

namespace eddy::service {

// What one viewer asked for (from WatchSessionRequest, validated).
struct ViewerOptions {
  double max_rate_hz = 30;    // (0, 1000]
  int64_t stride = 1;         // [1, 1e9]
  int64_t max_particles = 0;  // 0 = no cap
  v1::Encoding encoding = v1::ENCODING_FLOAT32;
  bool velocities = false;
  bool speed = false;
  // The cap on every message's encoded size: the request's, at most the
  // server's send limit.
  int64_t max_message_bytes = 64 << 20;
  bool gzip = false;
};

// The smallest cap a viewer may ask for (WatchSessionRequest.max_message_bytes).
inline constexpr int64_t kMinMessageBytes = 64 << 10;

// Validates `request`'s options; `server_max_message_bytes` is eddyd's send
// limit (the default cap, and the most a viewer gets).
absl::StatusOr<ViewerOptions> ViewerOptionsFromProto(const v1::WatchSessionRequest& request,
                                                     int64_t server_max_message_bytes);

// The encoding-relevant part of ViewerOptions for a session of `total`
// particles: the effective stride (grown to honour max_particles) and the
// particles per chunk (0 = the whole snapshot fits in one message).
struct EncodingKey {
  int64_t stride = 1;
  int encoding = v1::ENCODING_FLOAT32;
  bool velocities = false;
  bool speed = false;
  int64_t chunk_particles = 0;

  static EncodingKey For(const ViewerOptions& options, uint64_t total);
  bool operator<(const EncodingKey& o) const {
    return std::tie(stride, encoding, velocities, speed, chunk_particles) <
           std::tie(o.stride, o.encoding, o.velocities, o.speed, o.chunk_particles);
  }
};

// A bound on everything of a viewer's message except the particle arrays'
// bytes: the header with `skipped`, the scalar fields, a session id of up
// to 256 bytes and the byte fields' tags and lengths.
inline constexpr int64_t kMessageOverheadBytes = 1024;

// A float array in a pooled, ref-counted buffer. A body that carries the
// array's bytes unchanged (float32, every particle) references them rather
// than copying them; the buffer goes back to the pool when the frame and
// the last such body are gone. Contents are unspecified after resize (a
// recycled buffer is not cleared: every float is written by its filler).
class FloatArray {
 public:
  size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  float* data() { return reinterpret_cast<float*>(const_cast<uint8_t*>(buffer_.begin())); }
  const float* data() const { return reinterpret_cast<const float*>(buffer_.begin()); }
  float& operator[](size_t i) { return data()[i]; }
  float operator[](size_t i) const { return data()[i]; }

  void resize(size_t n);
  void assign(size_t n, float value);
  void clear();
  // floats [first, first + count) as a slice sharing the buffer.
  grpc::Slice Share(size_t first, size_t count) const;

 private:
  grpc::Slice buffer_;  // from the body pool: 16-byte aligned, never inlined
  size_t size_ = 0;
};

// One message's shared part: the serialization of a Snapshot without
// `skipped`, as the slices that make it up (pieces written by EncodeBody
// and, for arrays sent unchanged, references to the frame's arrays).
struct Body {
  std::vector<grpc::Slice> slices;

  size_t size() const;
  // Its bytes, contiguous (tests and benchmarks).
  std::string Flatten() const;
};

// One published state. Immutable once published (shared by viewers).
struct Frame {
  std::string session_id;
  uint64_t sequence = 0;  // 1, 2, ... per session
  int64_t step = 0;
  double time = 0;
  int dimension = 3;
  uint64_t total_particles = 0;
  std::array<double, 3> bounds_min = {0, 0, 0};
  std::array<double, 3> bounds_max = {0, 0, 0};
  double density_cv = 0;  // Simulation::DensityCv at `step`
  // Raw state, used while encoding and emptied before publication (bodies
  // that share them keep their buffers alive).
  FloatArray positions;   // xyz per particle (all particles)
  FloatArray velocities;  // xyz per particle, when some viewer asked
  // Filled by EncodeBody before publication: the chunks of each encoding.
  std::map<EncodingKey, std::vector<Body>> bodies;
};

// Encodes `frame` for `key` (REQUIRES: velocities present if the key needs
// them) and stores its chunks (one, unless key.chunk_particles > 0) in
// frame->bodies. Called before the frame is shared.
void EncodeBody(const EncodingKey& key, Frame* frame);

// Chunk `chunk` of the message for one viewer: header (sequence gap) + the
// shared body. REQUIRES: frame.bodies[key] has more than `chunk` chunks.
grpc::ByteBuffer ViewerMessage(const Frame& frame, const EncodingKey& key, size_t chunk,
                               uint64_t skipped);

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SNAPSHOT_H_
