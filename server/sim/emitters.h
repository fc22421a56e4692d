// Emitters: where particles start, seeded deterministically.
//
// Particle i of generation g (g counts its respawns) is placed from a
// counter-based stream, SplitMix64(EmitterStreamSeed(seed, i, g)), so its
// position depends only on (emitter, seed, i, g): never on how the system is
// split into chunks or threads, nor on the order particles respawn in.
//
// Shapes (positions in world units; 2D uses x and y):
//   kBox     uniform in the box center ± half_extents
//   kSphere  uniform in the ball of `radius` (the disk in 2D)
//   kDisk    uniform in the disk of `radius` through center, normal to
//            `normal` (3D; in 2D the same as kSphere)
//   kLine    uniform on the segment start..end
//   kGrid    a regular lattice filling the box, cell centres, particle i in
//            row-major order (x fastest); needs the particle count

#ifndef EDDY_SERVER_SIM_EMITTERS_H_
#define EDDY_SERVER_SIM_EMITTERS_H_

#include <array>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "glm/glm.hpp"

namespace eddy {

enum class EmitterKind { kBox, kSphere, kDisk, kLine, kGrid };

// "box", "sphere", "disk", "line", "grid".
absl::string_view EmitterKindName(EmitterKind kind);

struct EmitterParams {
  EmitterKind kind = EmitterKind::kBox;
  std::array<double, 3> center = {0, 0, 0};        // box, sphere, disk, grid
  std::array<double, 3> half_extents = {1, 1, 1};  // box, grid; each [0, 1e6]
  double radius = 1;                               // sphere, disk; [0, 1e6]
  std::array<double, 3> normal = {0, 0, 1};        // disk (3D); non-zero
  std::array<double, 3> start = {-1, 0, 0};        // line
  std::array<double, 3> end = {1, 0, 0};           // line
  uint64_t seed = 1;                               // any value
};

// OK, or INVALID_ARGUMENT naming the field (with `prefix`), value and range.
absl::Status ValidateEmitterParams(const EmitterParams& params, int dimension,
                                   const std::string& prefix = "");

uint64_t EmitterStreamSeed(uint64_t seed, uint64_t index, uint64_t generation);

// The start position of particle `index` (generation `generation`) of a
// system of `count` particles. REQUIRES: validated params, index < count.
glm::dvec3 EmitPosition(const EmitterParams& params, int dimension, uint64_t index,
                        uint64_t generation, uint64_t count);

}  // namespace eddy

#endif  // EDDY_SERVER_SIM_EMITTERS_H_
