// Checkpoint files from anywhere (a torn disk, another version, a file
// copied in by hand) -> DecodeCheckpoint, the reader eddyd runs at start on
// every file of its state directory. Input: one mode byte, then the file.
// Mode bit 0 reseals the file (recomputes both XXH3 checksums, as a
// well-meaning tool would) so that the fuzzer reaches the section parser
// behind them. Invariants: a rejected file is DATA_LOSS with a message; an
// accepted one re-encodes to exactly its bytes, its arrays have the sizes
// its META announces, and a simulation of that shape restores and steps it.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "server/sim/simulation.h"
#include "server/store/checkpoint.h"
#include "tests/fuzz/fuzz_support.h"
#include "xxhash.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::string file(reinterpret_cast<const char*>(data) + 1, size - 1);
  if ((data[0] & 1) && file.size() >= 64 && file.compare(0, 8, "EDDYCKPT") == 0) {
    const uint64_t payload = XXH3_64bits(file.data() + 64, file.size() - 64);
    std::memcpy(&file[24], &payload, 8);
    const uint64_t header = XXH3_64bits(file.data(), 56);
    std::memcpy(&file[56], &header, 8);
  }
  const absl::StatusOr<eddy::store::SessionCheckpoint> c = eddy::store::DecodeCheckpoint(file);
  if (!c.ok()) {
    FUZZ_CHECK(c.status().code() == absl::StatusCode::kDataLoss);
    FUZZ_CHECK(!c.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(eddy::store::EncodeCheckpoint(*c) == file);
  const eddy::SimState& s = c->state;
  const size_t bytes = static_cast<size_t>(s.count) * s.element_bytes();
  for (int k = 0; k < 3; ++k) {
    FUZZ_CHECK(s.positions[k].size() == (k < s.dimension ? bytes : 0));
    FUZZ_CHECK(s.velocities[k].size() == (k < s.dimension && s.inertial ? bytes : 0));
  }
  FUZZ_CHECK(s.ages.size() == bytes);
  FUZZ_CHECK(s.generations.size() == static_cast<size_t>(s.count));
  if (s.count > 256) return 0;
  // A simulation of the shape the file describes takes the state.
  eddy::SimulationConfig config = eddy::DefaultSimulationConfig();
  config.field = eddy::DefaultFieldParams(s.dimension);
  config.particles.count = s.count;
  config.precision = s.precision;
  if (s.inertial) {
    config.particles.dynamics = eddy::Dynamics::kInertial;
    config.particles.integrator = eddy::Integrator::kSymplecticEuler;
  }
  FUZZ_CHECK(eddy::ValidateSimulationConfig(config).ok());
  const std::unique_ptr<eddy::Simulation> sim = eddy::Simulation::Create(config);
  FUZZ_CHECK(sim->RestoreState(s).ok());
  FUZZ_CHECK(sim->step() == s.step);
  sim->Step();  // any bits: non-finite positions respawn
  return 0;
}
