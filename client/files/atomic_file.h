// Files that readers never see half-written: written beside their final
// path under a temporary name, then renamed over it (rename(2) is atomic
// within a file system).

#ifndef EDDY_CLIENT_FILES_ATOMIC_FILE_H_
#define EDDY_CLIENT_FILES_ATOMIC_FILE_H_

#include <string>

#include "absl/status/status.h"

namespace eddy::files {

// "<path>.tmp<pid>": the temporary name of `path` while it is written.
std::string TemporaryPath(const std::string& path);

// Replaces `path` by a file of `bytes`: writes TemporaryPath(path), then
// renames it. On failure `path` is untouched, the temporary file removed,
// and the status (UNAVAILABLE; FAILED_PRECONDITION if `path` is a
// directory) names the path and the system's reason.
absl::Status WriteFileAtomically(const std::string& path, const std::string& bytes);

// Renames `from` over `to`, with the errors of WriteFileAtomically; removes
// `from` on failure.
absl::Status RenameOver(const std::string& from, const std::string& to);

// OK unless `path` names an existing directory (FAILED_PRECONDITION).
absl::Status CheckNotDirectory(const std::string& path);

}  // namespace eddy::files

#endif  // EDDY_CLIENT_FILES_ATOMIC_FILE_H_
