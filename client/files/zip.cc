#include "client/files/zip.h"

#include <zlib.h>

#include <ctime>

#include "absl/strings/str_cat.h"
#include "client/files/little_endian.h"

namespace eddy::files {
namespace {

constexpr uint32_t kLocalHeaderSignature = 0x04034b50;
constexpr uint32_t kCentralHeaderSignature = 0x02014b50;
constexpr uint32_t kZip64EndSignature = 0x06064b50;
constexpr uint32_t kZip64LocatorSignature = 0x07064b50;
constexpr uint32_t kEndSignature = 0x06054b50;
constexpr uint16_t kZip64ExtraId = 0x0001;
constexpr uint32_t kMax32 = 0xffffffff;
constexpr uint16_t kMax16 = 0xffff;
// "Version needed to extract": 2.0 for stored entries, 4.5 with ZIP64.
constexpr uint16_t kVersion20 = 20, kVersion45 = 45;
// The local header's CRC-32 field, from the header's start.
constexpr uint64_t kLocalCrcOffset = 14;

}  // namespace

ZipWriter::ZipWriter(std::string path, Options options)
    : path_(std::move(path)), options_(options) {
  // MS-DOS time and date of now (APPNOTE 4.4.6), local time as zip tools do.
  const std::time_t now = std::time(nullptr);
  std::tm tm = {};
  localtime_r(&now, &tm);
  dos_time_ = static_cast<uint16_t>((tm.tm_hour << 11) | (tm.tm_min << 5) | (tm.tm_sec / 2));
  const int year = tm.tm_year + 1900 < 1980 ? 0 : tm.tm_year + 1900 - 1980;
  dos_date_ = static_cast<uint16_t>((year << 9) | ((tm.tm_mon + 1) << 5) | tm.tm_mday);
}

absl::StatusOr<std::unique_ptr<ZipWriter>> ZipWriter::Create(const std::string& path,
                                                             Options options) {
  std::unique_ptr<ZipWriter> zip(new ZipWriter(path, options));
  zip->file_.open(path, std::ios::binary | std::ios::trunc);
  if (!zip->file_)
    return absl::UnavailableError(absl::StrCat("cannot open ", path, " for writing"));
  return zip;
}

absl::Status ZipWriter::WriteError() const {
  return absl::UnavailableError(absl::StrCat("cannot write ", path_));
}

absl::Status ZipWriter::BeginEntry(const std::string& name, uint64_t size) {
  if (open_) return absl::FailedPreconditionError("a zip entry is already open");
  Entry e;
  e.name = name;
  e.size = size;
  e.offset = position_;
  e.zip64 = options_.force_zip64 || size >= kMax32 || position_ >= kMax32;
  // Local file header (APPNOTE 4.3.7); the CRC is patched by EndEntry.
  std::string h;
  PutLe<uint32_t>(&h, kLocalHeaderSignature);
  PutLe<uint16_t>(&h, e.zip64 ? kVersion45 : kVersion20);
  PutLe<uint16_t>(&h, 0);  // flags
  PutLe<uint16_t>(&h, 0);  // method: stored
  PutLe<uint16_t>(&h, dos_time_);
  PutLe<uint16_t>(&h, dos_date_);
  PutLe<uint32_t>(&h, 0);  // CRC-32, patched
  const uint32_t size32 = e.zip64 ? kMax32 : static_cast<uint32_t>(size);
  PutLe<uint32_t>(&h, size32);  // compressed size
  PutLe<uint32_t>(&h, size32);  // uncompressed size
  PutLe<uint16_t>(&h, static_cast<uint16_t>(name.size()));
  PutLe<uint16_t>(&h, e.zip64 ? 20 : 0);  // extra field length
  h += name;
  if (e.zip64) {
    // The local ZIP64 extra holds both sizes (APPNOTE 4.5.3).
    PutLe<uint16_t>(&h, kZip64ExtraId);
    PutLe<uint16_t>(&h, 16);
    PutLe<uint64_t>(&h, size);
    PutLe<uint64_t>(&h, size);
  }
  file_.write(h.data(), static_cast<std::streamsize>(h.size()));
  position_ += h.size();
  entries_.push_back(std::move(e));
  open_ = true;
  written_ = 0;
  return file_ ? absl::OkStatus() : WriteError();
}

absl::Status ZipWriter::Write(const char* data, size_t n) {
  if (!open_) return absl::FailedPreconditionError("no zip entry is open");
  Entry& e = entries_.back();
  if (n > e.size - written_) {
    return absl::FailedPreconditionError(
        absl::StrCat("zip entry ", e.name, " was declared ", e.size, " bytes; got more"));
  }
  // crc32 takes a uInt length: feed it at most 1 GiB at a time.
  for (size_t done = 0; done < n;) {
    const size_t part = std::min<size_t>(n - done, size_t{1} << 30);
    e.crc = static_cast<uint32_t>(
        crc32(e.crc, reinterpret_cast<const Bytef*>(data + done), static_cast<uInt>(part)));
    done += part;
  }
  file_.write(data, static_cast<std::streamsize>(n));
  written_ += n;
  position_ += n;
  return file_ ? absl::OkStatus() : WriteError();
}

absl::Status ZipWriter::EndEntry() {
  if (!open_) return absl::FailedPreconditionError("no zip entry is open");
  const Entry& e = entries_.back();
  if (written_ != e.size) {
    return absl::FailedPreconditionError(
        absl::StrCat("zip entry ", e.name, " was declared ", e.size, " bytes; got ", written_));
  }
  std::string crc;
  PutLe<uint32_t>(&crc, e.crc);
  file_.seekp(static_cast<std::streamoff>(e.offset + kLocalCrcOffset));
  file_.write(crc.data(), 4);
  file_.seekp(static_cast<std::streamoff>(position_));
  open_ = false;
  return file_ ? absl::OkStatus() : WriteError();
}

absl::Status ZipWriter::Finish() {
  if (open_) return absl::FailedPreconditionError("a zip entry is still open");
  // Central directory file headers (APPNOTE 4.3.12).
  const uint64_t directory_offset = position_;
  std::string d;
  for (const Entry& e : entries_) {
    PutLe<uint32_t>(&d, kCentralHeaderSignature);
    PutLe<uint16_t>(&d, e.zip64 ? kVersion45 : kVersion20);  // made by: MS-DOS, this version
    PutLe<uint16_t>(&d, e.zip64 ? kVersion45 : kVersion20);  // needed to extract
    PutLe<uint16_t>(&d, 0);                                  // flags
    PutLe<uint16_t>(&d, 0);                                  // stored
    PutLe<uint16_t>(&d, dos_time_);
    PutLe<uint16_t>(&d, dos_date_);
    PutLe<uint32_t>(&d, e.crc);
    const uint32_t size32 = e.zip64 ? kMax32 : static_cast<uint32_t>(e.size);
    PutLe<uint32_t>(&d, size32);
    PutLe<uint32_t>(&d, size32);
    PutLe<uint16_t>(&d, static_cast<uint16_t>(e.name.size()));
    PutLe<uint16_t>(&d, e.zip64 ? 28 : 0);  // extra field length
    PutLe<uint16_t>(&d, 0);                 // comment length
    PutLe<uint16_t>(&d, 0);                 // disk number start
    PutLe<uint16_t>(&d, 0);                 // internal attributes
    PutLe<uint32_t>(&d, 0);                 // external attributes
    PutLe<uint32_t>(&d, e.zip64 ? kMax32 : static_cast<uint32_t>(e.offset));
    d += e.name;
    if (e.zip64) {
      // Every field set to 0xffffffff above, in the order of APPNOTE 4.5.3.
      PutLe<uint16_t>(&d, kZip64ExtraId);
      PutLe<uint16_t>(&d, 24);
      PutLe<uint64_t>(&d, e.size);
      PutLe<uint64_t>(&d, e.size);
      PutLe<uint64_t>(&d, e.offset);
    }
  }
  const uint64_t directory_size = d.size();
  const uint64_t count = entries_.size();
  const bool zip64_end = options_.force_zip64 || count >= kMax16 || directory_size >= kMax32 ||
                         directory_offset >= kMax32;
  if (zip64_end) {
    // ZIP64 end of central directory record (4.3.14) and locator (4.3.15).
    const uint64_t record_offset = directory_offset + directory_size;
    PutLe<uint32_t>(&d, kZip64EndSignature);
    PutLe<uint64_t>(&d, 44);  // size of the rest of this record
    PutLe<uint16_t>(&d, kVersion45);
    PutLe<uint16_t>(&d, kVersion45);
    PutLe<uint32_t>(&d, 0);  // this disk
    PutLe<uint32_t>(&d, 0);  // the directory's disk
    PutLe<uint64_t>(&d, count);
    PutLe<uint64_t>(&d, count);
    PutLe<uint64_t>(&d, directory_size);
    PutLe<uint64_t>(&d, directory_offset);
    PutLe<uint32_t>(&d, kZip64LocatorSignature);
    PutLe<uint32_t>(&d, 0);
    PutLe<uint64_t>(&d, record_offset);
    PutLe<uint32_t>(&d, 1);  // disks
  }
  // End of central directory record (4.3.16).
  PutLe<uint32_t>(&d, kEndSignature);
  PutLe<uint16_t>(&d, 0);
  PutLe<uint16_t>(&d, 0);
  const uint16_t count16 = zip64_end ? kMax16 : static_cast<uint16_t>(count);
  PutLe<uint16_t>(&d, count16);
  PutLe<uint16_t>(&d, count16);
  PutLe<uint32_t>(&d, zip64_end ? kMax32 : static_cast<uint32_t>(directory_size));
  PutLe<uint32_t>(&d, zip64_end ? kMax32 : static_cast<uint32_t>(directory_offset));
  PutLe<uint16_t>(&d, 0);  // comment length
  file_.write(d.data(), static_cast<std::streamsize>(d.size()));
  position_ += d.size();
  file_.close();
  return file_.fail() ? WriteError() : absl::OkStatus();
}

}  // namespace eddy::files
