// WatchSessionRequest options and a frame of particles -> the server's
// snapshot encoder -> the clients' decoder:
//   - ViewerOptionsFromProto rejects bad options with a clear error;
//   - each hand-written chunk body is byte for byte
//     Snapshot::SerializeToString of what it parses to (snapshot.h's promise);
//   - every viewer message is within the viewer's max_message_bytes, parses
//     and carries `skipped`; the chunks join (SnapshotAssembler) into one
//     snapshot of ceil(total/stride) particles, which decodes: float32 to the same bits, quantized16 to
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
#include "client/common/snapshot_assembler.h"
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

// eddyd's default --max_message_bytes.
constexpr int64_t kServerMaxMessageBytes = 64 << 20;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eddy;
  FuzzedDataProvider fdp(data, size);
  v1::WatchSessionRequest request;
  const std::string request_bytes = fdp.ConsumeRandomLengthString(128);
  if (!request.ParseFromString(request_bytes)) return 0;
  const auto options = service::ViewerOptionsFromProto(request, kServerMaxMessageBytes);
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
    for (size_t i = 0; i < 3 * n; ++i) frame.velocities[i] = AnyFloat(fdp, rng, -10, 10);
  }
  service::EncodeBody(key, &frame);

  client::SnapshotAssembler assembler;
  const std::vector<service::Body>& chunks = frame.bodies.at(key);
  FUZZ_CHECK(!chunks.empty());
  for (size_t c = 0; c < chunks.size(); ++c) {
    // Each body is the canonical serialization of what it parses to.
    const std::string body = chunks[c].Flatten();
    v1::Snapshot parsed_body;
    FUZZ_CHECK(parsed_body.ParseFromString(body));
    FUZZ_CHECK(parsed_body.SerializeAsString() == body);

    const std::string message = Bytes(service::ViewerMessage(frame, key, c, skipped));
    FUZZ_CHECK(static_cast<int64_t>(message.size()) <= options->max_message_bytes);
    v1::Snapshot chunk;
    FUZZ_CHECK(chunk.ParseFromString(message));
    FUZZ_CHECK(chunk.skipped() == skipped);
    FUZZ_CHECK(chunk.last_chunk() == (c + 1 == chunks.size()));
    const auto whole = assembler.Add(std::move(chunk));
    FUZZ_CHECK(whole.ok());
    FUZZ_CHECK(*whole == (c + 1 == chunks.size()));
  }
  const v1::Snapshot& s = assembler.snapshot();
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
