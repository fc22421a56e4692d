// Simulation: one session's pure state — a velocity field plus a particle
// system — behind a precision- and dimension-free interface, so that the
// service layer can schedule, step and snapshot any session the same way.
//
// Not thread-safe as a whole; the contract of StepRange/FinishStep is that
// of ParticleSystem (disjoint ranges may run concurrently within one step;
// SetField/SetDt/Copy* only between steps).
//
// Example:
//   SimulationConfig c;                      // 3D curl noise, 4096 tracers, RK4
//   c.field.terms.push_back(FieldTerm::CurlNoise({}));
//   EDDY_RETURN_IF_ERROR(ValidateSimulationConfig(c));
//   std::unique_ptr<Simulation> sim = Simulation::Create(c);
//   sim->Step();

#ifndef EDDY_SERVER_SIM_SIMULATION_H_
#define EDDY_SERVER_SIM_SIMULATION_H_

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "server/field/field_params.h"
#include "server/sim/density.h"
#include "server/sim/particles.h"

namespace eddy {

enum class Precision { kFloat, kDouble };

absl::string_view PrecisionName(Precision p);  // "float", "double"

struct SimulationConfig {
  FieldParams field;  // its dimension is the simulation's
  ParticleParams particles;
  Precision precision = Precision::kFloat;
};

// Validates every part (names like "field.terms[0].curl.fbm.octaves",
// "particles.dt", "precision").
absl::Status ValidateSimulationConfig(const SimulationConfig& config);

// The config of a request that sets nothing: DefaultFieldParams(3) and the
// defaults of ParticleParams (4096 tracers in the box [-1, 1]^3, RK4,
// dt = 0.01 s, periodic domain [-2, 2]^3) in float precision.
SimulationConfig DefaultSimulationConfig();

// A simulation's dynamic state: with its config, everything that makes a
// continuation bit-identical (checkpoints, server/store). Each array holds
// `count` raw values of the simulation's precision (4 or 8 bytes each, the
// bit patterns in memory order): positions and velocities per axis (axes
// 0..dimension-1; velocities only for inertial particles) and ages;
// generations are the respawn counters.
struct SimState {
  int64_t step = 0;
  double time = 0;  // exact: the sum of the dt of every step taken
  int dimension = 3;
  Precision precision = Precision::kFloat;
  bool inertial = false;
  int64_t count = 0;
  std::array<std::vector<unsigned char>, 3> positions;
  std::array<std::vector<unsigned char>, 3> velocities;
  std::vector<unsigned char> ages;
  std::vector<uint32_t> generations;

  size_t element_bytes() const { return precision == Precision::kDouble ? 8 : 4; }
};

class Simulation {
 public:
  // REQUIRES: ValidateSimulationConfig(config).ok().
  static std::unique_ptr<Simulation> Create(const SimulationConfig& config);

  virtual ~Simulation() = default;

  const SimulationConfig& config() const { return config_; }
  int dimension() const { return config_.field.dimension; }
  virtual size_t size() const = 0;
  virtual int64_t step() const = 0;
  virtual double time() const = 0;

  // See ParticleSystem::StepRange / FinishStep.
  virtual void StepRange(size_t begin, size_t end, StepStats* stats) = 0;
  virtual void FinishStep() = 0;

  // One whole step on the calling thread.
  void Step(StepStats* stats = nullptr) {
    StepRange(0, size(), stats);
    FinishStep();
  }

  virtual uint64_t StateHash() const = 0;

  // The density CV of the particles over the grid of the domain box
  // (density.h: 64^2 cells in 2D, 16^3 in 3D), between steps. *counts is
  // scratch, reused across calls (it holds the per-cell counts on return).
  virtual double DensityCv(std::vector<uint32_t>* counts) const = 0;

  // Copies the dynamic state into *out (between steps).
  virtual void SaveState(SimState* out) const = 0;
  // Replaces the dynamic state with one saved by a simulation of the same
  // config (between steps). INVALID_ARGUMENT, changing nothing, if its
  // dimension, precision, dynamics, count or array sizes do not fit, or if
  // step < 0 or time is not finite.
  virtual absl::Status RestoreState(const SimState& state) = 0;

  // The particles a copy selects: 0, stride, 2 stride, ... at most
  // max_count of them. REQUIRES: stride >= 1.
  size_t SelectedCount(size_t stride, size_t max_count) const {
    const size_t n = size();
    return n == 0 ? 0 : std::min(max_count, (n - 1) / stride + 1);
  }

  // Writes 3 floats per selected particle (z = 0 in 2D) to
  // out[0, 3 SelectedCount(stride, max_count)). Velocities are the stored
  // ones for inertial particles and u(x, t) for tracers.
  // REQUIRES: stride >= 1.
  virtual void WritePositions(size_t stride, size_t max_count, float* out) const = 0;
  virtual void WriteVelocities(size_t stride, size_t max_count, float* out) const = 0;

  // The same, appended to *xyz.
  void CopyPositions(size_t stride, size_t max_count, std::vector<float>* xyz) const {
    WritePositions(stride, max_count, Grow(stride, max_count, xyz));
  }
  void CopyVelocities(size_t stride, size_t max_count, std::vector<float>* xyz) const {
    WriteVelocities(stride, max_count, Grow(stride, max_count, xyz));
  }

  // Replace the field from the next step on. REQUIRES: the new config's
  // field validated and of the same dimension.
  virtual void SetField(const FieldParams& field) = 0;
  // REQUIRES: dt validated.
  virtual void SetDt(double dt) = 0;

 protected:
  explicit Simulation(const SimulationConfig& config) : config_(config) {}
  SimulationConfig config_;

 private:
  // Extends *xyz by the selection's floats; returns where they go.
  float* Grow(size_t stride, size_t max_count, std::vector<float>* xyz) const {
    const size_t base = xyz->size();
    xyz->resize(base + 3 * SelectedCount(stride, max_count));
    return xyz->data() + base;
  }
};

}  // namespace eddy

#endif  // EDDY_SERVER_SIM_SIMULATION_H_
