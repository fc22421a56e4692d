// Shared by the fuzz targets (tests/fuzz/fuzz_*.cc, libFuzzer).
//
// Every target feeds bytes to the same code path a request takes in eddyd
// (parse, validation and conversion, then the core call when the request
// is valid) under CheapLimits(): eddyd's own limits, set low, so that the
// core runs only on requests that are cheap enough to run thousands of
// times a second. A finding is a crash, a sanitizer report, a failed
// EDDY_DCHECK (fuzz builds enable them) or a failed FUZZ_CHECK below.

#ifndef EDDY_TESTS_FUZZ_FUZZ_SUPPORT_H_
#define EDDY_TESTS_FUZZ_FUZZ_SUPPORT_H_

#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "server/service/limits.h"

// Aborts with the condition's text: a property the target asserts (e.g. a
// valid config's ToProto converts back) does not hold.
#define FUZZ_CHECK(condition)                                                         \
  do {                                                                                \
    if (!(condition)) {                                                               \
      std::fprintf(stderr, "%s:%d: FUZZ_CHECK failed: %s\n", __FILE__, __LINE__,      \
                   #condition);                                                       \
      std::abort();                                                                   \
    }                                                                                 \
  } while (false)

namespace eddy::fuzz {

inline service::ServerLimits CheapLimits() {
  service::ServerLimits limits;
  limits.max_sessions = 4;
  limits.max_particles = 256;
  limits.max_viewers = 4;
  limits.max_samples = 2048;
  limits.max_lic_steps = 100'000;
  limits.max_study_steps = 100'000;
  return limits;
}

}  // namespace eddy::fuzz

#endif  // EDDY_TESTS_FUZZ_FUZZ_SUPPORT_H_
