// Session checkpoints: the file format and its atomic I/O.
//
// A checkpoint is one session's id, its config (opaque here: the service
// layer's encoding) and its dynamic state (sim/simulation.h SimState), from
// which the session continues bit-identically.
//
// File format, version 1 (every integer little-endian):
//
//   header, 64 bytes:
//     0  "EDDYCKPT"           magic
//     8  u32 version          = 1
//     12 u32 header_bytes     = 64
//     16 u64 payload_bytes    bytes after the header (= file size - 64)
//     24 u64 payload_xxh3     XXH3-64 of the payload
//     32 24 bytes             zero (reserved)
//     56 u64 header_xxh3      XXH3-64 of bytes 0..55
//   payload: sections, each
//     u32 tag (four ASCII characters), u32 zero, u64 length, `length`
//     bytes, zero padding to a multiple of 8
//   in this order, each exactly once:
//     IDNT  the session id
//     CONF  the config
//     META  u32 dimension, u32 precision (0 float, 1 double), u32 inertial,
//           u32 element bytes (4 or 8), i64 count, i64 step, f64 time,
//           i64 respawned, i64 newton_failures, u64 snapshots_published
//     POS0, POS1[, POS2]  positions per axis (count elements each)
//     VEL0, VEL1[, VEL2]  velocities per axis (inertial only)
//     AGES  ages (count elements)
//     GENS  generations (count u32)
//
// Reading checks everything (magic, version, both checksums, lengths,
// section order, sizes and zero padding) and says what is wrong; it never
// trusts a length it has not checked against the bytes it holds. A file it
// accepts is exactly what EncodeCheckpoint makes of the decoded checkpoint.
// The format was chosen over a protobuf message because arrays of a
// 100M-particle session exceed protobuf's 2 GB message limit and the layer
// below the service knows no protobuf (DESIGN.md).


#ifndef EDDY_SERVER_STORE_CHECKPOINT_H_
#define EDDY_SERVER_STORE_CHECKPOINT_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/sim/simulation.h"

namespace eddy::store {

inline constexpr uint32_t kCheckpointVersion = 1;
inline constexpr char kCheckpointSuffix[] = ".ckpt";

struct SessionCheckpoint {
  std::string id;
  std::string config;  // opaque to the store
  int64_t respawned = 0;
  int64_t newton_failures = 0;
  uint64_t snapshots_published = 0;
  SimState state;
};

// The whole file's bytes (tests, fuzzing; Write streams them instead).
std::string EncodeCheckpoint(const SessionCheckpoint& checkpoint);
// DATA_LOSS naming what is wrong: not a checkpoint (foreign), another
// version, truncated, trailing bytes, a checksum mismatch (corrupt), a
// missing, misplaced or mis-sized section, or META values out of range.
absl::StatusOr<SessionCheckpoint> DecodeCheckpoint(absl::string_view bytes);

// The file name of a session's checkpoint: the id with '/' (a replica
// prefix) as '@', plus ".ckpt". Ids hold only [A-Za-z0-9.-] and '/' as
// eddyd makes them; other bytes are written as %XX, so the mapping is
// one-to-one.
std::string CheckpointFileName(absl::string_view id);

// A state directory, held by one process at a time.
//
// Layout: DIR/LOCK (flock(2), held while open; holds the holder's pid),
// DIR/<name>.ckpt per session, DIR/<name>.ckpt.tmp while one is written,
// DIR/quarantine/ for files that could not be read.
//
// Thread-safe: calls for different sessions may run concurrently; calls for
// one session must be serialised by the caller.
class CheckpointDir {
 public:
  // Creates DIR and DIR/quarantine if missing and takes the lock.
  // FAILED_PRECONDITION if another process holds it (naming its pid);
  // other errors name the path and errno. Removes stale *.ckpt.tmp files
  // (writes a previous process did not finish; never a checkpoint).
  static absl::StatusOr<std::unique_ptr<CheckpointDir>> Open(const std::string& path);
  ~CheckpointDir();  // releases the lock

  CheckpointDir(const CheckpointDir&) = delete;
  CheckpointDir& operator=(const CheckpointDir&) = delete;

  const std::string& path() const { return path_; }
  // The stale temporary files Open removed (for the log).
  const std::vector<std::string>& removed_temporaries() const { return removed_temporaries_; }

  // The checkpoint files (*.ckpt), by name, sorted.
  absl::StatusOr<std::vector<std::string>> List() const;
  // Reads and checks one; also DATA_LOSS if the id inside does not match
  // the file name (a file copied or renamed by hand).
  absl::StatusOr<SessionCheckpoint> Read(const std::string& name) const;
  // Replaces the session's checkpoint atomically: written to a temporary
  // file, fsync'ed, renamed over the old one, and the directory fsync'ed.
  // On any error (disk full, unwritable dir) the old checkpoint stays and
  // the temporary file is removed. Returns the bytes written.
  absl::StatusOr<int64_t> Write(const SessionCheckpoint& checkpoint);
  // The size of the session's checkpoint file; -1 if there is none.
  int64_t FileBytes(absl::string_view id) const;
  // Deletes the session's checkpoint (OK if there is none).
  absl::Status Remove(absl::string_view id);
  // Moves DIR/name to DIR/quarantine/name (name.1, name.2, ... if taken;
  // never overwrites). Returns the new path.
  absl::StatusOr<std::string> Quarantine(const std::string& name);

 private:
  CheckpointDir(std::string path, int lock_fd) : path_(std::move(path)), lock_fd_(lock_fd) {}
  absl::Status SyncDir() const;

  const std::string path_;
  const int lock_fd_;
  std::vector<std::string> removed_temporaries_;
};

}  // namespace eddy::store

#endif  // EDDY_SERVER_STORE_CHECKPOINT_H_
