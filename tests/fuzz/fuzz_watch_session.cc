// WatchSessionRequest options and a frame of particles -> the server's
// snapshot encoder -> the clients' decoder:
//   - ViewerOptionsFromProto rejects bad options with a clear error;
//   - the hand-written body is byte for byte Snapshot::SerializeToString
//     of what it parses to (snapshot.h's promise);
//   - a viewer's message parses, carries `skipped` and ceil(total/stride)
//     particles, and decodes: float32 to the same bits, quantized16 to
//     within one step of (hi - lo) / 65535 of the value clamped to the
//     bounds (NaN to the lower bound).
// The frame's positions are arbitrary floats (NaN and infinities too: a
// diverging explicit integrator produces them); its bounds are a valid
// domain box, as sessions guarantee.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>

#include "client/cli/recording.h"
#include "eddy/v1/sessions.pb.h"
#include "grpcpp/support/byte_buffer.h"
#include "server/service/snapshot.h"
#include "server/util/rng.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

std::string Bytes(const grpc::Slice& slice) {
  return std::string(reinterpret_cast<const char*>(slice.begin()), slice.size());
}

std::string Bytes(const grpc::ByteBuffer& buffer) {
  std::vector<grpc::Slice> slices;
  FUZZ_CHECK(buffer.Dump(&slices).ok());
  std::string out;
  for (const grpc::Slice& s : slices) out += Bytes(s);
  return out;
}

// An arbitrary float: mostly ordinary values in and around the bounds,
// sometimes any bit pattern.
float AnyFloat(FuzzedDataProvider& fdp, eddy::SplitMix64& rng, double lo, double hi) {
  if (fdp.remaining_bytes() >= 4 && fdp.ConsumeBool()) {
    const uint32_t bits = fdp.ConsumeIntegral<uint32_t>();
    float v;
    std::memcpy(&v, &bits, 4);
    return v;
  }
  const double u = rng.NextDouble() * 1.2 - 0.1;
  return static_cast<float>(lo + u * (hi - lo));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eddy;
  FuzzedDataProvider fdp(data, size);
  v1::WatchSessionRequest request;
  const std::string request_bytes = fdp.ConsumeRandomLengthString(128);
  if (!request.ParseFromString(request_bytes)) return 0;
  const auto options = service::ViewerOptionsFromProto(request);
  if (!options.ok()) {
    FUZZ_CHECK(!options.status().message().empty());
    return 0;
  }
  service::Frame frame;
  frame.session_id = "s-0123456789ab";
  frame.sequence = fdp.ConsumeIntegral<uint64_t>();
  frame.step = fdp.ConsumeIntegral<int64_t>();
  frame.time = fdp.ConsumeFloatingPoint<double>();
  frame.dimension = fdp.ConsumeBool() ? 3 : 2;
  frame.total_particles = fdp.ConsumeIntegralInRange<uint64_t>(0, 3000);
  for (int k = 0; k < 3; ++k) {
    double a = fdp.ConsumeFloatingPointInRange<double>(-1e6, 1e6);
    double b = fdp.ConsumeFloatingPointInRange<double>(-1e6, 1e6);
    if (a > b) std::swap(a, b);
    if (!(a < b)) b = a + 1;
    frame.bounds_min[k] = a;
    frame.bounds_max[k] = b;
  }
  const uint64_t skipped = fdp.ConsumeIntegral<uint64_t>();
  const service::EncodingKey key = service::EncodingKey::For(*options, frame.total_particles);
  SplitMix64 rng(fdp.ConsumeIntegral<uint64_t>());
  const size_t n = frame.total_particles;
  frame.positions.resize(3 * n);
  for (size_t i = 0; i < 3 * n; ++i) {
    frame.positions[i] = AnyFloat(fdp, rng, frame.bounds_min[i % 3], frame.bounds_max[i % 3]);
  }
  if (key.velocities || key.speed) {
    frame.velocities.resize(3 * n);
    for (float& v : frame.velocities) v = AnyFloat(fdp, rng, -10, 10);
  }
  service::EncodeBody(key, &frame);

  // The body is the canonical serialization of what it parses to.
  const std::string body = Bytes(frame.bodies.at(key));
  v1::Snapshot parsed_body;
  FUZZ_CHECK(parsed_body.ParseFromString(body));
  FUZZ_CHECK(parsed_body.SerializeAsString() == body);

  v1::Snapshot s;
  FUZZ_CHECK(s.ParseFromString(Bytes(service::ViewerMessage(frame, key, skipped))));
  FUZZ_CHECK(s.skipped() == skipped);
  const size_t stride = static_cast<size_t>(key.stride);
  const size_t count = n == 0 ? 0 : (n - 1) / stride + 1;
  FUZZ_CHECK(s.particle_count() == count);
  FUZZ_CHECK(s.total_particles() == n);
  const auto decoded = cli::DecodeSnapshot(s);
  FUZZ_CHECK(decoded.ok());
  FUZZ_CHECK(decoded->positions.size() == 3 * count);
  FUZZ_CHECK(decoded->velocities.size() == (key.velocities ? 3 * count : 0));
  FUZZ_CHECK(decoded->speed.size() == (key.speed ? count : 0));
  const bool quantized = key.encoding == v1::ENCODING_QUANTIZED16;
  for (size_t i = 0; i < count; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float original = frame.positions[3 * i * stride + k];
      const float got = decoded->positions[3 * i + k];
      if (!quantized) {
        FUZZ_CHECK(std::memcmp(&original, &got, 4) == 0);
        continue;
      }
      const double lo = frame.bounds_min[k], hi = frame.bounds_max[k];
      const double clamped = std::isnan(original) ? lo : std::clamp<double>(original, lo, hi);
      FUZZ_CHECK(std::abs(got - clamped) <= (hi - lo) / 65535 + 1e-6 * std::abs(hi - lo) +
                                                 1e-6 * std::max(std::abs(lo), std::abs(hi)));
    }
  }
  return 0;
}
