// ServerLimits: the configured limits of one eddyd (each is an eddyd flag).
// A request over a limit fails with RESOURCE_EXHAUSTED naming the limit, the
// requested amount and the flag that raises it.

#ifndef EDDY_SERVER_SERVICE_LIMITS_H_
#define EDDY_SERVER_SERVICE_LIMITS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace eddy::service {

struct ServerLimits {
  int max_sessions = 64;                     // --max_sessions
  int64_t max_particles = 2'000'000;         // --max_particles (per session)
  int max_viewers = 256;                     // --max_viewers (per session)
  int max_total_viewers = 2048;              // --max_total_viewers (all sessions)
  int64_t max_samples = 4'194'304;           // --max_samples (per sampling/LIC request)
  int64_t max_lic_steps = 16'777'216;        // --max_lic_steps (per RenderLic)
  int64_t max_study_steps = 50'000'000;      // --max_study_steps (per study)
  int max_message_bytes = 64 * 1024 * 1024;  // --max_message_bytes (send and receive)
};

// RESOURCE_EXHAUSTED: "<what> = <value> exceeds the limit <limit> (eddyd --<flag>)".
inline absl::Status LimitExceeded(absl::string_view what, int64_t value, int64_t limit,
                                  absl::string_view flag) {
  return absl::ResourceExhaustedError(
      absl::StrCat(what, " = ", value, " exceeds the limit ", limit, " (eddyd --", flag, ")"));
}

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_LIMITS_H_
