// SnapshotAssembler against hand-made chunk sequences: a whole snapshot
// passes through, chunks join into it, and every way a stream could break
// the chunk contract of sessions.proto is DATA_LOSS, after which the next
// snapshot is assembled normally.

#include "client/common/snapshot_assembler.h"

#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace eddy::client {
namespace {

// Snapshot `sequence` of `total` particles (stride 1), particle i's
// position bytes "i" repeated: 12 bytes, speed 4 bytes.
std::string PositionBytes(uint64_t first, uint64_t n) {
  std::string out;
  for (uint64_t i = first; i < first + n; ++i) out.append(12, static_cast<char>('a' + i % 26));
  return out;
}

v1::Snapshot Chunk(uint64_t sequence, uint64_t total, uint64_t first, uint64_t n, bool last) {
  v1::Snapshot s;
  s.set_session_id("s-000000000001");
  s.set_sequence(sequence);
  s.set_step(10 * static_cast<int64_t>(sequence));
  s.set_skipped(2);
  s.set_dimension(3);
  s.set_total_particles(total);
  s.set_stride(1);
  s.set_encoding(v1::ENCODING_FLOAT32);
  s.set_particle_count(static_cast<uint32_t>(n));
  s.set_positions(PositionBytes(first, n));
  s.set_speed(std::string(4 * n, 's'));
  s.set_max_speed(1.5);
  s.set_first_particle(first);
  s.set_last_chunk(last);
  return s;
}

std::vector<v1::Snapshot> Chunks(uint64_t sequence, uint64_t total, uint64_t per_chunk) {
  std::vector<v1::Snapshot> out;
  for (uint64_t first = 0; first < total; first += per_chunk) {
    const uint64_t n = std::min(per_chunk, total - first);
    out.push_back(Chunk(sequence, total, first, n, first + n == total));
  }
  return out;
}

TEST(SnapshotAssembler, AWholeSnapshotPassesThroughInOneAdd) {
  SnapshotAssembler a;
  const absl::StatusOr<bool> r = a.Add(Chunk(1, 100, 0, 100, true));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(*r);
  EXPECT_EQ(a.chunks(), 1);
  EXPECT_EQ(a.snapshot().positions(), PositionBytes(0, 100));
  EXPECT_EQ(a.snapshot().skipped(), 2u);
}

TEST(SnapshotAssembler, AWholeSnapshotWithoutLastChunkIsWholeToo) {
  v1::Snapshot s = Chunk(1, 100, 0, 100, false);  // as a server without chunks sends it
  SnapshotAssembler a;
  const absl::StatusOr<bool> r = a.Add(s);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(*r);
  EXPECT_TRUE(a.snapshot().last_chunk());
}

TEST(SnapshotAssembler, ChunksJoinIntoTheWholeSnapshot) {
  SnapshotAssembler a;
  const std::vector<v1::Snapshot> chunks = Chunks(7, 1000, 300);  // 300, 300, 300, 100
  for (size_t i = 0; i < chunks.size(); ++i) {
    const absl::StatusOr<bool> r = a.Add(chunks[i]);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(*r, i + 1 == chunks.size()) << i;
  }
  const v1::Snapshot& s = a.snapshot();
  EXPECT_EQ(a.chunks(), 4);
  EXPECT_EQ(s.sequence(), 7u);
  EXPECT_EQ(s.particle_count(), 1000u);
  EXPECT_EQ(s.first_particle(), 0u);
  EXPECT_TRUE(s.last_chunk());
  EXPECT_EQ(s.positions(), PositionBytes(0, 1000));
  EXPECT_EQ(s.speed(), std::string(4000, 's'));
  EXPECT_EQ(s.max_speed(), 1.5);
  // The next snapshot starts afresh.
  for (const v1::Snapshot& c : Chunks(8, 1000, 500)) ASSERT_TRUE(a.Add(c).ok());
  EXPECT_EQ(a.snapshot().sequence(), 8u);
  EXPECT_EQ(a.snapshot().positions(), PositionBytes(0, 1000));
}

TEST(SnapshotAssembler, StridedSnapshotsCountTheirOwnParticles) {
  // 1000 particles at stride 3 are 334 in the snapshot.
  v1::Snapshot first = Chunk(1, 1000, 0, 200, false), second = Chunk(1, 1000, 200, 134, true);
  first.set_stride(3);
  second.set_stride(3);
  EXPECT_EQ(SnapshotParticles(first), 334u);
  SnapshotAssembler a;
  ASSERT_TRUE(a.Add(first).ok());
  const absl::StatusOr<bool> r = a.Add(second);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(*r);
  EXPECT_EQ(a.snapshot().particle_count(), 334u);
}

struct Broken {
  const char* name;
  std::vector<v1::Snapshot> messages;  // the last one is refused
};

TEST(SnapshotAssembler, BrokenStreamsAreDataLossAndTheNextSnapshotStillJoins) {
  std::vector<Broken> cases;
  cases.push_back({"starts mid-snapshot", {Chunk(1, 1000, 300, 300, false)}});
  cases.push_back({"a gap", {Chunk(1, 1000, 0, 300, false), Chunk(1, 1000, 400, 300, false)}});
  cases.push_back(
      {"an overlap", {Chunk(1, 1000, 0, 300, false), Chunk(1, 1000, 200, 300, false)}});
  cases.push_back({"another sequence interleaved",
                   {Chunk(1, 1000, 0, 300, false), Chunk(2, 1000, 300, 300, false)}});
  cases.push_back({"more particles than the snapshot",
                   {Chunk(1, 1000, 0, 600, false), Chunk(1, 1000, 600, 600, true)}});
  cases.push_back({"last chunk too early",
                   {Chunk(1, 1000, 0, 300, false), Chunk(1, 1000, 300, 300, true)}});
  {
    v1::Snapshot other_encoding = Chunk(1, 1000, 300, 700, true);
    other_encoding.set_encoding(v1::ENCODING_QUANTIZED16);
    cases.push_back({"another encoding", {Chunk(1, 1000, 0, 300, false), other_encoding}});
  }
  {
    v1::Snapshot other_scale = Chunk(1, 1000, 300, 700, true);
    other_scale.set_max_speed(2.5);
    cases.push_back({"another max_speed", {Chunk(1, 1000, 0, 300, false), other_scale}});
  }
  for (const Broken& c : cases) {
    SCOPED_TRACE(c.name);
    SnapshotAssembler a;
    for (size_t i = 0; i + 1 < c.messages.size(); ++i) {
      const absl::StatusOr<bool> r = a.Add(c.messages[i]);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_FALSE(*r);
    }
    const absl::StatusOr<bool> r = a.Add(c.messages.back());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
    EXPECT_FALSE(r.status().message().empty());
    for (const v1::Snapshot& m : Chunks(9, 1000, 400)) ASSERT_TRUE(a.Add(m).ok());
    EXPECT_EQ(a.snapshot().sequence(), 9u);
    EXPECT_EQ(a.snapshot().positions(), PositionBytes(0, 1000));
  }
}

}  // namespace
}  // namespace eddy::client
