#include "client/files/npz.h"

#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "client/files/atomic_file.h"

namespace eddy::files {
namespace {

uint64_t ElementCount(const std::vector<uint64_t>& shape) {
  uint64_t n = 1;
  for (uint64_t d : shape) n *= d;
  return n;
}

// The directory part of `path` ("." for a bare name) and its last part.
void SplitPath(const std::string& path, std::string* directory, std::string* base) {
  const size_t slash = path.rfind('/');
  *directory = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  *base = slash == std::string::npos ? path : path.substr(slash + 1);
}

// Writes one .npy entry: its header, then `size` data bytes from `in`.
absl::Status CopyEntry(ZipWriter& zip, const std::string& name, const std::string& header,
                       std::istream* in, const std::string& bytes, uint64_t size) {
  if (absl::Status s = zip.BeginEntry(name + ".npy", header.size() + size); !s.ok()) return s;
  if (absl::Status s = zip.Write(header.data(), header.size()); !s.ok()) return s;
  if (in == nullptr) {
    if (absl::Status s = zip.Write(bytes.data(), bytes.size()); !s.ok()) return s;
  } else {
    std::vector<char> buffer(1 << 20);
    for (uint64_t left = size; left > 0;) {
      const size_t part = static_cast<size_t>(std::min<uint64_t>(left, buffer.size()));
      if (!in->read(buffer.data(), static_cast<std::streamsize>(part))) {
        return absl::UnavailableError(absl::StrCat("cannot read back the rows of ", name));
      }
      if (absl::Status s = zip.Write(buffer.data(), part); !s.ok()) return s;
      left -= part;
    }
  }
  return zip.EndEntry();
}

}  // namespace

absl::Status WriteNpy(const std::string& path, const NpyArray& array) {
  return WriteFileAtomically(path, NpyHeader(array.dtype, array.shape) + array.bytes);
}

absl::Status WriteNpz(const std::string& path, const std::vector<NpyArray>& arrays,
                      ZipWriter::Options options) {
  if (absl::Status s = CheckNotDirectory(path); !s.ok()) return s;
  const std::string temporary = TemporaryPath(path);
  absl::StatusOr<std::unique_ptr<ZipWriter>> zip = ZipWriter::Create(temporary, options);
  if (!zip.ok()) return zip.status();
  absl::Status s;
  for (const NpyArray& a : arrays) {
    s = CopyEntry(**zip, a.name, NpyHeader(a.dtype, a.shape), nullptr, a.bytes, a.bytes.size());
    if (!s.ok()) break;
  }
  if (s.ok()) s = (*zip)->Finish();
  if (!s.ok()) {
    std::remove(temporary.c_str());
    return s;
  }
  return RenameOver(temporary, path);
}

NpzWriter::NpzWriter(std::string path, std::string directory, ZipWriter::Options options)
    : path_(std::move(path)), directory_(std::move(directory)), options_(options) {}

absl::StatusOr<std::unique_ptr<NpzWriter>> NpzWriter::Create(const std::string& path,
                                                             ZipWriter::Options options) {
  if (absl::Status s = CheckNotDirectory(path); !s.ok()) return s;
  std::string directory, base;
  SplitPath(path, &directory, &base);
  std::string pattern = absl::StrCat(directory, "/.", base, ".XXXXXX");
  if (mkdtemp(pattern.data()) == nullptr) {
    return absl::UnavailableError(absl::StrCat("cannot write ", path, ": ", std::strerror(errno)));
  }
  return std::unique_ptr<NpzWriter>(new NpzWriter(path, pattern, options));
}

NpzWriter::~NpzWriter() { RemoveTemporaries(); }

void NpzWriter::RemoveTemporaries() {
  if (directory_.empty()) return;
  for (Array& a : arrays_) {
    a.rows_file.reset();
    std::remove(a.rows_path.c_str());
  }
  std::remove(absl::StrCat(directory_, "/archive.npz").c_str());
  rmdir(directory_.c_str());
  directory_.clear();
}

absl::Status NpzWriter::DeclareArray(const std::string& name, NpyDtype dtype,
                                     const std::vector<uint64_t>& row_shape) {
  if (index_.count(name) != 0) {
    return absl::FailedPreconditionError(absl::StrCat("array ", name, " is declared twice"));
  }
  Array a;
  a.name = name;
  a.dtype = dtype;
  a.row_shape = row_shape;
  a.row_bytes = ElementCount(row_shape) * NpyElementBytes(dtype);
  a.rows_path = absl::StrCat(directory_, "/", name, ".rows");
  a.rows_file = std::make_unique<std::ofstream>(a.rows_path, std::ios::binary | std::ios::trunc);
  if (!*a.rows_file) {
    return absl::UnavailableError(absl::StrCat("cannot write ", a.rows_path));
  }
  index_[name] = arrays_.size();
  arrays_.push_back(std::move(a));
  return absl::OkStatus();
}

absl::Status NpzWriter::AppendRow(const std::string& name, const std::string& bytes) {
  auto it = index_.find(name);
  if (it == index_.end()) {
    return absl::FailedPreconditionError(absl::StrCat("array ", name, " is not declared"));
  }
  Array& a = arrays_[it->second];
  if (bytes.size() != a.row_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("a row of ", name, " is ", a.row_bytes, " bytes; got ", bytes.size()));
  }
  a.rows_file->write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!*a.rows_file) return absl::UnavailableError(absl::StrCat("cannot write ", a.rows_path));
  ++a.rows;
  return absl::OkStatus();
}

uint64_t NpzWriter::Rows(const std::string& name) const {
  auto it = index_.find(name);
  return it == index_.end() ? 0 : arrays_[it->second].rows;
}

absl::Status NpzWriter::Close() {
  const std::string archive = absl::StrCat(directory_, "/archive.npz");
  absl::StatusOr<std::unique_ptr<ZipWriter>> zip = ZipWriter::Create(archive, options_);
  absl::Status s = zip.status();
  for (size_t k = 0; s.ok() && k < arrays_.size(); ++k) {
    Array& a = arrays_[k];
    a.rows_file->close();
    if (a.rows_file->fail()) {
      s = absl::UnavailableError(absl::StrCat("cannot write ", a.rows_path));
      break;
    }
    std::vector<uint64_t> shape = {a.rows};
    shape.insert(shape.end(), a.row_shape.begin(), a.row_shape.end());
    std::ifstream in(a.rows_path, std::ios::binary);
    s = CopyEntry(**zip, a.name, NpyHeader(a.dtype, shape), &in, "", a.rows * a.row_bytes);
  }
  if (s.ok()) s = (*zip)->Finish();
  if (s.ok()) s = RenameOver(archive, path_);
  RemoveTemporaries();
  return s;
}

}  // namespace eddy::files
