// The file writers of client/files at the byte level: .npy headers, the ZIP
// structure of .npz archives (central directory, CRC-32 by zlib, ZIP64),
// the VTK XML and PLY layouts. Reading them with NumPy, VTK and ParaView's
// readers is tests/client/files_test.py's job.

#include <sys/stat.h>
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <regex>

#include "client/files/atomic_file.h"
#include "client/files/npy.h"
#include "client/files/npz.h"
#include "client/files/ply.h"
#include "client/files/vtk_xml.h"
#include "client/files/zip.h"
#include "gtest/gtest.h"
#include "tests/client/test_files.h"

namespace eddy::files {
namespace {

using ::eddy::testing::ReadFile;
using ::eddy::testing::TempPath;

template <typename T>
T Le(const std::string& bytes, size_t at) {
  T value;
  std::memcpy(&value, bytes.data() + at, sizeof(T));
  return value;
}

uint32_t Crc(const std::string& bytes) {
  return static_cast<uint32_t>(
      crc32(0, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

// --- .npy --------------------------------------------------------------------

TEST(NpyHeader, IsMagicVersionLengthAndADictPaddedTo64) {
  const std::string h = NpyHeader(NpyDtype::kFloat32, {7, 5, 3});
  ASSERT_EQ(h.size() % 64, 0u);
  EXPECT_EQ(h.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  EXPECT_EQ(Le<uint16_t>(h, 8), h.size() - 10);
  EXPECT_EQ(h.back(), '\n');
  const std::string dict = h.substr(10);
  EXPECT_EQ(dict.rfind("{'descr': '<f4', 'fortran_order': False, 'shape': (7, 5, 3), }", 0), 0u)
      << dict;
}

TEST(NpyHeader, SpellsAOneAxisShapeAsAPythonOneTupleAndEachDtype) {
  EXPECT_NE(NpyHeader(NpyDtype::kInt64, {4}).find("'descr': '<i8'"), std::string::npos);
  EXPECT_NE(NpyHeader(NpyDtype::kInt64, {4}).find("'shape': (4,)"), std::string::npos);
  EXPECT_NE(NpyHeader(NpyDtype::kUint64, {0}).find("'<u8'"), std::string::npos);
  EXPECT_NE(NpyHeader(NpyDtype::kFloat64, {}).find("'shape': ()"), std::string::npos);
  EXPECT_EQ(NpyElementBytes(NpyDtype::kFloat32), 4);
  EXPECT_EQ(NpyElementBytes(NpyDtype::kFloat64), 8);
}

// --- ZIP ---------------------------------------------------------------------

// One central directory entry, ZIP64 extra fields applied.
struct CentralEntry {
  std::string name;
  uint32_t crc = 0;
  uint64_t compressed = 0, size = 0, offset = 0;
  uint16_t method = 0, version_needed = 0;
};

// Parses an archive's end records and central directory the way APPNOTE
// says readers do; fails the test on a malformed structure.
std::vector<CentralEntry> ReadCentralDirectory(const std::string& zip, bool* zip64_end) {
  std::vector<CentralEntry> entries;
  const size_t end = zip.size() - 22;
  EXPECT_EQ(Le<uint32_t>(zip, end), 0x06054b50u);
  uint64_t count = Le<uint16_t>(zip, end + 10);
  uint64_t offset = Le<uint32_t>(zip, end + 16);
  *zip64_end = offset == 0xffffffff;
  if (*zip64_end) {
    const size_t locator = end - 20;
    EXPECT_EQ(Le<uint32_t>(zip, locator), 0x07064b50u);
    const uint64_t record = Le<uint64_t>(zip, locator + 8);
    EXPECT_EQ(Le<uint32_t>(zip, record), 0x06064b50u);
    EXPECT_EQ(Le<uint64_t>(zip, record + 4), 44u);
    count = Le<uint64_t>(zip, record + 32);
    offset = Le<uint64_t>(zip, record + 48);
  }
  size_t p = offset;
  for (uint64_t k = 0; k < count; ++k) {
    EXPECT_EQ(Le<uint32_t>(zip, p), 0x02014b50u) << "entry " << k;
    CentralEntry e;
    e.version_needed = Le<uint16_t>(zip, p + 6);
    e.method = Le<uint16_t>(zip, p + 10);
    e.crc = Le<uint32_t>(zip, p + 16);
    e.compressed = Le<uint32_t>(zip, p + 20);
    e.size = Le<uint32_t>(zip, p + 24);
    const uint16_t name_length = Le<uint16_t>(zip, p + 28);
    const uint16_t extra_length = Le<uint16_t>(zip, p + 30);
    e.offset = Le<uint32_t>(zip, p + 42);
    e.name = zip.substr(p + 46, name_length);
    size_t x = p + 46 + name_length;
    if (extra_length > 0) {
      EXPECT_EQ(Le<uint16_t>(zip, x), 1u);  // the ZIP64 extra
      x += 4;
      for (uint64_t* field : {&e.size, &e.compressed, &e.offset}) {
        if (*field == 0xffffffff) {
          *field = Le<uint64_t>(zip, x);
          x += 8;
        }
      }
    }
    entries.push_back(e);
    p += 46 + name_length + extra_length + Le<uint16_t>(zip, p + 32);
  }
  return entries;
}

// The data of the entry whose local header is at `e.offset`.
std::string EntryData(const std::string& zip, const CentralEntry& e) {
  EXPECT_EQ(Le<uint32_t>(zip, e.offset), 0x04034b50u);
  EXPECT_EQ(Le<uint32_t>(zip, e.offset + 14), e.crc) << "local CRC of " << e.name;
  const size_t start =
      e.offset + 30 + Le<uint16_t>(zip, e.offset + 26) + Le<uint16_t>(zip, e.offset + 28);
  return zip.substr(start, e.size);
}

void WriteTwoEntries(const std::string& path, ZipWriter::Options options) {
  absl::StatusOr<std::unique_ptr<ZipWriter>> zip = ZipWriter::Create(path, options);
  ASSERT_TRUE(zip.ok()) << zip.status();
  ASSERT_TRUE((*zip)->BeginEntry("a.npy", 11).ok());
  ASSERT_TRUE((*zip)->Write("hello ", 6).ok());
  ASSERT_TRUE((*zip)->Write("world", 5).ok());
  ASSERT_TRUE((*zip)->EndEntry().ok());
  ASSERT_TRUE((*zip)->BeginEntry("b.npy", 0).ok());
  ASSERT_TRUE((*zip)->EndEntry().ok());
  ASSERT_TRUE((*zip)->Finish().ok());
}

TEST(ZipWriter, CentralDirectoryNamesEachStoredEntryWithItsZlibCrcSizeAndOffset) {
  const std::string path = TempPath("two.zip");
  WriteTwoEntries(path, {});
  const std::string zip = ReadFile(path);
  bool zip64_end = true;
  std::vector<CentralEntry> entries = ReadCentralDirectory(zip, &zip64_end);
  EXPECT_FALSE(zip64_end);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].name, "a.npy");
  EXPECT_EQ(entries[0].method, 0);  // stored
  EXPECT_EQ(entries[0].version_needed, 20);
  EXPECT_EQ(entries[0].size, 11u);
  EXPECT_EQ(entries[0].compressed, 11u);
  EXPECT_EQ(entries[0].crc, Crc("hello world"));
  EXPECT_EQ(entries[0].crc, 0x0d4a1185u);  // CRC-32 of "hello world"
  EXPECT_EQ(entries[0].offset, 0u);
  EXPECT_EQ(EntryData(zip, entries[0]), "hello world");
  EXPECT_EQ(entries[1].name, "b.npy");
  EXPECT_EQ(entries[1].crc, 0u);
  EXPECT_EQ(entries[1].offset, 30u + 5 + 11);
}

TEST(ZipWriter, ForcedZip64HasExtraFieldsAndTheZip64EndRecords) {
  const std::string path = TempPath("two64.zip");
  ZipWriter::Options options;
  options.force_zip64 = true;
  WriteTwoEntries(path, options);
  const std::string zip = ReadFile(path);
  bool zip64_end = false;
  std::vector<CentralEntry> entries = ReadCentralDirectory(zip, &zip64_end);
  EXPECT_TRUE(zip64_end);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].version_needed, 45);
  EXPECT_EQ(entries[0].size, 11u);
  EXPECT_EQ(entries[0].compressed, 11u);
  EXPECT_EQ(entries[1].offset, 30u + 5 + 20 + 11);  // the local ZIP64 extra is 20 bytes
  EXPECT_EQ(EntryData(zip, entries[0]), "hello world");
  // The local header's sizes are in its ZIP64 extra, 0xffffffff in place.
  EXPECT_EQ(Le<uint32_t>(zip, 18), 0xffffffffu);
  EXPECT_EQ(Le<uint64_t>(zip, 30 + 5 + 4), 11u);
}

TEST(ZipWriter, RefusesMoreOrFewerBytesThanDeclared) {
  absl::StatusOr<std::unique_ptr<ZipWriter>> zip = ZipWriter::Create(TempPath("short.zip"));
  ASSERT_TRUE(zip.ok());
  ASSERT_TRUE((*zip)->BeginEntry("x", 3).ok());
  EXPECT_EQ((*zip)->Write("abcd", 4).code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE((*zip)->Write("ab", 2).ok());
  EXPECT_EQ((*zip)->EndEntry().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(ZipWriter, AnUnwritablePathIsUnavailable) {
  EXPECT_EQ(ZipWriter::Create("/nonexistent/dir/a.zip").status().code(),
            absl::StatusCode::kUnavailable);
}

// --- .npz --------------------------------------------------------------------

// The .npy entries of an archive by name.
std::map<std::string, std::string> NpzEntries(const std::string& path) {
  const std::string zip = ReadFile(path);
  bool zip64_end;
  std::map<std::string, std::string> out;
  for (const CentralEntry& e : ReadCentralDirectory(zip, &zip64_end)) {
    const std::string data = EntryData(zip, e);
    EXPECT_EQ(Crc(data), e.crc) << e.name;
    out[e.name] = data;
  }
  return out;
}

TEST(NpzWriter, StacksTheRowsOfEachArrayUnderANpyHeaderOfTheirCount) {
  const std::string path = TempPath("rows.npz");
  std::remove(path.c_str());
  absl::StatusOr<std::unique_ptr<NpzWriter>> npz = NpzWriter::Create(path);
  ASSERT_TRUE(npz.ok()) << npz.status();
  ASSERT_TRUE((*npz)->DeclareArray("positions", NpyDtype::kFloat32, {2, 3}).ok());
  ASSERT_TRUE((*npz)->DeclareArray("steps", NpyDtype::kInt64, {}).ok());
  std::string rows;
  for (int64_t frame = 0; frame < 3; ++frame) {
    std::vector<float> xyz(6);
    for (int k = 0; k < 6; ++k) xyz[k] = static_cast<float>(10 * frame + k);
    const std::string row(reinterpret_cast<const char*>(xyz.data()), 24);
    rows += row;
    ASSERT_TRUE((*npz)->AppendRow("positions", row).ok());
    const int64_t step = 100 + frame;
    ASSERT_TRUE(
        (*npz)->AppendRow("steps", std::string(reinterpret_cast<const char*>(&step), 8)).ok());
  }
  EXPECT_EQ((*npz)->AppendRow("steps", "abc").code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ((*npz)->Rows("positions"), 3u);
  struct stat st;
  EXPECT_NE(stat(path.c_str(), &st), 0) << "the archive appears only at Close";
  ASSERT_TRUE((*npz)->Close().ok());

  std::map<std::string, std::string> entries = NpzEntries(path);
  ASSERT_EQ(entries.size(), 2u);
  const std::string positions_header = NpyHeader(NpyDtype::kFloat32, {3, 2, 3});
  EXPECT_EQ(entries["positions.npy"], positions_header + rows);
  const std::string steps = entries["steps.npy"];
  ASSERT_EQ(steps.size(), NpyHeader(NpyDtype::kInt64, {3}).size() + 24);
  EXPECT_NE(steps.find("'shape': (3,)"), std::string::npos);
  EXPECT_EQ(Le<int64_t>(steps, steps.size() - 8), 102);
}

TEST(NpzWriter, WithoutCloseLeavesNoArchiveAndNoTemporaries) {
  const std::string dir = TempPath("npz_abandoned");
  mkdir(dir.c_str(), 0755);
  {
    absl::StatusOr<std::unique_ptr<NpzWriter>> npz = NpzWriter::Create(dir + "/a.npz");
    ASSERT_TRUE(npz.ok());
    ASSERT_TRUE((*npz)->DeclareArray("x", NpyDtype::kFloat64, {}).ok());
    ASSERT_TRUE((*npz)->AppendRow("x", std::string(8, '\0')).ok());
  }
  EXPECT_EQ(rmdir(dir.c_str()), 0) << "the directory should be empty again";
}

TEST(NpzWriter, ADirectoryInTheWayIsAClearError) {
  const std::string dir = TempPath("in_the_way.npz");
  mkdir(dir.c_str(), 0755);
  absl::Status s = NpzWriter::Create(dir).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("is a directory"), std::string::npos) << s;
  EXPECT_EQ(NpzWriter::Create("/nonexistent/dir/a.npz").status().code(),
            absl::StatusCode::kUnavailable);
}

TEST(WriteNpy, IsTheHeaderThenTheBytes) {
  const std::string path = TempPath("v.npy");
  const std::vector<double> v = {1.5, -2, 3};
  ASSERT_TRUE(WriteNpy(path, {"v",
                              NpyDtype::kFloat64,
                              {1, 3},
                              std::string(reinterpret_cast<const char*>(v.data()), 24)})
                  .ok());
  const std::string file = ReadFile(path);
  const std::string header = NpyHeader(NpyDtype::kFloat64, {1, 3});
  ASSERT_EQ(file.size(), header.size() + 24);
  EXPECT_EQ(file.substr(0, header.size()), header);
  EXPECT_EQ(Le<double>(file, header.size()), 1.5);
}

TEST(WriteFileAtomically, KeepsTheOldFileWhenTheDirectoryIsInTheWay) {
  const std::string dir = TempPath("atomic_dir");
  mkdir(dir.c_str(), 0755);
  EXPECT_EQ(WriteFileAtomically(dir, "x").code(), absl::StatusCode::kFailedPrecondition);
  const std::string path = TempPath("atomic.txt");
  ASSERT_TRUE(WriteFileAtomically(path, "one").ok());
  ASSERT_TRUE(WriteFileAtomically(path, "two").ok());
  EXPECT_EQ(ReadFile(path), "two");
  struct stat st;
  EXPECT_NE(stat(TemporaryPath(path).c_str(), &st), 0);
}

// --- VTK XML -----------------------------------------------------------------

// The appended block at `offset` (from the underscore) of a VTK XML file.
std::string AppendedBlock(const std::string& file, uint64_t offset) {
  const size_t underscore = file.find("<AppendedData encoding=\"raw\">");
  EXPECT_NE(underscore, std::string::npos);
  const size_t start = file.find('_', underscore) + 1;
  const uint64_t bytes = Le<uint64_t>(file, start + offset);
  return file.substr(start + offset + 8, bytes);
}

// The offset attribute of the DataArray named `name`.
uint64_t OffsetOf(const std::string& file, const std::string& name) {
  std::smatch m;
  const std::string xml = file.substr(0, file.find("<AppendedData"));
  EXPECT_TRUE(std::regex_search(
      xml, m, std::regex("Name=\"" + name + "\"[^>]*format=\"appended\" offset=\"(\\d+)\"")))
      << name;
  return m.empty() ? 0 : std::stoull(m[1]);
}

TEST(VtkPolyDataFile, HeaderPointsVertsPointDataAndFieldData) {
  const std::vector<float> xyz = {0, 1, 2, 3, 4, 5};
  const std::vector<float> speed = {7, 8};
  const std::string f =
      VtkPolyDataFile(VtkFloat32Array("Points", 3, xyz), {VtkFloat32Array("speed", 1, speed)},
                      {{"step", int64_t{42}}, {"time", 0.25}});
  EXPECT_EQ(f.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" "
                    "byte_order=\"LittleEndian\" header_type=\"UInt64\">",
                    0),
            0u)
      << f.substr(0, 200);
  EXPECT_NE(f.find("<Piece NumberOfPoints=\"2\" NumberOfVerts=\"2\""), std::string::npos);
  EXPECT_NE(f.find("<PointData Scalars=\"speed\">"), std::string::npos);
  EXPECT_NE(f.find("<DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" "
                   "format=\"ascii\">42</DataArray>"),
            std::string::npos);
  EXPECT_NE(f.find("Name=\"time\" NumberOfTuples=\"1\" format=\"ascii\">0.25<"), std::string::npos);
  EXPECT_EQ(AppendedBlock(f, OffsetOf(f, "Points")),
            std::string(reinterpret_cast<const char*>(xyz.data()), 24));
  EXPECT_EQ(AppendedBlock(f, OffsetOf(f, "speed")),
            std::string(reinterpret_cast<const char*>(speed.data()), 8));
  const std::string connectivity = AppendedBlock(f, OffsetOf(f, "connectivity"));
  const std::string offsets = AppendedBlock(f, OffsetOf(f, "offsets"));
  ASSERT_EQ(connectivity.size(), 16u);
  EXPECT_EQ(Le<int64_t>(connectivity, 8), 1);
  EXPECT_EQ(Le<int64_t>(offsets, 0), 1);  // end offsets: vertex i ends at i + 1
  EXPECT_EQ(Le<int64_t>(offsets, 8), 2);
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  EXPECT_EQ(f.substr(f.size() - tail.size()), tail);
}

TEST(VtkImageDataFile, GeometryAndActiveAttributes) {
  VtkImageGeometry g;
  g.counts[0] = 2;
  g.counts[1] = 3;
  g.origin[0] = -1;
  g.spacing[1] = 0.5;
  const std::string f =
      VtkImageDataFile(g,
                       {VtkFloat64Array("velocity", 3, std::vector<double>(18, 1.0)),
                        VtkFloat64Array("jacobian", 9, std::vector<double>(54, 2.0)),
                        VtkFloat64Array("divergence", 1, std::vector<double>(6, 0.0))},
                       {});
  EXPECT_NE(f.find("<ImageData WholeExtent=\"0 1 0 2 0 0\" Origin=\"-1 0 0\" Spacing=\"1 0.5 1\""),
            std::string::npos)
      << f.substr(0, 400);
  EXPECT_NE(f.find("<Piece Extent=\"0 1 0 2 0 0\">"), std::string::npos);
  EXPECT_NE(f.find("<PointData Vectors=\"velocity\" Tensors=\"jacobian\" Scalars=\"divergence\">"),
            std::string::npos);
  EXPECT_NE(f.find("Name=\"jacobian\" NumberOfComponents=\"9\""), std::string::npos);
  EXPECT_EQ(AppendedBlock(f, OffsetOf(f, "jacobian")).size(), 54u * 8);
}

TEST(PvdCollection, OneEscapedDataSetPerStep) {
  const std::string pvd = PvdCollection({{0.5, "run/run_000000.vtp"}, {1, "a&b\".vtp"}});
  EXPECT_NE(pvd.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(
      pvd.find("<DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"run/run_000000.vtp\"/>"),
      std::string::npos);
  EXPECT_NE(pvd.find("file=\"a&amp;b&quot;.vtp\""), std::string::npos);
}

// --- PLY ---------------------------------------------------------------------

TEST(PlyPointCloud, HeaderThenInterleavedLittleEndianVertices) {
  const std::string ply = PlyPointCloud({1, 2, 3, 4, 5, 6}, {7, 8, 9, 10, 11, 12}, {13, 14}, "hi");
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment hi\nelement vertex 2\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float vx\nproperty float vy\nproperty float vz\n"
      "property float speed\nend_header\n";
  ASSERT_EQ(ply.size(), header.size() + 2 * 7 * 4);
  EXPECT_EQ(ply.substr(0, header.size()), header);
  EXPECT_EQ(Le<float>(ply, header.size() + 6 * 4), 13.0f);   // vertex 0's speed
  EXPECT_EQ(Le<float>(ply, header.size() + 7 * 4), 4.0f);    // vertex 1's x
  EXPECT_EQ(Le<float>(ply, header.size() + 10 * 4), 10.0f);  // vertex 1's vx
  const std::string bare = PlyPointCloud({1, 2, 3}, {}, {}, "");
  EXPECT_EQ(bare.find("vx"), std::string::npos);
  EXPECT_EQ(bare.find("comment"), std::string::npos);
}

}  // namespace
}  // namespace eddy::files
