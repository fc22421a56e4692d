// ZipWriter: a ZIP archive (PKWARE APPNOTE 6.3.9) of stored, uncompressed
// entries, written in one pass to a file: the entry's size is declared when
// it begins, its CRC-32 (zlib's crc32) is computed while its bytes are
// written and patched into the local header when it ends. ZIP64 extra
// fields (APPNOTE 4.5.3) are written for an entry whose size or offset does
// not fit 32 bits, and the ZIP64 end of central directory record and
// locator (4.3.14, 4.3.15) when the directory's size, offset or entry count
// does not fit; smaller archives are plain ZIP 2.0, which every reader
// takes. NumPy's .npz is such an archive of .npy files.
//
// Example:
//   absl::StatusOr<std::unique_ptr<ZipWriter>> zip = ZipWriter::Create("a.zip");
//   (*zip)->BeginEntry("x.npy", bytes.size());
//   (*zip)->Write(bytes.data(), bytes.size());
//   (*zip)->EndEntry();
//   absl::Status done = (*zip)->Finish();

#ifndef EDDY_CLIENT_FILES_ZIP_H_
#define EDDY_CLIENT_FILES_ZIP_H_

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace eddy::files {

class ZipWriter {
 public:
  struct Options {
    // ZIP64 fields for every entry and the end records even when 32 bits
    // would do (for tests of the ZIP64 layout without 4 GiB files).
    bool force_zip64 = false;
  };

  // Creates (truncates) `path`. UNAVAILABLE if it cannot be opened.
  static absl::StatusOr<std::unique_ptr<ZipWriter>> Create(const std::string& path,
                                                           Options options);
  static absl::StatusOr<std::unique_ptr<ZipWriter>> Create(const std::string& path) {
    return Create(path, Options());
  }

  // Starts a stored entry `name` of exactly `size` bytes.
  // REQUIRES: no entry is open; name is not empty and shorter than 65536.
  absl::Status BeginEntry(const std::string& name, uint64_t size);
  // Appends to the open entry. FAILED_PRECONDITION past its declared size.
  absl::Status Write(const char* data, size_t n);
  // Ends the open entry. FAILED_PRECONDITION if fewer bytes than declared
  // were written.
  absl::Status EndEntry();
  // Writes the central directory and closes the file. UNAVAILABLE on a
  // write error here or earlier. REQUIRES: no entry is open.
  absl::Status Finish();

 private:
  struct Entry {
    std::string name;
    uint64_t size = 0;
    uint64_t offset = 0;  // of its local header
    uint32_t crc = 0;
    bool zip64 = false;
  };

  ZipWriter(std::string path, Options options);
  absl::Status WriteError() const;

  std::string path_;
  Options options_;
  std::ofstream file_;
  uint64_t position_ = 0;  // bytes written so far
  uint16_t dos_time_ = 0, dos_date_ = 0;
  std::vector<Entry> entries_;
  bool open_ = false;     // an entry is open: entries_.back()
  uint64_t written_ = 0;  // of the open entry
};

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_ZIP_H_
