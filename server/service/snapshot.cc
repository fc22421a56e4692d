#include "server/service/snapshot.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "server/util/status.h"

namespace eddy::service {
namespace {

// Little-endian uint16 quantisation of v in [lo, hi] (clamped).
void PutQuantized(float v, double lo, double hi, std::string* out) {
  double s = hi > lo ? (v - lo) / (hi - lo) : 0.0;
  if (!(s >= 0)) s = 0;  // NaN too
  if (s > 1) s = 1;
  const uint16_t q = static_cast<uint16_t>(std::lround(s * 65535.0));
  out->push_back(static_cast<char>(q & 0xFF));
  out->push_back(static_cast<char>(q >> 8));
}

void PutFloat(float v, std::string* out) {
  char b[4];
  std::memcpy(b, &v, 4);  // the host is little-endian (x86-64, arm64)
  out->append(b, 4);
}

grpc::Slice SerializeToSlice(const google::protobuf::MessageLite& m) {
  const size_t n = m.ByteSizeLong();
  grpc::Slice slice(n);
  m.SerializeWithCachedSizesToArray(const_cast<uint8_t*>(slice.begin()));
  return slice;
}

}  // namespace

absl::StatusOr<ViewerOptions> ViewerOptionsFromProto(const v1::WatchSessionRequest& r) {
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
    case v1::ENCODING_FLOAT32: o.encoding = v1::ENCODING_FLOAT32; break;
    case v1::ENCODING_QUANTIZED16: o.encoding = v1::ENCODING_QUANTIZED16; break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("encoding = ", r.encoding(), " is not a known value"));
  }
  o.velocities = r.include_velocities();
  o.speed = r.include_speed();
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
  return k;
}

void EncodeBody(const EncodingKey& key, Frame* f) {
  v1::Snapshot s;
  s.set_session_id(f->session_id);
  s.set_sequence(f->sequence);
  s.set_step(f->step);
  s.set_time(f->time);
  s.set_dimension(f->dimension);
  s.set_total_particles(f->total_particles);
  s.set_stride(key.stride);
  s.set_encoding(static_cast<v1::Encoding>(key.encoding));
  v1::Box* b = s.mutable_bounds();
  b->mutable_min()->set_x(f->bounds_min[0]);
  b->mutable_min()->set_y(f->bounds_min[1]);
  b->mutable_min()->set_z(f->bounds_min[2]);
  b->mutable_max()->set_x(f->bounds_max[0]);
  b->mutable_max()->set_y(f->bounds_max[1]);
  b->mutable_max()->set_z(f->bounds_max[2]);

  const bool quantized = key.encoding == v1::ENCODING_QUANTIZED16;
  const size_t stride = static_cast<size_t>(key.stride);
  const size_t count = f->total_particles == 0 ? 0 : (f->total_particles - 1) / stride + 1;
  s.set_particle_count(static_cast<uint32_t>(count));

  std::string* pos = s.mutable_positions();
  pos->reserve(count * 3 * (quantized ? 2 : 4));
  for (size_t i = 0; i < count; ++i) {
    const float* p = &f->positions[3 * i * stride];
    for (int k = 0; k < 3; ++k) {
      if (quantized) {
        PutQuantized(p[k], f->bounds_min[k], f->bounds_max[k], pos);
      } else {
        PutFloat(p[k], pos);
      }
    }
  }
  if (key.velocities || key.speed) {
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
    s.set_velocity_scale(vmax);
    s.set_max_speed(smax);
    if (key.velocities) {
      std::string* vel = s.mutable_velocities();
      for (size_t i = 0; i < count; ++i) {
        const float* v = &f->velocities[3 * i * stride];
        for (int k = 0; k < 3; ++k) {
          quantized ? PutQuantized(v[k], -vmax, vmax, vel) : PutFloat(v[k], vel);
        }
      }
    }
    if (key.speed) {
      std::string* sp = s.mutable_speed();
      for (size_t i = 0; i < count; ++i) {
        const float* v = &f->velocities[3 * i * stride];
        const float speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        quantized ? PutQuantized(speed, 0, smax, sp) : PutFloat(speed, sp);
      }
    }
  }
  f->bodies.emplace(key, SerializeToSlice(s));
}

grpc::ByteBuffer ViewerMessage(const Frame& frame, const EncodingKey& key, uint64_t skipped) {
  v1::Snapshot header;
  header.set_skipped(skipped);
  const grpc::Slice slices[2] = {SerializeToSlice(header), frame.bodies.at(key)};
  return grpc::ByteBuffer(slices, 2);
}

}  // namespace eddy::service
