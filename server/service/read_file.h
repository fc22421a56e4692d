// Reading the small files eddyd is pointed at (certificates, keys, token
// tables) in one piece, with errors that name the file.

#ifndef EDDY_SERVER_SERVICE_READ_FILE_H_
#define EDDY_SERVER_SERVICE_READ_FILE_H_

#include <cstddef>
#include <string>

#include "absl/status/statusor.h"

namespace eddy::service {

// The whole content of `path`. NOT_FOUND / PERMISSION_DENIED / INTERNAL
// "WHAT: cannot read PATH: <strerror>" when it cannot be opened or read
// (`what` says what the file is for, e.g. "TLS key"), and
// FAILED_PRECONDITION when it holds more than `max_bytes` (a key or a token
// table is a few kilobytes; a larger file is a mistake, not a secret).
absl::StatusOr<std::string> ReadSmallFile(const std::string& what, const std::string& path,
                                          size_t max_bytes = 1 << 20);

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_READ_FILE_H_
