#include "client/common/snapshot_assembler.h"

#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace eddy::client {

uint64_t SnapshotParticles(const v1::Snapshot& s) {
  const uint64_t stride = s.stride() == 0 ? 1 : s.stride();
  return s.total_particles() == 0 ? 0 : (s.total_particles() - 1) / stride + 1;
}

namespace {

// Whether `m` is a further chunk of the snapshot `s` so far: everything but
// the particle range and the byte fields agrees.
bool SameSnapshot(const v1::Snapshot& s, const v1::Snapshot& m) {
  return s.session_id() == m.session_id() && s.sequence() == m.sequence() &&
         s.step() == m.step() && s.time() == m.time() && s.dimension() == m.dimension() &&
         s.total_particles() == m.total_particles() && s.stride() == m.stride() &&
         s.encoding() == m.encoding() && s.velocity_scale() == m.velocity_scale() &&
         s.max_speed() == m.max_speed() &&
         s.bounds().SerializeAsString() == m.bounds().SerializeAsString();
}

}  // namespace

absl::StatusOr<bool> SnapshotAssembler::Add(v1::Snapshot m) {
  const uint64_t whole = SnapshotParticles(m);
  if (!in_progress_) {
    if (m.first_particle() != 0) {
      return absl::DataLossError(absl::StrCat("snapshot ", m.sequence(),
                                              ": its first message starts at particle ",
                                              m.first_particle(), ", not 0"));
    }
    current_ = std::move(m);
    chunks_ = 1;
  } else {
    const uint64_t have = current_.particle_count();
    if (!SameSnapshot(current_, m) || m.first_particle() != have) {
      in_progress_ = false;
      return absl::DataLossError(absl::StrCat(
          "snapshot ", current_.sequence(), " stopped after ", have, " of ",
          SnapshotParticles(current_), " particles: the next message is snapshot ",
          m.sequence(), " from particle ", m.first_particle()));
    }
    current_.mutable_positions()->append(m.positions());
    current_.mutable_velocities()->append(m.velocities());
    current_.mutable_speed()->append(m.speed());
    current_.set_particle_count(current_.particle_count() + m.particle_count());
    current_.set_last_chunk(m.last_chunk());
    ++chunks_;
  }
  const uint64_t have = current_.particle_count();
  if (have > whole) {
    in_progress_ = false;
    return absl::DataLossError(absl::StrCat("snapshot ", current_.sequence(), " has ", have,
                                            " particles, more than its ", whole));
  }
  // A server without chunks sends whole snapshots without last_chunk.
  in_progress_ = !(current_.last_chunk() || (chunks_ == 1 && have == whole));
  if (in_progress_) return false;
  if (have != whole) {
    return absl::DataLossError(absl::StrCat("snapshot ", current_.sequence(),
                                            " ended after ", have, " of ", whole,
                                            " particles"));
  }
  current_.set_first_particle(0);
  current_.set_last_chunk(true);
  return true;
}

}  // namespace eddy::client
