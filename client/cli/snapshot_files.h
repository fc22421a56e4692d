// What `eddy watch --out FILE` writes, chosen by FILE's extension from one
// table (kSnapshotFormats in snapshot_files.cc), which also makes the help
// text and the error for an unknown extension:
//
//   .ndjson .csv .bin  recordings (recording.h), read back by ReadRecording;
//   .pvd   a ParaView collection: FILE.pvd names one VTK XML PolyData file
//          per snapshot, STEM/STEM_000000.vtp, ... (STEM = FILE without
//          .pvd), each written whole and renamed into place, and the .pvd
//          rewritten the same way after every snapshot, so an interrupted
//          watch leaves a valid collection of what arrived;
//   .npz   a NumPy archive of stacked frames (positions (frames, n, 3)
//          float32, ...), assembled when the watch ends (npz.h); every
//          frame must have the first frame's particle count;
//   .ply   one snapshot as a binary PLY point cloud (--frames 1 implied).
//
// Example:
//   const SnapshotFormat* format = SnapshotFormatFor("run.pvd");
//   absl::StatusOr<std::unique_ptr<SnapshotWriter>> w = format->open("run.pvd");
//   for (each snapshot) (*w)->Write(snapshot);
//   (*w)->Close();

#ifndef EDDY_CLIENT_CLI_SNAPSHOT_FILES_H_
#define EDDY_CLIENT_CLI_SNAPSHOT_FILES_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::cli {

// Writes a stream of snapshots to files.
class SnapshotWriter {
 public:
  virtual ~SnapshotWriter() = default;
  // Adds one (whole, joined) snapshot. After an error the writer takes no
  // more snapshots; Close() still leaves what was written valid.
  virtual absl::Status Write(const v1::Snapshot& snapshot) = 0;
  // Finishes the files. REQUIRES: called once.
  virtual absl::Status Close() = 0;
  // What was written, for the summary: "run.pvd (12 snapshots in run/)".
  virtual std::string WrittenTo() const = 0;
};

struct SnapshotFormat {
  const char* extension;  // lowercase, without the dot
  const char* help;       // for --help: lines after "  .ext     ", indented 11
  // 0: any number of snapshots; 1: exactly one (--frames 1 is implied).
  int64_t max_frames;
  absl::StatusOr<std::unique_ptr<SnapshotWriter>> (*open)(const std::string& path);
};

// The format for `path`'s extension, or nullptr.
const SnapshotFormat* SnapshotFormatFor(const std::string& path);
// ".ndjson, .csv, .bin, .pvd, .npz or .ply".
std::string SnapshotExtensionList();
// "  .ndjson  one Snapshot per line ..." for every format, lines joined by
// newlines (no final one).
std::string SnapshotFormatsHelp();

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_SNAPSHOT_FILES_H_
