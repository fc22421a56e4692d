// The gateway's pure pieces: the binary frame header and body, the
// latest-wins queue, JSON strings.

#include "client/web/frame_format.h"

#include <cstring>
#include <string>

#include "client/web/json.h"
#include "client/web/latest_wins_queue.h"
#include "gtest/gtest.h"

namespace eddy::web {
namespace {

v1::Snapshot QuantizedSnapshot(uint32_t n) {
  v1::Snapshot s;
  s.set_sequence(7);
  s.set_step(-3);  // any int64 round-trips
  s.set_time(1.25);
  s.set_skipped(2);
  s.set_dimension(3);
  s.set_total_particles(1000);
  s.set_particle_count(n);
  s.set_stride(4);
  s.mutable_bounds()->mutable_min()->set_x(-2);
  s.mutable_bounds()->mutable_max()->set_z(3.5);
  s.set_encoding(v1::ENCODING_QUANTIZED16);
  s.set_positions(std::string(n * 6, '\x11'));
  s.set_speed(std::string(n * 2, '\x22'));
  s.set_max_speed(9.5);
  s.set_density_cv(0.8125);
  return s;
}

uint64_t ReadLe(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i)
    v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

TEST(WebFrameFormat, HeaderRoundTrips) {
  absl::StatusOr<SnapshotFrame> frame = MakeSnapshotFrame(QuantizedSnapshot(5));
  ASSERT_TRUE(frame.ok()) << frame.status();
  const std::array<char, kFrameHeaderBytes> bytes = EncodeFrameHeader(frame->header);
  absl::StatusOr<FrameHeader> decoded =
      DecodeFrameHeader(absl::string_view(bytes.data(), bytes.size()));
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_TRUE(*decoded == frame->header);
  EXPECT_EQ(decoded->step, -3);
  EXPECT_EQ(decoded->stride, 4u);
  EXPECT_TRUE(decoded->has_speed);
  EXPECT_EQ(decoded->density_cv, 0.8125);
}

// The offsets frame_format.h documents and viewer.js reads.
TEST(WebFrameFormat, FieldsAreLittleEndianAtTheDocumentedOffsets) {
  absl::StatusOr<SnapshotFrame> frame = MakeSnapshotFrame(QuantizedSnapshot(5));
  ASSERT_TRUE(frame.ok());
  const std::array<char, kFrameHeaderBytes> h = EncodeFrameHeader(frame->header);
  EXPECT_EQ(std::string(h.data(), 4), "EDWF");
  EXPECT_EQ(ReadLe(&h[4], 2), 1u);
  EXPECT_EQ(ReadLe(&h[6], 2), 104u);
  EXPECT_EQ(ReadLe(&h[8], 8), 7u);
  EXPECT_EQ(ReadLe(&h[16], 8), static_cast<uint64_t>(-3));
  double time;
  const uint64_t time_bits = ReadLe(&h[24], 8);
  std::memcpy(&time, &time_bits, 8);
  EXPECT_EQ(time, 1.25);
  EXPECT_EQ(ReadLe(&h[32], 8), 2u);
  EXPECT_EQ(ReadLe(&h[40], 8), 1000u);
  EXPECT_EQ(ReadLe(&h[48], 4), 5u);
  EXPECT_EQ(h[52], 2);  // quantized16
  EXPECT_EQ(h[53], 3);
  EXPECT_EQ(h[54], 1);  // speeds follow
  float min_x, max_z, max_speed;
  const uint32_t min_x_bits = static_cast<uint32_t>(ReadLe(&h[56], 4));
  const uint32_t max_z_bits = static_cast<uint32_t>(ReadLe(&h[76], 4));
  const uint32_t speed_bits = static_cast<uint32_t>(ReadLe(&h[80], 4));
  std::memcpy(&min_x, &min_x_bits, 4);
  std::memcpy(&max_z, &max_z_bits, 4);
  std::memcpy(&max_speed, &speed_bits, 4);
  EXPECT_EQ(min_x, -2.0f);
  EXPECT_EQ(max_z, 3.5f);
  EXPECT_EQ(max_speed, 9.5f);
  EXPECT_EQ(ReadLe(&h[84], 4), 30u);  // 5 * 6 bytes of positions
  EXPECT_EQ(ReadLe(&h[88], 8), 4u);
  double cv;
  const uint64_t cv_bits = ReadLe(&h[96], 8);
  std::memcpy(&cv, &cv_bits, 8);
  EXPECT_EQ(cv, 0.8125);
}

TEST(WebFrameFormat, BodyIsPositionsThenPaddingToFourThenSpeeds) {
  absl::StatusOr<SnapshotFrame> frame = MakeSnapshotFrame(QuantizedSnapshot(5));
  ASSERT_TRUE(frame.ok());
  // 30 bytes of positions, 2 of padding, 10 of speeds.
  ASSERT_EQ(frame->body.size(), 42u);
  EXPECT_EQ(frame->body.substr(0, 30), std::string(30, '\x11'));
  EXPECT_EQ(frame->body.substr(30, 2), std::string(2, '\0'));
  EXPECT_EQ(frame->body.substr(32), std::string(10, '\x22'));

  v1::Snapshot f32 = QuantizedSnapshot(5);
  f32.set_encoding(v1::ENCODING_FLOAT32);
  f32.set_positions(std::string(60, 'p'));
  f32.clear_speed();
  absl::StatusOr<SnapshotFrame> plain = MakeSnapshotFrame(f32);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->header.encoding, 1);
  EXPECT_FALSE(plain->header.has_speed);
  EXPECT_EQ(plain->body, std::string(60, 'p'));
}

TEST(WebFrameFormat, WrongByteCountsAreDataLoss) {
  v1::Snapshot s = QuantizedSnapshot(5);
  s.set_positions(std::string(29, 'x'));
  EXPECT_EQ(MakeSnapshotFrame(s).status().code(), absl::StatusCode::kDataLoss);
  s = QuantizedSnapshot(5);
  s.set_speed(std::string(3, 'x'));
  EXPECT_EQ(MakeSnapshotFrame(s).status().code(), absl::StatusCode::kDataLoss);
}

TEST(WebFrameFormat, DecodeRejectsShortBuffersAndWrongMagic) {
  EXPECT_EQ(DecodeFrameHeader(std::string(kFrameHeaderBytes - 1, '\0')).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::array<char, kFrameHeaderBytes> h = EncodeFrameHeader(FrameHeader());
  h[0] = 'X';
  EXPECT_EQ(DecodeFrameHeader(absl::string_view(h.data(), h.size())).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(WebLatestWinsQueue, WritesAtOnceWhenIdle) {
  LatestWinsQueue<int> q;
  EXPECT_EQ(q.Push(1), 1);
  EXPECT_TRUE(q.in_flight());
  EXPECT_EQ(q.WriteDone(), std::nullopt);
  EXPECT_FALSE(q.in_flight());
  EXPECT_EQ(q.Push(2), 2);
}

TEST(WebLatestWinsQueue, NewerFrameReplacesThePendingOneAndCountsIt) {
  LatestWinsQueue<int> q;
  ASSERT_EQ(q.Push(1), 1);             // in flight
  EXPECT_EQ(q.Push(2), std::nullopt);  // pending
  EXPECT_EQ(q.Push(3), std::nullopt);  // replaces 2
  EXPECT_EQ(q.Push(4), std::nullopt);  // replaces 3
  EXPECT_EQ(q.pending(), 4);
  EXPECT_EQ(q.TakeSkipped(), 2u);
  EXPECT_EQ(q.TakeSkipped(), 0u);
  EXPECT_EQ(q.WriteDone(), 4);  // the newest goes next, still in flight
  EXPECT_TRUE(q.in_flight());
  EXPECT_FALSE(q.has_pending());
  EXPECT_EQ(q.WriteDone(), std::nullopt);
  EXPECT_FALSE(q.in_flight());
}

TEST(WebLatestWinsQueue, HoldsAtMostTwoItemsWhateverTheProducerDoes) {
  LatestWinsQueue<int> q;
  ASSERT_EQ(q.Push(0), 0);
  for (int i = 1; i <= 10000; ++i) EXPECT_EQ(q.Push(i), std::nullopt);
  EXPECT_EQ(q.TakeSkipped(), 9999u);
  EXPECT_EQ(q.WriteDone(), 10000);
}

TEST(WebJson, EscapesQuotesBackslashesControlsAndScriptEnds) {
  EXPECT_EQ(JsonString("plain"), "\"plain\"");
  EXPECT_EQ(JsonString("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(JsonString("l1\nl2\t\r"), "\"l1\\nl2\\t\\r\"");
  EXPECT_EQ(JsonString(std::string("\x01\x1f", 2)), "\"\\u0001\\u001f\"");
  EXPECT_EQ(JsonString("</script>"), "\"\\u003c/script>\"");
  EXPECT_EQ(JsonString("\xc3\xa9"), "\"\xc3\xa9\"");  // UTF-8 unchanged
}

TEST(WebJson, ErrorBodyHasMessageAndCodeName) {
  EXPECT_EQ(ErrorJson(absl::NotFoundError("no session \"x\"")),
            "{\"error\":\"no session \\\"x\\\"\",\"code\":\"NOT_FOUND\"}");
}

}  // namespace
}  // namespace eddy::web
