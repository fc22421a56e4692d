// SnapshotAssembler: joins the chunks of a WatchSession stream into whole
// snapshots.
//
// eddyd sends a snapshot larger than the stream's max_message_bytes as
// consecutive Snapshot messages with the same sequence, each carrying the
// particles [first_particle, first_particle + particle_count) and
// last_chunk = true on the final one (sessions.proto). Feed every message
// of one stream, in order, to Add; when it returns true, snapshot() is the
// whole snapshot, as if it had come in one message (first_particle 0,
// particle_count = all, last_chunk true, the byte fields concatenated).
//
//   SnapshotAssembler assembler;
//   while (reader->Read(&message)) {
//     absl::StatusOr<bool> whole = assembler.Add(std::move(message));
//     if (!whole.ok()) return whole.status();   // DATA_LOSS
//     if (*whole) Draw(assembler.snapshot());
//   }

#ifndef EDDY_CLIENT_COMMON_SNAPSHOT_ASSEMBLER_H_
#define EDDY_CLIENT_COMMON_SNAPSHOT_ASSEMBLER_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::client {

// ceil(total_particles / stride): the particles of a whole snapshot.
uint64_t SnapshotParticles(const v1::Snapshot& snapshot);

class SnapshotAssembler {
 public:
  // Takes the next message of the stream. True when it completes a
  // snapshot (then snapshot() holds it until the next Add). DATA_LOSS when
  // the message does not continue the snapshot under way (another
  // sequence or layout, a gap or overlap in the particle range, more
  // particles than the snapshot holds); the partial snapshot is dropped
  // and the next message must start one.
  absl::StatusOr<bool> Add(v1::Snapshot message);

  // The last whole snapshot. REQUIRES: the last Add returned true.
  const v1::Snapshot& snapshot() const { return current_; }
  v1::Snapshot& mutable_snapshot() { return current_; }

  // Chunks of the last whole snapshot (1 when it came in one message).
  int chunks() const { return chunks_; }

 private:
  v1::Snapshot current_;
  bool in_progress_ = false;
  int chunks_ = 0;
};

}  // namespace eddy::client

#endif  // EDDY_CLIENT_COMMON_SNAPSHOT_ASSEMBLER_H_
