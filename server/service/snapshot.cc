#include "server/service/snapshot.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "google/protobuf/io/coded_stream.h"
#include "server/util/status.h"

namespace eddy::service {
namespace {

// uint16 quantisation to [lo, hi] (clamped; NaN to lo): round((v - lo) *
// 65535 / (hi - lo)), the scale computed once. floor(x + 0.5) is lround's
// value for x in [0, 65535]; without the library call (and converting
// through int32, which SSE2 has in vector form) loops of it vectorise.
struct Quantizer {
  Quantizer(double lo, double hi) : offset(lo), scale(hi > lo ? 65535.0 / (hi - lo) : 0.0) {}
  uint16_t operator()(float v) const {
    double x = (static_cast<double>(v) - offset) * scale;
    x = x >= 0 ? x : 0;  // NaN too
    x = x <= 65535.0 ? x : 65535.0;
    return static_cast<uint16_t>(static_cast<int32_t>(x + 0.5));
  }
  double offset, scale;
};

// Little-endian uint16 quantisation of v, at out (the host is
// little-endian, so memcpy writes the bytes in wire order).
inline uint8_t* PutQuantized(float v, const Quantizer& q, uint8_t* out) {
  const uint16_t value = q(v);
  std::memcpy(out, &value, 2);
  return out + 2;
}

inline uint8_t* PutFloat(float v, uint8_t* out) {
  std::memcpy(out, &v, 4);  // the host is little-endian (x86-64, arm64)
  return out + 4;
}

// Writes `count` triples xyz[3 i stride ..] as float32 or quantised to
// [lo[k], hi[k]] per component.
uint8_t* PutTriples(const float* xyz, size_t count, size_t stride, bool quantized,
                    const double lo[3], const double hi[3], uint8_t* out) {
  if (!quantized && stride == 1) {
    std::memcpy(out, xyz, count * 12);
    return out + count * 12;
  }
  const Quantizer q[3] = {{lo[0], hi[0]}, {lo[1], hi[1]}, {lo[2], hi[2]}};
  if (quantized && stride == 1) {  // the common quantised case, one plain loop
    for (size_t i = 0; i < count; ++i) {
      for (int k = 0; k < 3; ++k) PutQuantized(xyz[3 * i + k], q[k], out + 6 * i + 2 * k);
    }
    return out + 6 * count;
  }
  for (size_t i = 0; i < count; ++i) {
    const float* p = &xyz[3 * i * stride];
    for (int k = 0; k < 3; ++k) {
      out = quantized ? PutQuantized(p[k], q[k], out) : PutFloat(p[k], out);
    }
  }
  return out;
}

grpc::Slice SerializeToSlice(const google::protobuf::MessageLite& m) {
  const size_t n = m.ByteSizeLong();
  grpc::Slice slice(n);
  m.SerializeWithCachedSizesToArray(const_cast<uint8_t*>(slice.begin()));
  return slice;
}

// Large bodies come from a small pool of recycled buffers. A body lives
// until the last viewer's write of it completes, so with several viewers
// several bodies are alive at once, and malloc keeps handing their memory
// back to the kernel and faulting it in again (~300 page faults per
// 100k-particle body). Up to kMaxFreeBytes of free buffers are kept.
class BodyPool {
 public:
  // Never destroyed: slices may be released after main returns.
  static BodyPool& Instance() {
    static BodyPool* const pool = new BodyPool();
    return *pool;
  }

  // A buffer of `size` bytes. Small ones are plain gRPC slices unless
  // `aligned` asks for one of our blocks (whose data is aligned for any
  // scalar; a small gRPC slice keeps its bytes inline, unaligned).
  grpc::Slice Take(size_t size, bool aligned = false) {
    if (size < kMinPooled && !aligned) return grpc::Slice(size);
    Block* block = nullptr;
    {
      absl::MutexLock lock(&mu_);
      // The smallest free buffer that fits without wasting more than half.
      auto best = free_.end();
      for (auto it = free_.begin(); it != free_.end(); ++it) {
        if ((*it)->capacity >= size && (*it)->capacity / 2 <= size &&
            (best == free_.end() || (*it)->capacity < (*best)->capacity)) {
          best = it;
        }
      }
      if (best != free_.end()) {
        block = *best;
        free_bytes_ -= block->capacity;
        free_.erase(best);
      }
    }
    if (block == nullptr) {
      const size_t capacity = std::max<size_t>(1, (size + kPage - 1) / kPage * kPage);
      // Not value-initialised: every byte is written by EncodeBody.
      block = new Block{this, capacity, std::unique_ptr<uint8_t[]>(new uint8_t[capacity])};
    }
    return grpc::Slice(block->data.get(), size, &BodyPool::Release, block);
  }

 private:
  static constexpr size_t kMinPooled = 64 << 10;
  static constexpr size_t kPage = 4096;
  static constexpr size_t kMaxFreeBytes = 64 << 20;

  struct Block {
    BodyPool* pool;
    size_t capacity;
    std::unique_ptr<uint8_t[]> data;
  };

  static void Release(void* user_data) {
    Block* block = static_cast<Block*>(user_data);
    BodyPool* pool = block->pool;
    {
      absl::MutexLock lock(&pool->mu_);
      if (block->capacity >= kMinPooled &&
          pool->free_bytes_ + block->capacity <= kMaxFreeBytes) {
        pool->free_bytes_ += block->capacity;
        pool->free_.push_back(block);
        return;
      }
    }
    delete block;
  }

  absl::Mutex mu_;
  std::vector<Block*> free_ ABSL_GUARDED_BY(mu_);
  size_t free_bytes_ ABSL_GUARDED_BY(mu_) = 0;
};

// A length-delimited field (wire type 2, number < 16) written by hand, so
// that the large payloads go straight into the body: tag, length, bytes.
// Proto3 omits an empty bytes field.
size_t BytesFieldSize(size_t payload) {
  using google::protobuf::io::CodedOutputStream;
  return payload == 0 ? 0 : 1 + CodedOutputStream::VarintSize64(payload) + payload;
}

uint8_t* PutBytesFieldHeader(int number, size_t payload, uint8_t* out) {
  using google::protobuf::io::CodedOutputStream;
  *out++ = static_cast<uint8_t>((number << 3) | 2);
  return CodedOutputStream::WriteVarint64ToArray(payload, out);
}

uint8_t* PutMessage(const google::protobuf::MessageLite& m, uint8_t* out) {
  return m.SerializeWithCachedSizesToArray(out);
}

}  // namespace

void FloatArray::resize(size_t n) {
  if (n != size_ || buffer_.size() == 0) {
    buffer_ = n == 0 ? grpc::Slice() : BodyPool::Instance().Take(n * sizeof(float), /*aligned=*/true);
  }
  size_ = n;
}

void FloatArray::assign(size_t n, float value) {
  resize(n);
  std::fill_n(data(), n, value);
}

void FloatArray::clear() {
  buffer_ = grpc::Slice();
  size_ = 0;
}

grpc::Slice FloatArray::Share(size_t first, size_t count) const {
  assert(first + count <= size_);
  return buffer_.sub(first * sizeof(float), (first + count) * sizeof(float));
}

size_t Body::size() const {
  size_t n = 0;
  for (const grpc::Slice& s : slices) n += s.size();
  return n;
}

std::string Body::Flatten() const {
  std::string bytes;
  bytes.reserve(size());
  for (const grpc::Slice& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  return bytes;
}

absl::StatusOr<ViewerOptions> ViewerOptionsFromProto(const v1::WatchSessionRequest& r,
                                                     int64_t server_max_message_bytes) {
  ViewerOptions o;
  if (r.has_max_rate_hz()) {
    o.max_rate_hz = r.max_rate_hz();
    EDDY_RETURN_IF_ERROR(CheckRange("max_rate_hz", o.max_rate_hz, 0, 1000, Interval::kOpenClosed));
  }
  if (r.has_stride()) {
    o.stride = r.stride();
    EDDY_RETURN_IF_ERROR(CheckIntRange("stride", o.stride, 1, 1'000'000'000));
  }
  if (r.has_max_particles()) {
    o.max_particles = r.max_particles();
    EDDY_RETURN_IF_ERROR(CheckIntRange("max_particles", o.max_particles, 1, 1'000'000'000));
  }
  switch (r.encoding()) {
    case v1::ENCODING_UNSPECIFIED:
    case v1::ENCODING_FLOAT32:
      o.encoding = v1::ENCODING_FLOAT32;
      break;
    case v1::ENCODING_QUANTIZED16:
      o.encoding = v1::ENCODING_QUANTIZED16;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("encoding = ", r.encoding(), " is not a known value"));
  }
  o.velocities = r.include_velocities();
  o.speed = r.include_speed();
  o.max_message_bytes = server_max_message_bytes;
  if (r.has_max_message_bytes()) {
    EDDY_RETURN_IF_ERROR(CheckIntRange("max_message_bytes", r.max_message_bytes(),
                                       kMinMessageBytes, std::numeric_limits<int32_t>::max()));
    o.max_message_bytes = std::min(o.max_message_bytes, r.max_message_bytes());
  }
  switch (r.compression()) {
    case v1::COMPRESSION_UNSPECIFIED:
    case v1::COMPRESSION_NONE:
      break;
    case v1::COMPRESSION_GZIP:
      o.gzip = true;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("compression = ", r.compression(), " is not a known value"));
  }
  return o;
}

EncodingKey EncodingKey::For(const ViewerOptions& o, uint64_t total) {
  EncodingKey k;
  k.stride = o.stride;
  if (o.max_particles > 0) {
    const int64_t t = static_cast<int64_t>(total);
    const int64_t need = (t + o.max_particles - 1) / o.max_particles;  // ceil(total / cap)
    k.stride = std::max(k.stride, need);
  }
  k.encoding = o.encoding;
  k.velocities = o.velocities;
  k.speed = o.speed;
  // Bytes per particle over the byte fields; the rest is bounded by
  // kMessageOverheadBytes, so a chunk of `chunk_particles` never exceeds
  // the cap (kMinMessageBytes leaves room for thousands of particles).
  const int64_t value_bytes = k.encoding == v1::ENCODING_QUANTIZED16 ? 2 : 4;
  const int64_t per_particle =
      value_bytes * (3 + (k.velocities ? 3 : 0) + (k.speed ? 1 : 0));
  const int64_t count = total == 0 ? 0 : static_cast<int64_t>((total - 1) / k.stride + 1);
  const int64_t room = o.max_message_bytes - kMessageOverheadBytes;
  if (count * per_particle > room) k.chunk_particles = std::max<int64_t>(1, room / per_particle);
  return k;
}

// Each chunk is the serialization of a Snapshot without `skipped`, byte
// for byte what SerializeToString would give (fields in number order: 1-11,
// positions 12, velocities 13, velocity_scale 14, speed 15, max_speed 16,
// first_particle 17, last_chunk 18, density_cv 19), but written in one pass into one
// buffer: the bytes fields are never built as strings and copied again.
void EncodeBody(const EncodingKey& key, Frame* f) {
  v1::Snapshot head;  // fields 1-11
  head.set_session_id(f->session_id);
  head.set_sequence(f->sequence);
  head.set_step(f->step);
  head.set_time(f->time);
  head.set_dimension(f->dimension);
  head.set_total_particles(f->total_particles);
  head.set_stride(key.stride);
  head.set_encoding(static_cast<v1::Encoding>(key.encoding));
  v1::Box* b = head.mutable_bounds();
  b->mutable_min()->set_x(f->bounds_min[0]);
  b->mutable_min()->set_y(f->bounds_min[1]);
  b->mutable_min()->set_z(f->bounds_min[2]);
  b->mutable_max()->set_x(f->bounds_max[0]);
  b->mutable_max()->set_y(f->bounds_max[1]);
  b->mutable_max()->set_z(f->bounds_max[2]);

  const bool quantized = key.encoding == v1::ENCODING_QUANTIZED16;
  const size_t stride = static_cast<size_t>(key.stride);
  const size_t count = f->total_particles == 0 ? 0 : (f->total_particles - 1) / stride + 1;
  const size_t value_bytes = quantized ? 2 : 4;

  // The scales are the whole snapshot's, so every chunk quantises alike.
  const bool with_velocity_data = key.velocities || key.speed;
  v1::Snapshot velocity_scale, max_speed;  // fields 14 and 16 alone
  if (with_velocity_data) {
    double vmax = 0, smax = 0;
    for (size_t i = 0; i < count; ++i) {
      const float* v = &f->velocities[3 * i * stride];
      double s2 = 0;
      for (int k = 0; k < 3; ++k) {
        if (std::isfinite(v[k])) vmax = std::max(vmax, std::abs(double(v[k])));
        s2 += double(v[k]) * v[k];
      }
      if (std::isfinite(s2)) smax = std::max(smax, std::sqrt(s2));
    }
    velocity_scale.set_velocity_scale(vmax);
    max_speed.set_max_speed(smax);
  }
  const double p_lo[3] = {f->bounds_min[0], f->bounds_min[1], f->bounds_min[2]};
  const double p_hi[3] = {f->bounds_max[0], f->bounds_max[1], f->bounds_max[2]};
  const double vmax = velocity_scale.velocity_scale();
  const double v_lo[3] = {-vmax, -vmax, -vmax};
  const double v_hi[3] = {vmax, vmax, vmax};
  const Quantizer speed_q(0, max_speed.max_speed());

  const size_t per_chunk = key.chunk_particles > 0 ? static_cast<size_t>(key.chunk_particles)
                                                    : std::max<size_t>(count, 1);
  // Float32 arrays of every particle are the frame's bytes unchanged: the
  // body references them, and only the pieces around them are written.
  const bool share = !quantized && stride == 1;
  std::vector<Body>& chunks = f->bodies[key];
  chunks.clear();
  size_t first = 0;
  do {
    const size_t n = std::min(per_chunk, count - first);
    head.set_particle_count(static_cast<uint32_t>(n));
    v1::Snapshot tail;  // fields 17-19
    tail.set_first_particle(first);
    tail.set_last_chunk(first + n == count);
    tail.set_density_cv(f->density_cv);
    const size_t triples_bytes = n * 3 * value_bytes;
    const size_t velocities_bytes = key.velocities ? triples_bytes : 0;
    const size_t speed_bytes = key.speed ? n * value_bytes : 0;
    const size_t size = head.ByteSizeLong() + BytesFieldSize(triples_bytes) +
                        BytesFieldSize(velocities_bytes) + velocity_scale.ByteSizeLong() +
                        BytesFieldSize(speed_bytes) + max_speed.ByteSizeLong() +
                        tail.ByteSizeLong();
    const size_t shared = share ? triples_bytes + velocities_bytes : 0;
    const grpc::Slice owned = BodyPool::Instance().Take(size - shared);
    uint8_t* const begin = const_cast<uint8_t*>(owned.begin());
    uint8_t* out = begin;
    Body body;
    size_t cut = 0;  // owned bytes before `cut` are in body.slices already
    auto put_shared = [&](const FloatArray& array, size_t from, size_t floats) {
      const size_t at = static_cast<size_t>(out - begin);
      if (at > cut) body.slices.push_back(owned.sub(cut, at));
      body.slices.push_back(array.Share(from, floats));
      cut = at;
    };
    out = PutMessage(head, out);
    const size_t at = 3 * first * stride;  // float index of the chunk's first particle
    if (triples_bytes > 0) {
      out = PutBytesFieldHeader(12, triples_bytes, out);
      if (share) {
        put_shared(f->positions, at, 3 * n);
      } else {
        out = PutTriples(f->positions.data() + at, n, stride, quantized, p_lo, p_hi, out);
      }
    }
    if (velocities_bytes > 0) {
      out = PutBytesFieldHeader(13, velocities_bytes, out);
      if (share) {
        put_shared(f->velocities, at, 3 * n);
      } else {
        out = PutTriples(f->velocities.data() + at, n, stride, quantized, v_lo, v_hi, out);
      }
    }
    out = PutMessage(velocity_scale, out);
    if (speed_bytes > 0) {
      out = PutBytesFieldHeader(15, speed_bytes, out);
      for (size_t i = 0; i < n; ++i) {
        const float* v = f->velocities.data() + at + 3 * i * stride;
        const float speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        out = quantized ? PutQuantized(speed, speed_q, out) : PutFloat(speed, out);
      }
    }
    out = PutMessage(max_speed, out);
    out = PutMessage(tail, out);
    const size_t end = static_cast<size_t>(out - begin);
    assert(end == owned.size());
    if (end > cut) body.slices.push_back(owned.sub(cut, end));
    chunks.push_back(std::move(body));
    first += n;
  } while (first < count);
}

grpc::ByteBuffer ViewerMessage(const Frame& frame, const EncodingKey& key, size_t chunk,
                               uint64_t skipped) {
  v1::Snapshot header;
  header.set_skipped(skipped);
  const Body& body = frame.bodies.at(key).at(chunk);
  std::vector<grpc::Slice> slices;
  slices.reserve(1 + body.slices.size());
  slices.push_back(SerializeToSlice(header));
  slices.insert(slices.end(), body.slices.begin(), body.slices.end());
  return grpc::ByteBuffer(slices.data(), slices.size());
}

}  // namespace eddy::service
