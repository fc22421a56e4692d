#include "server/sim/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/field/obstacles.h"
#include "server/util/check.h"
#include "server/util/status.h"

namespace eddy {

absl::string_view PrecisionName(Precision p) {
  return p == Precision::kDouble ? "double" : "float";
}

absl::Status ValidateSimulationConfig(const SimulationConfig& c) {
  EDDY_RETURN_IF_ERROR(ValidateFieldParams(c.field, "field."));
  EDDY_RETURN_IF_ERROR(ValidateParticleParams(c.particles, c.field.dimension, "particles."));
  if (c.precision != Precision::kFloat && c.precision != Precision::kDouble) {
    return absl::InvalidArgumentError(
        absl::StrCat("precision = ", static_cast<int>(c.precision), " is unknown"));
  }
  return absl::OkStatus();
}

SimulationConfig DefaultSimulationConfig() {
  SimulationConfig c;
  c.field = DefaultFieldParams(3);
  return c;
}

namespace {

// Particles never start inside an obstacle of any curl-noise or noise-vector
// term (inside, Bridson's modulation mirrors the flow and the noise vector
// field's ramp reverses it, so they would stay trapped).
template <int D>
typename ParticleSystem<double, D>::BlockedFn InsideObstacles(const FieldParams& field) {
  auto obstacles = std::make_shared<std::vector<Obstacles<double, D>>>();
  for (const FieldTerm& t : field.terms) {
    if (HasNoiseParams(t.kind) && !t.curl.obstacles.shapes.empty()) {
      obstacles->emplace_back(t.curl.obstacles);
    }
  }
  if (obstacles->empty()) return nullptr;
  return [obstacles](const glm::dvec3& x) {
    std::array<double, D> p;
    for (int k = 0; k < D; ++k) p[k] = x[k];
    for (const auto& o : *obstacles) {
      if (o.Distance(p) < 0) return true;
    }
    return false;
  };
}

template <typename T, int D>
class SimulationImpl final : public Simulation {
 public:
  explicit SimulationImpl(const SimulationConfig& config)
      : Simulation(config),
        field_(MakeField<T, D>(config.field)),
        system_(config.particles, *field_, InsideObstacles<D>(config.field)) {}

  size_t size() const override { return system_.size(); }
  int64_t step() const override { return system_.step(); }
  double time() const override { return system_.time(); }
  void StepRange(size_t begin, size_t end, StepStats* stats) override {
    system_.StepRange(*field_, begin, end, stats);
  }
  void FinishStep() override { system_.FinishStep(); }
  uint64_t StateHash() const override { return system_.StateHash(); }

  double DensityCv(std::vector<uint32_t>* counts) const override {
    const ParticleParams& p = config_.particles;
    std::array<const T*, 3> axes = {nullptr, nullptr, nullptr};
    for (int k = 0; k < D; ++k) axes[k] = system_.positions(k).data();
    return ::eddy::DensityCv(DensityGrid::ForBox(D, p.domain_min, p.domain_max), system_.size(),
                             axes, counts);
  }

  void SaveState(SimState* out) const override {
    out->step = system_.step();
    out->time = system_.time();
    out->dimension = D;
    out->precision = config_.precision;
    out->inertial = system_.inertial();
    out->count = static_cast<int64_t>(system_.size());
    for (int k = 0; k < 3; ++k) {
      out->positions[k].clear();
      out->velocities[k].clear();
      if (k < D) {
        CopyBytes(system_.positions(k), &out->positions[k]);
        CopyBytes(system_.velocities(k), &out->velocities[k]);
      }
    }
    CopyBytes(system_.ages(), &out->ages);
    out->generations = system_.generations();
  }

  absl::Status RestoreState(const SimState& state) override {
    const size_t n = system_.size();
    auto mismatch = [](absl::string_view what, auto got, auto want) {
      return absl::InvalidArgumentError(
          absl::StrCat("the saved state's ", what, " is ", got, "; this simulation's is ", want));
    };
    if (state.dimension != D) return mismatch("dimension", state.dimension, D);
    if (state.precision != config_.precision) {
      return mismatch("precision", PrecisionName(state.precision),
                      PrecisionName(config_.precision));
    }
    if (state.inertial != system_.inertial()) {
      return mismatch("dynamics", state.inertial ? "inertial" : "advection",
                      system_.inertial() ? "inertial" : "advection");
    }
    if (state.count != static_cast<int64_t>(n)) return mismatch("particle count", state.count, n);
    if (state.step < 0 || !std::isfinite(state.time)) {
      return absl::InvalidArgumentError(absl::StrCat("the saved state's step ", state.step,
                                                     " or time ", state.time, " is invalid"));
    }
    const size_t bytes = n * sizeof(T);
    for (int k = 0; k < 3; ++k) {
      const size_t pos = k < D ? bytes : 0, vel = k < D && system_.inertial() ? bytes : 0;
      if (state.positions[k].size() != pos || state.velocities[k].size() != vel) {
        return mismatch(absl::StrCat("axis ", k, " array size"),
                        state.positions[k].size() + state.velocities[k].size(), pos + vel);
      }
    }
    if (state.ages.size() != bytes) return mismatch("ages size", state.ages.size(), bytes);
    if (state.generations.size() != n) {
      return mismatch("generations size", state.generations.size(), n);
    }
    std::array<std::vector<T>, D> pos, vel;
    for (int k = 0; k < D; ++k) {
      FromBytes(state.positions[k], &pos[k]);
      FromBytes(state.velocities[k], &vel[k]);
    }
    std::vector<T> age;
    FromBytes(state.ages, &age);
    system_.Restore(state.step, state.time, std::move(pos), std::move(vel), std::move(age),
                    state.generations);
    return absl::OkStatus();
  }

  void WritePositions(size_t stride, size_t max_count, float* out) const override {
    EDDY_DCHECK_GE(stride, 1u);
    Interleave([this](int k) { return system_.positions(k).data(); }, stride, max_count, out);
  }

  void WriteVelocities(size_t stride, size_t max_count, float* out) const override {
    EDDY_DCHECK_GE(stride, 1u);
    if (system_.inertial()) {
      Interleave([this](int k) { return system_.velocities(k).data(); }, stride, max_count, out);
      return;
    }
    const T t = static_cast<T>(system_.time());
    glm::vec<D, T> u(0);
    size_t last = SIZE_MAX;
    Write(stride, max_count, out, [&](size_t i, int k) {
      if (i != last) {
        glm::vec<D, T> x;
        for (int a = 0; a < D; ++a) x[a] = system_.positions(a)[i];
        u = field_->Velocity(x, t);
        last = i;
      }
      return static_cast<float>(u[k]);
    });
  }

  void SetField(const FieldParams& field) override {
    field_ = MakeField<T, D>(field);
    system_.set_blocked(InsideObstacles<D>(field));
    config_.field = field;
  }
  void SetDt(double dt) override {
    system_.set_dt(dt);
    config_.particles.dt = dt;
  }

 private:
  static void CopyBytes(const std::vector<T>& from, std::vector<unsigned char>* to) {
    to->resize(from.size() * sizeof(T));
    if (!from.empty()) std::memcpy(to->data(), from.data(), to->size());
  }
  static void FromBytes(const std::vector<unsigned char>& from, std::vector<T>* to) {
    to->resize(from.size() / sizeof(T));
    if (!to->empty()) std::memcpy(to->data(), from.data(), from.size());
  }

  // Interleaves the selected particles' components of the D arrays
  // array(0), ... into out (z = 0 in 2D). Publications copy every particle
  // (stride 1) with every snapshot: that case is a loop of its own over
  // restrict pointers, which the compiler vectorises
  // (BM_StreamSessionFixedCost/encode:1).
  template <typename Array>
  void Interleave(Array array, size_t stride, size_t max_count, float* __restrict out) const {
    const size_t n = SelectedCount(stride, max_count);
    const T* __restrict x = array(0);
    const T* __restrict y = array(1);
    const T* __restrict z = D == 3 ? array(D - 1) : nullptr;
    auto put = [&](size_t j, size_t i) {
      out[3 * j] = static_cast<float>(x[i]);
      out[3 * j + 1] = static_cast<float>(y[i]);
      out[3 * j + 2] = D == 3 ? static_cast<float>(z[i]) : 0.0f;
    };
    if (stride == 1) {
      for (size_t j = 0; j < n; ++j) put(j, j);
    } else {
      for (size_t j = 0; j < n; ++j) put(j, j * stride);
    }
  }

  // Writes the selected particles' triples (i = 0, stride, ...) to out,
  // each component from get(i, k).
  template <typename Get>
  void Write(size_t stride, size_t max_count, float* out, Get get) const {
    const size_t n = SelectedCount(stride, max_count);
    for (size_t j = 0; j < n; ++j) {
      const size_t i = j * stride;
      for (int k = 0; k < 3; ++k) out[3 * j + k] = k < D ? get(i, k) : 0.0f;
    }
  }

  std::unique_ptr<VelocityField<T, D>> field_;
  ParticleSystem<T, D> system_;
};

}  // namespace

std::unique_ptr<Simulation> Simulation::Create(const SimulationConfig& config) {
  const bool dbl = config.precision == Precision::kDouble;
  if (config.field.dimension == 2) {
    if (dbl) return std::make_unique<SimulationImpl<double, 2>>(config);
    return std::make_unique<SimulationImpl<float, 2>>(config);
  }
  if (dbl) return std::make_unique<SimulationImpl<double, 3>>(config);
  return std::make_unique<SimulationImpl<float, 3>>(config);
}

}  // namespace eddy
