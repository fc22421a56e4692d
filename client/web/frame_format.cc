#include "client/web/frame_format.h"

#include <cstring>

#include "absl/strings/str_cat.h"

namespace eddy::web {
namespace {

// Byte-wise little-endian writes, so the format does not depend on the
// host's byte order.
template <typename Uint>
void PutUint(char* out, Uint v) {
  for (size_t i = 0; i < sizeof(Uint); ++i) out[i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
template <typename Uint>
Uint GetUint(const char* in) {
  Uint v = 0;
  for (size_t i = 0; i < sizeof(Uint); ++i) {
    v |= static_cast<Uint>(static_cast<unsigned char>(in[i])) << (8 * i);
  }
  return v;
}
void PutF32(char* out, float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  PutUint(out, bits);
}
float GetF32(const char* in) {
  const uint32_t bits = GetUint<uint32_t>(in);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}
void PutF64(char* out, double d) {
  uint64_t bits;
  std::memcpy(&bits, &d, 8);
  PutUint(out, bits);
}
double GetF64(const char* in) {
  const uint64_t bits = GetUint<uint64_t>(in);
  double d;
  std::memcpy(&d, &bits, 8);
  return d;
}

}  // namespace

bool FrameHeader::operator==(const FrameHeader& o) const {
  return sequence == o.sequence && step == o.step && time == o.time && skipped == o.skipped &&
         total_particles == o.total_particles && particle_count == o.particle_count &&
         encoding == o.encoding && dimension == o.dimension && has_speed == o.has_speed &&
         bounds_min == o.bounds_min && bounds_max == o.bounds_max && max_speed == o.max_speed &&
         positions_bytes == o.positions_bytes && stride == o.stride && density_cv == o.density_cv;
}

absl::StatusOr<SnapshotFrame> MakeSnapshotFrame(const v1::Snapshot& s) {
  const bool quantized = s.encoding() == v1::ENCODING_QUANTIZED16;
  const size_t n = s.particle_count();
  const size_t width = quantized ? 2 : 4;
  if (s.positions().size() != n * 3 * width) {
    return absl::DataLossError(absl::StrCat("snapshot ", s.sequence(), ": positions hold ",
                                            s.positions().size(), " bytes, want ", n * 3 * width));
  }
  if (!s.speed().empty() && s.speed().size() != n * width) {
    return absl::DataLossError(absl::StrCat("snapshot ", s.sequence(), ": speed holds ",
                                            s.speed().size(), " bytes, want ", n * width));
  }
  SnapshotFrame frame;
  FrameHeader& h = frame.header;
  h.sequence = s.sequence();
  h.step = s.step();
  h.time = s.time();
  h.skipped = s.skipped();
  h.total_particles = s.total_particles();
  h.particle_count = static_cast<uint32_t>(n);
  h.encoding = quantized ? 2 : 1;
  h.dimension = static_cast<uint8_t>(s.dimension());
  h.has_speed = !s.speed().empty();
  h.bounds_min = {static_cast<float>(s.bounds().min().x()),
                  static_cast<float>(s.bounds().min().y()),
                  static_cast<float>(s.bounds().min().z())};
  h.bounds_max = {static_cast<float>(s.bounds().max().x()),
                  static_cast<float>(s.bounds().max().y()),
                  static_cast<float>(s.bounds().max().z())};
  h.max_speed = static_cast<float>(s.max_speed());
  h.positions_bytes = static_cast<uint32_t>(s.positions().size());
  h.stride = s.stride() == 0 ? 1 : s.stride();
  h.density_cv = s.density_cv();

  // Padding to 4 bytes, so the page can view the speeds as a Float32Array
  // or Uint16Array in place.
  const size_t padding = (4 - s.positions().size() % 4) % 4;
  frame.body.reserve(s.positions().size() + padding + s.speed().size());
  frame.body.append(s.positions());
  frame.body.append(padding, '\0');
  frame.body.append(s.speed());
  return frame;
}

std::array<char, kFrameHeaderBytes> EncodeFrameHeader(const FrameHeader& h) {
  std::array<char, kFrameHeaderBytes> out{};
  char* p = out.data();
  std::memcpy(p, "EDWF", 4);
  PutUint<uint16_t>(p + 4, kFrameVersion);
  PutUint<uint16_t>(p + 6, kFrameHeaderBytes);
  PutUint<uint64_t>(p + 8, h.sequence);
  PutUint<uint64_t>(p + 16, static_cast<uint64_t>(h.step));
  PutF64(p + 24, h.time);
  PutUint<uint64_t>(p + 32, h.skipped);
  PutUint<uint64_t>(p + 40, h.total_particles);
  PutUint<uint32_t>(p + 48, h.particle_count);
  p[52] = static_cast<char>(h.encoding);
  p[53] = static_cast<char>(h.dimension);
  p[54] = static_cast<char>(h.has_speed ? 1 : 0);
  for (int i = 0; i < 3; ++i) {
    PutF32(p + 56 + 4 * i, h.bounds_min[i]);
    PutF32(p + 68 + 4 * i, h.bounds_max[i]);
  }
  PutF32(p + 80, h.max_speed);
  PutUint<uint32_t>(p + 84, h.positions_bytes);
  PutUint<uint64_t>(p + 88, h.stride);
  PutF64(p + 96, h.density_cv);
  return out;
}

absl::StatusOr<FrameHeader> DecodeFrameHeader(absl::string_view bytes) {
  if (bytes.size() < kFrameHeaderBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame of ", bytes.size(), " bytes is shorter than its header (",
                     kFrameHeaderBytes, ")"));
  }
  const char* p = bytes.data();
  if (std::memcmp(p, "EDWF", 4) != 0) return absl::InvalidArgumentError("frame magic is not EDWF");
  if (GetUint<uint16_t>(p + 4) != kFrameVersion) {
    return absl::InvalidArgumentError(absl::StrCat("frame version ", GetUint<uint16_t>(p + 4)));
  }
  FrameHeader h;
  h.sequence = GetUint<uint64_t>(p + 8);
  h.step = static_cast<int64_t>(GetUint<uint64_t>(p + 16));
  h.time = GetF64(p + 24);
  h.skipped = GetUint<uint64_t>(p + 32);
  h.total_particles = GetUint<uint64_t>(p + 40);
  h.particle_count = GetUint<uint32_t>(p + 48);
  h.encoding = static_cast<uint8_t>(p[52]);
  h.dimension = static_cast<uint8_t>(p[53]);
  h.has_speed = (p[54] & 1) != 0;
  for (int i = 0; i < 3; ++i) {
    h.bounds_min[i] = GetF32(p + 56 + 4 * i);
    h.bounds_max[i] = GetF32(p + 68 + 4 * i);
  }
  h.max_speed = GetF32(p + 80);
  h.positions_bytes = GetUint<uint32_t>(p + 84);
  h.stride = GetUint<uint64_t>(p + 88);
  h.density_cv = GetF64(p + 96);
  return h;
}

}  // namespace eddy::web
