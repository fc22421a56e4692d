#include "server/service/read_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace eddy::service {
namespace {

absl::Status ErrnoStatus(int error, const std::string& what, const std::string& path) {
  const std::string message =
      absl::StrCat(what, ": cannot read ", path, ": ", std::strerror(error));
  switch (error) {
    case ENOENT:
    case ENOTDIR:
      return absl::NotFoundError(message);
    case EACCES:
    case EPERM:
      return absl::PermissionDeniedError(message);
    default:
      return absl::InternalError(message);
  }
}

}  // namespace

absl::StatusOr<std::string> ReadSmallFile(const std::string& what, const std::string& path,
                                          size_t max_bytes) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (file == nullptr) return ErrnoStatus(errno, what, path);
  std::string content;
  char buffer[4096];
  while (true) {
    const size_t n = std::fread(buffer, 1, sizeof buffer, file.get());
    content.append(buffer, n);
    if (content.size() > max_bytes) {
      return absl::FailedPreconditionError(
          absl::StrCat(what, ": cannot read ", path, ": larger than ", max_bytes, " bytes"));
    }
    if (n < sizeof buffer) break;
  }
  if (std::ferror(file.get())) return ErrnoStatus(errno, what, path);
  return content;
}

}  // namespace eddy::service
