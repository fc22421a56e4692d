#include "server/service/log.h"

#include <cstdio>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace eddy::service {

void LogLine(absl::string_view message) {
  static absl::Mutex mu(absl::kConstInit);
  const std::string line = absl::StrFormat(
      "%s eddyd: %s\n", absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(), absl::UTCTimeZone()),
      message);
  absl::MutexLock lock(&mu);
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

}  // namespace eddy::service
