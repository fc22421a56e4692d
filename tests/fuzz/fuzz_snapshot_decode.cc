// A Snapshot message from anywhere (a server of another version, a
// corrupt recording) -> the clients' DecodeSnapshot: sizes that disagree
// with particle_count are DATA_LOSS; what decodes has the sizes it claims.

#include <cstddef>
#include <cstdint>

#include "client/cli/recording.h"
#include "eddy/v1/sessions.pb.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  eddy::v1::Snapshot snapshot;
  if (!snapshot.ParseFromArray(data, static_cast<int>(size))) return 0;
  const auto decoded = eddy::cli::DecodeSnapshot(snapshot);
  if (!decoded.ok()) {
    FUZZ_CHECK(!decoded.status().message().empty());
    return 0;
  }
  const size_t n = snapshot.particle_count();
  FUZZ_CHECK(decoded->positions.size() == 3 * n);
  FUZZ_CHECK(decoded->velocities.empty() || decoded->velocities.size() == 3 * n);
  FUZZ_CHECK(decoded->speed.empty() || decoded->speed.size() == n);
  return 0;
}
