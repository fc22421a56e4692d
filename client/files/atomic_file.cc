#include "client/files/atomic_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "absl/strings/str_cat.h"

namespace eddy::files {

std::string TemporaryPath(const std::string& path) { return absl::StrCat(path, ".tmp", getpid()); }

absl::Status CheckNotDirectory(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    return absl::FailedPreconditionError(absl::StrCat("cannot write ", path, ": is a directory"));
  }
  return absl::OkStatus();
}

absl::Status RenameOver(const std::string& from, const std::string& to) {
  if (absl::Status s = CheckNotDirectory(to); !s.ok()) {
    std::remove(from.c_str());
    return s;
  }
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    const int error = errno;
    std::remove(from.c_str());
    return absl::UnavailableError(absl::StrCat("cannot write ", to, ": ", std::strerror(error)));
  }
  return absl::OkStatus();
}

absl::Status WriteFileAtomically(const std::string& path, const std::string& bytes) {
  if (absl::Status s = CheckNotDirectory(path); !s.ok()) return s;
  const std::string temporary = TemporaryPath(path);
  std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
  if (!out) {
    return absl::UnavailableError(absl::StrCat("cannot write ", path, ": ", std::strerror(errno)));
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (out.fail()) {
    std::remove(temporary.c_str());
    return absl::UnavailableError(absl::StrCat("cannot write ", path));
  }
  return RenameOver(temporary, path);
}

}  // namespace eddy::files
