// The CLI's recording readers (`eddy watch --record`, read back by the
// tests and by replays): the first byte picks .ndjson, .csv or .bin, the
// rest is the file. A corrupt file is DATA_LOSS, never a crash or a huge
// allocation; what is read back is consistent (3 coordinates a particle).

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "client/cli/recording.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using eddy::cli::RecordingFormat;
  if (size == 0) return 0;
  const RecordingFormat formats[3] = {RecordingFormat::kNdjson, RecordingFormat::kCsv,
                                      RecordingFormat::kBinary};
  const RecordingFormat format = formats[data[0] % 3];
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  const auto read = eddy::cli::ReadRecording(in, format, "fuzz");
  if (!read.ok()) {
    FUZZ_CHECK(!read.status().message().empty());
    return 0;
  }
  for (const eddy::cli::RecordedSnapshot& r : *read) {
    FUZZ_CHECK(r.positions.size() == 3 * static_cast<size_t>(r.particle_count));
  }
  return 0;
}
