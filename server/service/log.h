// One line per notable event, to stderr: "2026-12-13T05:31:02Z eddyd: ...".

#ifndef EDDY_SERVER_SERVICE_LOG_H_
#define EDDY_SERVER_SERVICE_LOG_H_

#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"

namespace eddy::service {

// Thread-safe; lines never interleave.
void LogLine(absl::string_view message);

template <typename... Args>
void LogEvent(const absl::FormatSpec<Args...>& format, const Args&... args) {
  LogLine(absl::StrFormat(format, args...));
}

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_LOG_H_
