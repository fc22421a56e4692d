// EncodeBody and the frame's pooled arrays on their own: every chunk body
// is the canonical serialization of the Snapshot it parses to (the density
// CV, field 19, included), float32
// arrays of every particle are sent as the frame's own bytes (referenced,
// not copied) and stay intact while a body holds them, other encodings
// are written into the body.

#include "server/service/snapshot.h"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace eddy::service {
namespace {

constexpr size_t kParticles = 5000;

Frame MakeFrame(size_t particles, bool velocities) {
  Frame f;
  f.session_id = "s-000000000007";
  f.sequence = 3;
  f.step = 30;
  f.time = 0.3;
  f.total_particles = particles;
  f.bounds_min = {-2, -2, -2};
  f.bounds_max = {2, 2, 2};
  f.density_cv = 1.25;
  f.positions.resize(3 * particles);
  for (size_t i = 0; i < 3 * particles; ++i) f.positions[i] = std::sin(0.1f * i) * 1.9f;
  if (velocities) {
    f.velocities.resize(3 * particles);
    for (size_t i = 0; i < 3 * particles; ++i) f.velocities[i] = std::cos(0.3f * i);
  }
  return f;
}

float FloatAt(const std::string& bytes, size_t i) {
  float v;
  std::memcpy(&v, bytes.data() + 4 * i, 4);
  return v;
}

// True if some slice of `body` points into [data, data + floats).
bool References(const Body& body, const float* data, size_t floats) {
  const auto* lo = reinterpret_cast<const uint8_t*>(data);
  const auto* hi = reinterpret_cast<const uint8_t*>(data + floats);
  for (const grpc::Slice& s : body.slices) {
    if (s.size() > 0 && s.begin() >= lo && s.end() <= hi) return true;
  }
  return false;
}

TEST(EncodeBody, Float32ChunksAreCanonicalAndReferenceTheFramesArrays) {
  Frame f = MakeFrame(kParticles, /*velocities=*/true);
  ViewerOptions options;
  options.velocities = true;
  options.speed = true;
  options.max_message_bytes = kMinMessageBytes;  // 28 bytes a particle: 3 chunks
  const EncodingKey key = EncodingKey::For(options, kParticles);
  ASSERT_GT(key.chunk_particles, 0);
  EncodeBody(key, &f);
  const std::vector<Body>& chunks = f.bodies.at(key);
  ASSERT_EQ(chunks.size(), (kParticles + key.chunk_particles - 1) / key.chunk_particles);
  size_t first = 0;
  for (size_t c = 0; c < chunks.size(); ++c) {
    SCOPED_TRACE(c);
    const std::string bytes = chunks[c].Flatten();
    EXPECT_EQ(bytes.size(), chunks[c].size());
    EXPECT_LE(static_cast<int64_t>(bytes.size()), options.max_message_bytes);
    v1::Snapshot s;
    ASSERT_TRUE(s.ParseFromString(bytes));
    EXPECT_EQ(s.SerializeAsString(), bytes);  // canonical: fields in order, nothing twice
    EXPECT_EQ(s.first_particle(), first);
    EXPECT_EQ(s.last_chunk(), c + 1 == chunks.size());
    EXPECT_EQ(s.density_cv(), 1.25);  // every chunk repeats it
    const size_t n = s.particle_count();
    ASSERT_EQ(s.positions().size(), 12 * n);
    ASSERT_EQ(s.velocities().size(), 12 * n);
    ASSERT_EQ(s.speed().size(), 4 * n);
    for (size_t i = 0; i < 3 * n; ++i) {
      ASSERT_EQ(FloatAt(s.positions(), i), f.positions[3 * first + i]);
      ASSERT_EQ(FloatAt(s.velocities(), i), f.velocities[3 * first + i]);
    }
    // Zero copy: both arrays are slices of the frame's buffers.
    EXPECT_TRUE(References(chunks[c], f.positions.data() + 3 * first, 3 * n));
    EXPECT_TRUE(References(chunks[c], f.velocities.data() + 3 * first, 3 * n));
    first += n;
  }
  EXPECT_EQ(first, kParticles);
}

TEST(EncodeBody, ABodyKeepsItsArraysAfterTheFrameLetsThemGo) {
  Frame f = MakeFrame(kParticles, /*velocities=*/false);
  const EncodingKey key;
  EncodeBody(key, &f);
  const std::string before = f.bodies.at(key).at(0).Flatten();
  f.positions.clear();
  // New arrays of the same size come from the pool; the body's buffer must
  // not be among them while the body holds it.
  std::vector<FloatArray> others(4);
  for (FloatArray& a : others) a.assign(3 * kParticles, 42.0f);
  EXPECT_EQ(f.bodies.at(key).at(0).Flatten(), before);
}

TEST(EncodeBody, QuantizedAndStridedBodiesAreWrittenNotReferenced) {
  Frame f = MakeFrame(kParticles, /*velocities=*/false);
  ViewerOptions q;
  q.encoding = v1::ENCODING_QUANTIZED16;
  ViewerOptions strided;
  strided.stride = 3;
  for (const ViewerOptions& options : {q, strided}) {
    const EncodingKey key = EncodingKey::For(options, kParticles);
    EncodeBody(key, &f);
    const Body& body = f.bodies.at(key).at(0);
    EXPECT_FALSE(References(body, f.positions.data(), 3 * kParticles));
    v1::Snapshot s;
    ASSERT_TRUE(s.ParseFromString(body.Flatten()));
    const size_t n = s.particle_count();
    EXPECT_EQ(n, (kParticles - 1) / static_cast<size_t>(key.stride) + 1);
    if (key.encoding == v1::ENCODING_QUANTIZED16) {
      ASSERT_EQ(s.positions().size(), 6 * n);
      // Within half a quantum of the box: 4 / 65535 / 2.
      for (size_t i = 0; i < 3 * n; ++i) {
        uint16_t u;
        std::memcpy(&u, s.positions().data() + 2 * i, 2);
        const double x = -2 + 4.0 * u / 65535;
        ASSERT_NEAR(x, f.positions[i], 4.0 / 65535 / 2 + 1e-6) << i;
      }
    } else {
      ASSERT_EQ(s.positions().size(), 12 * n);
      for (size_t j = 0; j < n; ++j) {
        ASSERT_EQ(FloatAt(s.positions(), 3 * j + 1), f.positions[3 * j * 3 + 1]) << j;
      }
    }
  }
}

TEST(EncodeBody, AnEmptySessionIsOneLastChunk) {
  Frame f = MakeFrame(0, /*velocities=*/false);
  const EncodingKey key;
  EncodeBody(key, &f);
  ASSERT_EQ(f.bodies.at(key).size(), 1u);
  v1::Snapshot s;
  ASSERT_TRUE(s.ParseFromString(f.bodies.at(key).at(0).Flatten()));
  EXPECT_EQ(s.particle_count(), 0u);
  EXPECT_TRUE(s.positions().empty());
  EXPECT_TRUE(s.last_chunk());
}

}  // namespace
}  // namespace eddy::service
