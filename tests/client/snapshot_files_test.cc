// eddy watch's --out table (client/cli/snapshot_files.h): what each
// extension opens, and the .npz's fixed particle count.

#include "client/cli/snapshot_files.h"

#include <cstdio>
#include <string>

#include "gtest/gtest.h"
#include "tests/client/test_files.h"

namespace eddy::cli {
namespace {

using ::eddy::testing::ReadFile;
using ::eddy::testing::TempPath;

v1::Snapshot Snapshot(uint64_t sequence, uint32_t n) {
  v1::Snapshot s;
  s.set_sequence(sequence);
  s.set_step(10 * sequence);
  s.set_time(0.1 * sequence);
  s.set_stride(1);
  s.set_particle_count(n);
  s.set_encoding(v1::ENCODING_FLOAT32);
  s.set_positions(std::string(12 * n, '\0'));
  return s;
}

TEST(SnapshotFormatFor, KnowsEachExtensionOnce) {
  for (const char* path : {"a.ndjson", "a.jsonl", "a.csv", "a.bin", "a.pvd", "a.NPZ", "d/a.ply"}) {
    EXPECT_NE(SnapshotFormatFor(path), nullptr) << path;
  }
  EXPECT_EQ(SnapshotFormatFor("a.vtk"), nullptr);
  EXPECT_EQ(SnapshotFormatFor("a"), nullptr);
  EXPECT_EQ(SnapshotFormatFor("a.ply")->max_frames, 1);
  EXPECT_EQ(SnapshotFormatFor("a.pvd")->max_frames, 0);
  EXPECT_EQ(SnapshotExtensionList(), ".ndjson, .csv, .bin, .pvd, .npz or .ply");
  EXPECT_NE(SnapshotFormatsHelp().find("  .pvd     ParaView collection"), std::string::npos);
}

TEST(NpzSnapshots, AChangedParticleCountStopsTheWatchAndKeepsTheFramesBefore) {
  const std::string path = TempPath("changing.npz");
  std::remove(path.c_str());
  absl::StatusOr<std::unique_ptr<SnapshotWriter>> w = SnapshotFormatFor(path)->open(path);
  ASSERT_TRUE(w.ok()) << w.status();
  ASSERT_TRUE((*w)->Write(Snapshot(1, 4)).ok());
  ASSERT_TRUE((*w)->Write(Snapshot(2, 4)).ok());
  absl::Status changed = (*w)->Write(Snapshot(3, 5));
  EXPECT_EQ(changed.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(changed.message().find("snapshot 3 (sequence 3) has 5 particles where the first had 4"),
            std::string::npos)
      << changed;
  EXPECT_NE(changed.message().find(".pvd"), std::string::npos) << changed;
  ASSERT_TRUE((*w)->Close().ok());
  const std::string npz = ReadFile(path);
  EXPECT_NE(npz.find("'shape': (2, 4, 3)"), std::string::npos) << "positions of 2 frames";
  EXPECT_NE(npz.find("'shape': (2,)"), std::string::npos);
  EXPECT_EQ((*w)->WrittenTo(), path + " (2 frames of 4 particles)");
}

TEST(PvdSnapshots, TheCollectionListsEachSnapshotAsItIsWritten) {
  const std::string path = TempPath("coll.pvd");
  absl::StatusOr<std::unique_ptr<SnapshotWriter>> w = SnapshotFormatFor(path)->open(path);
  ASSERT_TRUE(w.ok()) << w.status();
  ASSERT_TRUE((*w)->Write(Snapshot(1, 3)).ok());
  EXPECT_NE(ReadFile(path).find("file=\"coll/coll_000000.vtp\""), std::string::npos);
  ASSERT_TRUE((*w)->Write(Snapshot(2, 3)).ok());
  const std::string pvd = ReadFile(path);
  EXPECT_NE(
      pvd.find("<DataSet timestep=\"0.2\" group=\"\" part=\"0\" file=\"coll/coll_000001.vtp\"/>"),
      std::string::npos)
      << pvd;
  EXPECT_NE(ReadFile(TempPath("coll/coll_000001.vtp")).find("NumberOfPoints=\"3\""),
            std::string::npos);
  ASSERT_TRUE((*w)->Close().ok());
}

}  // namespace
}  // namespace eddy::cli
