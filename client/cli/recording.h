// Snapshot decoding and recordings of WatchSession streams.
//
// A recording is one of three formats, chosen by the file's extension:
//
//   .ndjson  one Snapshot per line as protobuf JSON (bytes fields base64).
//   .csv     a header line, then one row per particle per snapshot:
//              sequence,step,time,particle,x,y,z[,vx,vy,vz][,speed]
//            where particle is the session's particle index (i * stride).
//   .bin     compact binary, all little-endian:
//              file header, 16 bytes: magic "EDDYREC1", uint32 version (1),
//                uint32 reserved (0);
//              then one record per snapshot:
//                uint32 record_bytes (bytes that follow in this record)
//                uint64 sequence, int64 step, float64 time, uint64 skipped,
//                uint64 total_particles, uint64 stride,
//                uint32 dimension, uint32 particle_count,
//                uint32 encoding (1 float32, 2 quantized16),
//                uint32 flags (bit 0: velocities, bit 1: speed),
//                float64 bounds[6] (min x, y, z, max x, y, z),
//                float64 velocity_scale, float64 max_speed   (128 bytes so far)
//                positions: particle_count * 3 * (4 or 2) bytes
//                velocities (flag bit 0): the same size again
//                speed (flag bit 1): particle_count * (4 or 2) bytes
//            Element encodings are those of the Snapshot message (see
//            sessions.proto): float32, or uint16 q mapping to
//            lo + q / 65535 * (hi - lo) over the snapshot bounds (positions),
//            [-velocity_scale, velocity_scale] (velocities) or [0, max_speed].

#ifndef EDDY_CLIENT_CLI_RECORDING_H_
#define EDDY_CLIENT_CLI_RECORDING_H_

#include <cstdint>
#include <fstream>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/cli/snapshot_files.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::cli {

// Decoded particle data of one snapshot: xyz triples (float), optional
// velocity triples and speeds. Empty vectors when a part is absent.
struct DecodedSnapshot {
  std::vector<float> positions;
  std::vector<float> velocities;
  std::vector<float> speed;
};
// DATA_LOSS if a bytes field has the wrong size for particle_count.
absl::StatusOr<DecodedSnapshot> DecodeSnapshot(const v1::Snapshot& snapshot);

enum class RecordingFormat { kNdjson, kCsv, kBinary };
// From the extension: .ndjson/.jsonl, .csv, .bin; false otherwise.
bool RecordingFormatFor(const std::string& path, RecordingFormat* format);

class RecordingWriter : public SnapshotWriter {
 public:
  // Opens (truncates) `path`; the format follows its extension.
  static absl::StatusOr<std::unique_ptr<RecordingWriter>> Open(const std::string& path);

  absl::Status Write(const v1::Snapshot& snapshot) override;
  absl::Status Close() override;
  std::string WrittenTo() const override { return path_; }

 private:
  RecordingWriter(std::string path, RecordingFormat format);

  std::string path_;
  RecordingFormat format_;
  std::ofstream file_;
  bool csv_header_written_ = false;
};

// What a recording holds per snapshot (enough to check and replay it).
struct RecordedSnapshot {
  uint64_t sequence = 0;
  int64_t step = 0;
  double time = 0;
  uint32_t particle_count = 0;
  std::vector<float> positions;  // xyz triples
};

// Reads a recording of any of the three formats back. DATA_LOSS names the
// path and the record or line that is corrupt.
absl::StatusOr<std::vector<RecordedSnapshot>> ReadRecording(const std::string& path);
// The same from a seekable stream in `format`; `path` names it in errors.
absl::StatusOr<std::vector<RecordedSnapshot>> ReadRecording(std::istream& in,
                                                            RecordingFormat format,
                                                            const std::string& path);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_RECORDING_H_
