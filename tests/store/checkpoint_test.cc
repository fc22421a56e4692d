// Checkpoint files: the round trip, every kind of damaged file (each
// truncation, each flipped byte, foreign, other versions, resealed files
// with bad sections), and the directory: atomic replacement, the lock,
// quarantine, stale temporaries and failed writes.

#include "server/store/checkpoint.h"

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "xxhash.h"

namespace eddy::store {
namespace {

// A checkpoint with `count` particles whose every byte is distinct enough
// that a mix-up between arrays shows.
SessionCheckpoint Sample(int dimension, Precision precision, bool inertial, int count = 5,
                         const std::string& id = "eddy-0/s-0123456789ab") {
  SessionCheckpoint c;
  c.id = id;
  c.config = std::string("\x0a\x03\x08\x01\x10", 5) + "config bytes";
  c.respawned = 17;
  c.newton_failures = 3;
  c.snapshots_published = 99;
  SimState& s = c.state;
  s.step = 1234;
  s.time = 12.340000000000001;
  s.dimension = dimension;
  s.precision = precision;
  s.inertial = inertial;
  s.count = count;
  const size_t bytes = count * s.element_bytes();
  unsigned char next = 1;
  auto fill = [&next](size_t n) {
    std::vector<unsigned char> v(n);
    for (auto& b : v) b = next++;
    return v;
  };
  for (int k = 0; k < dimension; ++k) {
    s.positions[k] = fill(bytes);
    if (inertial) s.velocities[k] = fill(bytes);
  }
  s.ages = fill(bytes);
  for (int i = 0; i < count; ++i) s.generations.push_back(1000u * i + 7);
  return c;
}

void ExpectSame(const SessionCheckpoint& a, const SessionCheckpoint& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.config, b.config);
  EXPECT_EQ(a.respawned, b.respawned);
  EXPECT_EQ(a.newton_failures, b.newton_failures);
  EXPECT_EQ(a.snapshots_published, b.snapshots_published);
  EXPECT_EQ(a.state.step, b.state.step);
  EXPECT_EQ(a.state.time, b.state.time);
  EXPECT_EQ(a.state.dimension, b.state.dimension);
  EXPECT_EQ(a.state.precision, b.state.precision);
  EXPECT_EQ(a.state.inertial, b.state.inertial);
  EXPECT_EQ(a.state.count, b.state.count);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.state.positions[k], b.state.positions[k]) << k;
    EXPECT_EQ(a.state.velocities[k], b.state.velocities[k]) << k;
  }
  EXPECT_EQ(a.state.ages, b.state.ages);
  EXPECT_EQ(a.state.generations, b.state.generations);
}

// Recomputes both checksums of a (modified) file, so that only the
// structural checks can catch what was changed.
std::string Reseal(std::string bytes) {
  const uint64_t payload_bytes = bytes.size() - 64;
  std::memcpy(&bytes[16], &payload_bytes, 8);
  const uint64_t payload = XXH3_64bits(bytes.data() + 64, bytes.size() - 64);
  std::memcpy(&bytes[24], &payload, 8);
  const uint64_t header = XXH3_64bits(bytes.data(), 56);
  std::memcpy(&bytes[56], &header, 8);
  return bytes;
}

std::string DecodeError(const std::string& bytes) {
  absl::StatusOr<SessionCheckpoint> c = DecodeCheckpoint(bytes);
  if (c.ok()) return "(accepted)";
  EXPECT_EQ(c.status().code(), absl::StatusCode::kDataLoss) << c.status();
  EXPECT_FALSE(c.status().message().empty());
  return std::string(c.status().message());
}

TEST(Checkpoint, RoundTripsEveryKindOfState) {
  for (int dimension : {2, 3}) {
    for (Precision precision : {Precision::kFloat, Precision::kDouble}) {
      for (bool inertial : {false, true}) {
        SCOPED_TRACE(absl::StrCat(dimension, "D ", PrecisionName(precision), " ", inertial));
        const SessionCheckpoint c = Sample(dimension, precision, inertial);
        const std::string bytes = EncodeCheckpoint(c);
        EXPECT_EQ(bytes.size() % 8, 0u);
        EXPECT_EQ(bytes.substr(0, 8), "EDDYCKPT");
        absl::StatusOr<SessionCheckpoint> back = DecodeCheckpoint(bytes);
        ASSERT_TRUE(back.ok()) << back.status();
        ExpectSame(c, *back);
        EXPECT_EQ(EncodeCheckpoint(*back), bytes);
      }
    }
  }
}

TEST(Checkpoint, EveryTruncationAndEveryFlippedBitIsRefused) {
  const std::string bytes = EncodeCheckpoint(Sample(3, Precision::kFloat, true));
  for (size_t n = 0; n < bytes.size(); ++n) {
    const std::string error = DecodeError(bytes.substr(0, n));
    if (n >= 8) {
      EXPECT_TRUE(absl::StrContains(error, "truncated")) << n << ": " << error;
    }
  }
  for (size_t i = 0; i < bytes.size(); ++i) {
    for (int bit : {0, 7}) {
      std::string bad = bytes;
      bad[i] = static_cast<char>(bad[i] ^ (1 << bit));
      const std::string error = DecodeError(bad);
      EXPECT_NE(error, "(accepted)") << "byte " << i << " bit " << bit;
    }
  }
}

TEST(Checkpoint, SaysWhatIsWrong) {
  const std::string good = EncodeCheckpoint(Sample(3, Precision::kDouble, false));
  EXPECT_TRUE(absl::StrContains(DecodeError(""), "foreign"));
  EXPECT_TRUE(absl::StrContains(DecodeError("P6\n640 480\n255\n"), "foreign"));
  EXPECT_TRUE(absl::StrContains(DecodeError(good.substr(0, 40)), "truncated: 40 of the header"));

  std::string version = good;
  version[8] = 2;
  EXPECT_TRUE(absl::StrContains(DecodeError(version), "version 2; this eddyd reads version 1"));
  EXPECT_TRUE(absl::StrContains(DecodeError(Reseal(version)), "version 2"));

  std::string header = good;
  header[20] ^= 1;  // payload_bytes, under the header checksum
  EXPECT_TRUE(absl::StrContains(DecodeError(header), "header checksum"));
  std::string payload = good;
  payload[100] ^= 1;
  EXPECT_TRUE(absl::StrContains(DecodeError(payload), "payload checksum"));
  EXPECT_TRUE(absl::StrContains(DecodeError(good + std::string(8, '\0')), "trailing"));
  EXPECT_TRUE(absl::StrContains(DecodeError(Reseal(good + std::string(8, '\0'))), "after the last"));
  EXPECT_TRUE(absl::StrContains(DecodeError(Reseal(good.substr(0, good.size() - 8))), "GENS"));
}

TEST(Checkpoint, ResealedFilesWithBadSectionsAreRefused) {
  const SessionCheckpoint c = Sample(3, Precision::kFloat, false);
  const std::string good = EncodeCheckpoint(c);
  // Offsets: header 64; IDNT head 16 + id padded; CONF; META head 16 + 64.
  const size_t id_end = 64 + 16 + ((c.id.size() + 7) / 8) * 8;
  const size_t conf_end = id_end + 16 + ((c.config.size() + 7) / 8) * 8;
  const size_t meta = conf_end + 16;
  struct Case {
    size_t offset;
    std::string value;
    const char* expect;
  };
  auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  auto i64 = [](int64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); };
  double nan = std::nan("");
  const Case cases[] = {
      {36, u32(0x7fffffff), "reserved bytes"},
      {12, u32(72), "header size 72"},
      {64, "CONF", "where \"IDNT\" belongs"},
      {64 + 4, u32(1), "announces"},
      {64 + 8, i64(int64_t{1} << 40), "announces"},
      {meta, u32(4), "dimension 4"},
      {meta + 4, u32(1), "precision 1 with 4-byte"},
      {meta + 8, u32(2), "inertial 2"},
      {meta + 16, i64(0), "count 0"},
      {meta + 16, i64(6), "POS0 has 20 bytes; the META values make it 24"},
      {meta + 16, i64(int64_t{1} << 40), "out of range"},
      {meta + 24, i64(-1), "step -1"},
      {meta + 32, std::string(reinterpret_cast<const char*>(&nan), 8), "time nan"},
      {meta + 40, i64(-5), "counters -5"},
      {conf_end + 16 + 64, "VEL0", "where \"POS0\" belongs"},
      {id_end - 1, "\x01", "IDNT has non-zero padding"},
  };
  for (const Case& k : cases) {
    std::string bad = good;
    bad.replace(k.offset, k.value.size(), k.value);
    const std::string error = DecodeError(Reseal(bad));
    EXPECT_TRUE(absl::StrContains(error, k.expect)) << k.expect << " / got: " << error;
  }
}

TEST(Checkpoint, FileNamesAreOneToOne) {
  EXPECT_EQ(CheckpointFileName("s-0123456789ab"), "s-0123456789ab.ckpt");
  EXPECT_EQ(CheckpointFileName("eddy-0/s-0123456789ab"), "eddy-0@s-0123456789ab.ckpt");
  EXPECT_EQ(CheckpointFileName("../x"), "%2E.@x.ckpt");
  std::set<std::string> names;
  const std::string ids[] = {"a/b", "a@b", "a%40b", "a%2Fb", "a.b", ".ab", "a b", "a\nb", "A/B"};
  for (const std::string& id : ids) {
    const std::string name = CheckpointFileName(id);
    EXPECT_FALSE(absl::StrContains(name, '/')) << id;
    EXPECT_NE(name[0], '.') << id;
    EXPECT_TRUE(names.insert(name).second) << id << " -> " << name;
  }
}

class CheckpointDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/eddy-store-test-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    root_ = tmpl;
  }
  void TearDown() override { std::system(absl::StrCat("rm -rf '", root_, "'").c_str()); }

  std::string Dir() const { return root_ + "/state"; }
  static bool Exists(const std::string& path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
  }
  static void WriteText(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }

  std::string root_;
};

TEST_F(CheckpointDirTest, WritesReadsListsReplacesAndRemoves) {
  absl::StatusOr<std::unique_ptr<CheckpointDir>> dir = CheckpointDir::Open(Dir());
  ASSERT_TRUE(dir.ok()) << dir.status();
  EXPECT_TRUE(Exists(Dir() + "/quarantine"));
  SessionCheckpoint a = Sample(3, Precision::kFloat, false, 1000, "s-00000000000a");
  const SessionCheckpoint b = Sample(2, Precision::kDouble, true, 10, "r-1/s-00000000000b");
  absl::StatusOr<int64_t> written = (*dir)->Write(a);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(*written, static_cast<int64_t>(EncodeCheckpoint(a).size()));
  ASSERT_TRUE((*dir)->Write(b).ok());
  absl::StatusOr<std::vector<std::string>> names = (*dir)->List();
  ASSERT_TRUE(names.ok());
  EXPECT_EQ(*names, (std::vector<std::string>{"r-1@s-00000000000b.ckpt", "s-00000000000a.ckpt"}));
  absl::StatusOr<SessionCheckpoint> read = (*dir)->Read("s-00000000000a.ckpt");
  ASSERT_TRUE(read.ok()) << read.status();
  ExpectSame(a, *read);

  a.state.step = 5000;  // a newer checkpoint replaces the old one
  ASSERT_TRUE((*dir)->Write(a).ok());
  read = (*dir)->Read("s-00000000000a.ckpt");
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->state.step, 5000);
  EXPECT_FALSE(Exists(Dir() + "/s-00000000000a.ckpt.tmp"));

  EXPECT_EQ((*dir)->FileBytes("s-00000000000a"), *written);
  ASSERT_TRUE((*dir)->Remove("s-00000000000a").ok());
  EXPECT_EQ((*dir)->FileBytes("s-00000000000a"), -1);
  ASSERT_TRUE((*dir)->Remove("s-00000000000a").ok());  // none: still OK
  names = (*dir)->List();
  EXPECT_EQ(*names, (std::vector<std::string>{"r-1@s-00000000000b.ckpt"}));
}

TEST_F(CheckpointDirTest, ASecondHolderIsRefusedUntilTheFirstCloses) {
  absl::StatusOr<std::unique_ptr<CheckpointDir>> first = CheckpointDir::Open(Dir());
  ASSERT_TRUE(first.ok()) << first.status();
  absl::StatusOr<std::unique_ptr<CheckpointDir>> second = CheckpointDir::Open(Dir());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(absl::StrContains(second.status().message(),
                                absl::StrCat("in use by another eddyd (pid ", getpid())))
      << second.status();
  // The first is undisturbed.
  ASSERT_TRUE((*first)->Write(Sample(3, Precision::kFloat, false)).ok());
  first->reset();
  EXPECT_TRUE(CheckpointDir::Open(Dir()).ok());
}

TEST_F(CheckpointDirTest, OpenRefusesAPathThatIsNotADirectory) {
  WriteText(Dir(), "a file");
  absl::StatusOr<std::unique_ptr<CheckpointDir>> dir = CheckpointDir::Open(Dir());
  ASSERT_FALSE(dir.ok());
  EXPECT_TRUE(absl::StrContains(dir.status().message(), "not a directory")) << dir.status();
  EXPECT_FALSE(CheckpointDir::Open(root_ + "/missing/deeper").ok());
}

TEST_F(CheckpointDirTest, StaleTemporariesAreRemovedAtOpenAndNothingElse) {
  ASSERT_EQ(::mkdir(Dir().c_str(), 0755), 0);
  WriteText(Dir() + "/s-1.ckpt.tmp", "half a write");
  WriteText(Dir() + "/notes.txt", "mine");
  absl::StatusOr<std::unique_ptr<CheckpointDir>> dir = CheckpointDir::Open(Dir());
  ASSERT_TRUE(dir.ok());
  EXPECT_EQ((*dir)->removed_temporaries(), std::vector<std::string>{"s-1.ckpt.tmp"});
  EXPECT_FALSE(Exists(Dir() + "/s-1.ckpt.tmp"));
  EXPECT_TRUE(Exists(Dir() + "/notes.txt"));
  EXPECT_TRUE((*dir)->List()->empty());
}

TEST_F(CheckpointDirTest, ReadRefusesARenamedFileAndQuarantineNeverOverwrites) {
  absl::StatusOr<std::unique_ptr<CheckpointDir>> dir = CheckpointDir::Open(Dir());
  ASSERT_TRUE(dir.ok());
  const SessionCheckpoint c = Sample(3, Precision::kFloat, false, 4, "s-000000000001");
  WriteText(Dir() + "/s-000000000002.ckpt", EncodeCheckpoint(c));
  absl::StatusOr<SessionCheckpoint> read = (*dir)->Read("s-000000000002.ckpt");
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_TRUE(absl::StrContains(read.status().message(), "holds session s-000000000001"));
  EXPECT_FALSE((*dir)->Read("../LOCK").ok());

  for (int i = 0; i < 3; ++i) {
    WriteText(Dir() + "/bad.ckpt", absl::StrCat("garbage ", i));
    absl::StatusOr<std::string> moved = (*dir)->Quarantine("bad.ckpt");
    ASSERT_TRUE(moved.ok()) << moved.status();
    EXPECT_EQ(*moved, absl::StrCat(Dir(), "/quarantine/bad.ckpt", i == 0 ? "" : absl::StrCat(".", i)));
    std::ifstream in(*moved);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), absl::StrCat("garbage ", i));
  }
  EXPECT_FALSE(Exists(Dir() + "/bad.ckpt"));
}

TEST_F(CheckpointDirTest, AFailedWriteKeepsTheOldCheckpointAndLeavesNoTemporary) {
  absl::StatusOr<std::unique_ptr<CheckpointDir>> dir = CheckpointDir::Open(Dir());
  ASSERT_TRUE(dir.ok());
  SessionCheckpoint small = Sample(3, Precision::kFloat, false, 10, "s-00000000000c");
  ASSERT_TRUE((*dir)->Write(small).ok());
  // A file-size limit makes write(2) fail with EFBIG part-way, as a full
  // disk fails with ENOSPC (SIGXFSZ ignored, as eddyd does).
  SessionCheckpoint big = Sample(3, Precision::kFloat, false, 100000, "s-00000000000c");
  big.state.step = 77;
  struct sigaction ignore = {}, old_action = {};
  ignore.sa_handler = SIG_IGN;
  ASSERT_EQ(sigaction(SIGXFSZ, &ignore, &old_action), 0);
  rlimit old_limit;
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  rlimit limit = old_limit;
  limit.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limit), 0);
  absl::StatusOr<int64_t> written = (*dir)->Write(big);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old_limit), 0);
  ASSERT_EQ(sigaction(SIGXFSZ, &old_action, nullptr), 0);
  ASSERT_FALSE(written.ok());
  EXPECT_TRUE(absl::StrContains(written.status().message(), "cannot write")) << written.status();
  EXPECT_FALSE(Exists(Dir() + "/s-00000000000c.ckpt.tmp"));
  absl::StatusOr<SessionCheckpoint> read = (*dir)->Read("s-00000000000c.ckpt");
  ASSERT_TRUE(read.ok()) << read.status();
  ExpectSame(small, *read);

  // The directory gone (an unmounted or deleted volume): an error, no crash.
  ASSERT_EQ(std::system(absl::StrCat("rm -rf '", Dir(), "'").c_str()), 0);
  written = (*dir)->Write(small);
  ASSERT_FALSE(written.ok());
  EXPECT_TRUE(absl::StrContains(written.status().message(), "cannot create")) << written.status();
}

}  // namespace
}  // namespace eddy::store
