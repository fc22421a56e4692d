// NumPy archives (.npz: a ZIP of .npy entries, as numpy.savez writes
// them, uncompressed) and single .npy files, written atomically.
//
// NpzWriter takes arrays that grow by rows as a stream arrives (a frame at
// a time) without holding them: each array's rows go to a file in a
// temporary directory beside the archive, and Close() assembles the
// archive (ZIP64 when an array reaches 4 GiB; see zip.h) and renames it
// into place. Disk use peaks at twice the data, briefly.
//
// Example:
//   absl::StatusOr<std::unique_ptr<NpzWriter>> npz = NpzWriter::Create("run.npz");
//   (*npz)->DeclareArray("positions", NpyDtype::kFloat32, {n, 3});
//   for (each frame) (*npz)->AppendRow("positions", bytes);
//   absl::Status done = (*npz)->Close();  // positions: (frames, n, 3)

#ifndef EDDY_CLIENT_FILES_NPZ_H_
#define EDDY_CLIENT_FILES_NPZ_H_

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/files/npy.h"
#include "client/files/zip.h"

namespace eddy::files {

// One whole array: `bytes` holds its elements in C order.
struct NpyArray {
  std::string name;  // the entry is name + ".npy"
  NpyDtype dtype = NpyDtype::kFloat64;
  std::vector<uint64_t> shape;
  std::string bytes;
};

// Writes `array` as a .npy file at `path`, atomically (atomic_file.h).
// REQUIRES: bytes.size() is the shape's element count * element size.
absl::Status WriteNpy(const std::string& path, const NpyArray& array);

// Writes `arrays` as a .npz archive at `path`, atomically.
absl::Status WriteNpz(const std::string& path, const std::vector<NpyArray>& arrays,
                      ZipWriter::Options options = {});

class NpzWriter {
 public:
  // Makes the temporary directory beside `path`. FAILED_PRECONDITION if
  // `path` is a directory, UNAVAILABLE if its directory is not writable.
  static absl::StatusOr<std::unique_ptr<NpzWriter>> Create(const std::string& path,
                                                           ZipWriter::Options options = {});
  // Removes the temporary directory; without Close() `path` is untouched.
  ~NpzWriter();

  // Declares an array of rows of `row_shape` (its final shape is (rows,) +
  // row_shape), in the archive in the order declared.
  // REQUIRES: a new name, declared before any row of it is appended.
  absl::Status DeclareArray(const std::string& name, NpyDtype dtype,
                            const std::vector<uint64_t>& row_shape);
  // Appends one row. INVALID_ARGUMENT if `bytes` is not one row's size.
  absl::Status AppendRow(const std::string& name, const std::string& bytes);
  // The rows appended to `name` so far (0 for an undeclared name).
  uint64_t Rows(const std::string& name) const;

  // Assembles the archive and renames it to `path`; then removes the
  // temporary directory. REQUIRES: called once.
  absl::Status Close();

 private:
  struct Array {
    std::string name;
    NpyDtype dtype;
    std::vector<uint64_t> row_shape;
    uint64_t row_bytes = 0;
    uint64_t rows = 0;
    std::string rows_path;
    std::unique_ptr<std::ofstream> rows_file;
  };

  NpzWriter(std::string path, std::string directory, ZipWriter::Options options);
  void RemoveTemporaries();

  std::string path_;
  std::string directory_;  // temporary, beside path_
  ZipWriter::Options options_;
  std::vector<Array> arrays_;
  std::map<std::string, size_t> index_;  // name -> arrays_ index
};

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_NPZ_H_
