// ParticleSystem: particles advanced through a velocity field, in 2D or 3D,
// over float or double, stored as structure of arrays.
//
// Dynamics:
//   kAdvection: x' = u(x, t)                    (tracers; first-order methods)
//   kInertial:  x'' = (u(x, t) − v) / τ + g     (drag toward the flow plus
//               gravity; the force depends on v, so leapfrog is refused)
//
// Stepping works on index ranges: StepRange(field, begin, end) advances
// particles [begin, end) from time() to time() + dt and touches nothing
// else, so disjoint ranges may run on different threads at once and any
// split gives bit-identical results. After every range of a step has run,
// call FinishStep() once.
//
// Example:
//   ParticleParams p;                              // 4096 tracers, RK4
//   EDDY_RETURN_IF_ERROR(ValidateParticleParams(p, 3));
//   ParticleSystem<float, 3> sys(p, field);
//   sys.StepRange(field, 0, sys.size(), &stats);
//   sys.FinishStep();

#ifndef EDDY_SERVER_SIM_PARTICLES_H_
#define EDDY_SERVER_SIM_PARTICLES_H_

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "server/field/field.h"
#include "server/integrate/integrators.h"
#include "server/integrate/vecn.h"
#include "server/sim/emitters.h"
#include "server/util/check.h"

namespace eddy {

enum class Dynamics { kAdvection, kInertial };
enum class DomainPolicy { kNone, kPeriodic, kRespawn };

absl::string_view DynamicsName(Dynamics d);          // "advection", "inertial"
absl::string_view DomainPolicyName(DomainPolicy d);  // "none", "periodic", "respawn"

constexpr int64_t kMaxParticlesPerSystem = 100'000'000;

struct ParticleParams {
  int64_t count = 4096;  // number of particles, [1, kMaxParticlesPerSystem]
  EmitterParams emitter;
  Dynamics dynamics = Dynamics::kAdvection;
  double response_time = 0.1;                 // τ (inertial), seconds, (0, 1e6]
  std::array<double, 3> gravity = {0, 0, 0};  // g (inertial), world units/s^2
  Integrator integrator = Integrator::kRk4;
  double dt = 0.01;  // step, seconds, (0, 1e3]
  DomainPolicy domain = DomainPolicy::kPeriodic;
  // The domain box for kPeriodic and kRespawn (and the snapshot bounds);
  // min < max on every used axis.
  std::array<double, 3> domain_min = {-2, -2, -2};
  std::array<double, 3> domain_max = {2, 2, 2};
  double lifetime = 0;   // seconds; > 0: respawn at the emitter at this age; [0, 1e9]
  NewtonOptions newton;  // the implicit methods (backward Euler, implicit midpoint)
};

// OK; INVALID_ARGUMENT naming the field, value and range; or
// FAILED_PRECONDITION when the integrator does not fit the dynamics
// (leapfrog with the velocity-dependent inertial force, or a second-order
// method for first-order advection).
absl::Status ValidateParticleParams(const ParticleParams& params, int dimension,
                                    const std::string& prefix = "particles.");

// Counters of one StepRange call (sum them over ranges in any order).
struct StepStats {
  int64_t force_evaluations = 0;  // field velocity (or Jacobian) evaluations
  int64_t newton_failures = 0;    // implicit steps whose Newton iteration did not converge
  int64_t respawned = 0;          // particles re-emitted (domain, lifetime, non-finite)

  StepStats& operator+=(const StepStats& o) {
    force_evaluations += o.force_evaluations;
    newton_failures += o.newton_failures;
    respawned += o.respawned;
    return *this;
  }
};

namespace particles_internal {

// Up to kBlock points in SoA form: the state type the explicit steppers run
// on when advecting a block of tracers, so each stage is one VelocityBatch
// call. Arithmetic is elementwise, so every particle gets exactly the
// operations it would get alone.
template <typename T, int D>
struct PointBlock {
  static constexpr int kBlock = 128;
  int n = 0;
  std::array<std::array<T, kBlock>, D> x;

  friend PointBlock operator+(PointBlock a, const PointBlock& b) {
    for (int k = 0; k < D; ++k)
      for (int i = 0; i < a.n; ++i) a.x[k][i] += b.x[k][i];
    return a;
  }
  friend PointBlock operator*(T s, PointBlock a) {
    for (int k = 0; k < D; ++k)
      for (int i = 0; i < a.n; ++i) a.x[k][i] *= s;
    return a;
  }
};

}  // namespace particles_internal

template <typename T, int D>
class ParticleSystem {
 public:
  using Field = VelocityField<T, D>;
  using V = VecN<T, D>;

  // True for a start position that must not be used (inside an obstacle).
  using BlockedFn = std::function<bool(const glm::dvec3& x)>;
  static constexpr int kMaxEmitAttempts = 32;

  // Emits every particle (generation 0). Inertial particles start with the
  // flow velocity u(x, 0). If `blocked` is set, a particle whose emitted
  // position is blocked is drawn again (deterministically: attempt a of
  // generation g uses the emitter stream of generation g + a * 2^32), up
  // to kMaxEmitAttempts times; the grid emitter is never re-drawn.
  // REQUIRES: ValidateParticleParams(params, D).ok().
  ParticleSystem(const ParticleParams& params, const Field& field, BlockedFn blocked = nullptr)
      : params_(params), blocked_(std::move(blocked)) {
    EDDY_DCHECK(ValidateParticleParams(params, D).ok());
    const size_t n = static_cast<size_t>(params.count);
    for (int k = 0; k < D; ++k) {
      pos_[k].resize(n);
      if (inertial()) vel_[k].resize(n);
    }
    age_.assign(n, T(0));
    generation_.assign(n, 0);
    for (size_t i = 0; i < n; ++i) Emit(field, i, T(0));
  }

  size_t size() const { return age_.size(); }
  int64_t step() const { return step_; }
  double time() const { return time_; }
  const ParticleParams& params() const { return params_; }
  bool inertial() const { return params_.dynamics == Dynamics::kInertial; }

  // Position axis k of every particle (size() entries).
  const std::vector<T>& positions(int k) const { return pos_[k]; }
  // Velocity axis k (inertial only; empty for advection: use the field).
  const std::vector<T>& velocities(int k) const { return vel_[k]; }
  const std::vector<uint32_t>& generations() const { return generation_; }
  // Age of every particle (seconds since its emission; counted only with a
  // lifetime).
  const std::vector<T>& ages() const { return age_; }

  // Replaces the whole dynamic state, as read back from positions(),
  // velocities(), ages(), generations(), step() and time() of a system with
  // the same params: the system then continues bit-identically.
  // REQUIRES: every array has size() entries (velocities: inertial only,
  // otherwise empty).
  void Restore(int64_t step, double time, std::array<std::vector<T>, D> pos,
               std::array<std::vector<T>, D> vel, std::vector<T> age,
               std::vector<uint32_t> generation) {
    for (int k = 0; k < D; ++k) {
      EDDY_DCHECK_EQ(pos[k].size(), size());
      EDDY_DCHECK_EQ(vel[k].size(), inertial() ? size() : 0u);
    }
    EDDY_DCHECK_EQ(age.size(), size());
    EDDY_DCHECK_EQ(generation.size(), size());
    pos_ = std::move(pos);
    vel_ = std::move(vel);
    age_ = std::move(age);
    generation_ = std::move(generation);
    step_ = step;
    time_ = time;
  }

  // Changes the step for the following steps. REQUIRES: dt in (0, 1e3].
  void set_dt(double dt) {
    EDDY_DCHECK(dt > 0 && dt <= 1e3);
    params_.dt = dt;
  }
  // Replaces the test for blocked start positions (for later respawns).
  void set_blocked(BlockedFn blocked) { blocked_ = std::move(blocked); }

  // Advances particles [begin, end) from time() to time() + dt.
  // REQUIRES: begin <= end <= size(); no other call touches [begin, end)
  // concurrently; FinishStep() has been called for the previous step.
  void StepRange(const Field& field, size_t begin, size_t end, StepStats* stats) {
    EDDY_DCHECK_LE(begin, end);
    EDDY_DCHECK_LE(end, size());
    StepStats s;
    if (inertial()) {
      if (GetIntegratorInfo(params_.integrator).stepping == Stepping::kImplicit) {
        for (size_t i = begin; i < end; ++i) StepInertial(field, i, &s);
      } else {
        for (size_t b = begin; b < end; b += Block::kBlock) {
          StepInertialBlock(field, b, std::min(end, b + Block::kBlock), &s);
        }
      }
    } else {
      switch (GetIntegratorInfo(params_.integrator).stepping) {
        case Stepping::kImplicit:
          for (size_t i = begin; i < end; ++i) StepImplicitAdvection(field, i, &s);
          break;
        case Stepping::kExplicit:
          for (size_t b = begin; b < end; b += Block::kBlock) {
            StepExplicitBlock(field, b, std::min(end, b + Block::kBlock), &s);
          }
          break;
      }
    }
    const T t1 = static_cast<T>(time_ + params_.dt);
    for (size_t i = begin; i < end; ++i) ApplyDomain(field, i, t1, &s);
    if (stats != nullptr) *stats += s;
  }

  // Ends a step: time() += dt, step() += 1. Call once per step, after every
  // StepRange of that step.
  void FinishStep() {
    time_ += params_.dt;
    ++step_;
  }

  // FNV-1a over the bit patterns of every position, velocity and
  // generation, in index order: equal hashes mean identical states.
  uint64_t StateHash() const {
    uint64_t h = 0xcbf29ce484222325ull;
    auto mix = [&h](const void* data, size_t bytes) {
      const unsigned char* p = static_cast<const unsigned char*>(data);
      for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
    };
    for (int k = 0; k < D; ++k) {
      mix(pos_[k].data(), pos_[k].size() * sizeof(T));
      mix(vel_[k].data(), vel_[k].size() * sizeof(T));
    }
    mix(generation_.data(), generation_.size() * sizeof(uint32_t));
    mix(&step_, sizeof(step_));
    return h;
  }

 private:
  using Block = particles_internal::PointBlock<T, D>;

  V Position(size_t i) const {
    V x;
    for (int k = 0; k < D; ++k) x[k] = pos_[k][i];
    return x;
  }
  void SetPosition(size_t i, const V& x) {
    for (int k = 0; k < D; ++k) pos_[k][i] = x[k];
  }
  static glm::vec<D, T> ToGlm(const V& x) {
    glm::vec<D, T> g;
    for (int k = 0; k < D; ++k) g[k] = x[k];
    return g;
  }
  static V FromGlm(const glm::vec<D, T>& g) {
    V x;
    for (int k = 0; k < D; ++k) x[k] = g[k];
    return x;
  }

  // Copies D arrays of n values from `from` at `begin` into rows[0..D-1] of
  // a block, and back.
  static void LoadRows(const std::array<std::vector<T>, D>& from, size_t begin, int n,
                       std::array<T, Block::kBlock>* rows) {
    for (int k = 0; k < D; ++k) std::memcpy(rows[k].data(), &from[k][begin], n * sizeof(T));
  }
  static void StoreRows(const std::array<T, Block::kBlock>* rows, size_t begin, int n,
                        std::array<std::vector<T>, D>* to) {
    for (int k = 0; k < D; ++k) std::memcpy(&(*to)[k][begin], rows[k].data(), n * sizeof(T));
  }

  // The field's velocity at a block's points: one VelocityBatch.
  static Block BlockVelocity(const Field& field, const Block& b, T t) {
    Block out;
    out.n = b.n;
    ConstSoaView<T, D> in;
    SoaView<T, D> res;
    in.size = res.size = static_cast<size_t>(b.n);
    for (int k = 0; k < D; ++k) {
      in.axis[k] = b.x[k].data();
      res.axis[k] = out.x[k].data();
    }
    field.VelocityBatch(in, t, res);
    return out;
  }

  // Explicit first-order methods on a block of tracers, one VelocityBatch
  // per stage. REQUIRES (by ValidateParticleParams, checked in
  // StepExplicit): IsExplicitFirstOrder(integrator).
  void StepExplicitBlock(const Field& field, size_t begin, size_t end, StepStats* s) {
    Block y;
    y.n = static_cast<int>(end - begin);
    LoadRows(pos_, begin, y.n, y.x.data());
    auto f = [&field](T t, const Block& b) { return BlockVelocity(field, b, t); };
    const Block y1 =
        StepExplicit(params_.integrator, f, static_cast<T>(time_), y, static_cast<T>(params_.dt));
    StoreRows(y1.x.data(), begin, y.n, &pos_);
    s->force_evaluations += static_cast<int64_t>(y.n) * ForceEvaluationsPerStep(params_.integrator);
  }

  // Implicit methods (backward Euler, implicit midpoint), one tracer at a
  // time: Newton needs the tracer's own Jacobian.
  void StepImplicitAdvection(const Field& field, size_t i, StepStats* s) {
    auto f = [&field](T t, const V& x) { return FromGlm(field.Velocity(ToGlm(x), t)); };
    auto jac = [&field](T t, const V& x) {
      typename Field::Mat j;
      field.VelocityJacobian(ToGlm(x), t, &j);
      MatN<T, D> m;
      for (int r = 0; r < D; ++r)
        for (int c = 0; c < D; ++c) m(r, c) = j[c][r];
      return m;
    };
    NewtonReport report;
    const V x1 = StepFirstOrder(params_.integrator, f, jac, static_cast<T>(time_), Position(i),
                                static_cast<T>(params_.dt), params_.newton, &report);
    SetPosition(i, x1);
    s->force_evaluations += report.function_evaluations;
    if (!report.converged) ++s->newton_failures;
  }

  // Inertial particles by an explicit method on a block of them, one
  // VelocityBatch per evaluation of the drag a = (u(x, t) - v) / τ + g. Per
  // particle the operations are StepInertial's (StepSecondOrder's), so the
  // results are the same bits, whatever the blocks.
  // REQUIRES: the integrator is explicit.
  void StepInertialBlock(const Field& field, size_t begin, size_t end, StepStats* s) {
    using Phase = particles_internal::PointBlock<T, 2 * D>;  // (x, v)
    const T inv_tau = static_cast<T>(1 / params_.response_time);
    T g[D];
    for (int k = 0; k < D; ++k) g[k] = static_cast<T>(params_.gravity[k]);
    const int n = static_cast<int>(end - begin);
    // a at positions xb and velocities vb.
    auto accel = [&](const Block& xb, const T* const* vb, T t) {
      Block u = BlockVelocity(field, xb, t);
      for (int k = 0; k < D; ++k) {
        for (int i = 0; i < u.n; ++i) {
          u.x[k][i] = (u.x[k][i] - vb[k][i]) * inv_tau + g[k];
        }
      }
      return u;
    };
    const T t = static_cast<T>(time_), h = static_cast<T>(params_.dt);
    int evaluations = 0;
    switch (params_.integrator) {
      case Integrator::kSymplecticEuler: {
        Block x, v;
        x.n = v.n = n;
        LoadRows(pos_, begin, n, x.x.data());
        LoadRows(vel_, begin, n, v.x.data());
        auto a = [&](const Block& xx, const Block& vv, T tt) {
          const T* vb[D];
          for (int k = 0; k < D; ++k) vb[k] = vv.x[k].data();
          return accel(xx, vb, tt);
        };
        StepSymplecticEuler(a, t, &x, &v, h);
        StoreRows(x.x.data(), begin, n, &pos_);
        StoreRows(v.x.data(), begin, n, &vel_);
        evaluations = 1;
        break;
      }
      case Integrator::kForwardEuler:
      case Integrator::kMidpoint:
      case Integrator::kRk4: {
        // The first-order system y = (x, v), y' = (v, a(x, v, t)).
        Phase y;
        y.n = n;
        LoadRows(pos_, begin, n, y.x.data());
        LoadRows(vel_, begin, n, y.x.data() + D);
        auto f = [&](T tt, const Phase& yy) {
          Block xb;
          xb.n = yy.n;
          const T* vb[D];
          for (int k = 0; k < D; ++k) {
            xb.x[k] = yy.x[k];
            vb[k] = yy.x[D + k].data();
          }
          const Block a = accel(xb, vb, tt);
          Phase dy;
          dy.n = yy.n;
          for (int k = 0; k < D; ++k) {
            dy.x[k] = yy.x[D + k];
            dy.x[D + k] = a.x[k];
          }
          return dy;
        };
        const Phase y1 = StepExplicit(params_.integrator, f, t, y, h);
        StoreRows(y1.x.data(), begin, n, &pos_);
        StoreRows(y1.x.data() + D, begin, n, &vel_);
        evaluations = ForceEvaluationsPerStep(params_.integrator);
        break;
      }
      case Integrator::kBackwardEuler:     // implicit: StepInertial
      case Integrator::kImplicitMidpoint:  // implicit: StepInertial
      case Integrator::kLeapfrog:          // refused: the drag depends on v
        EDDY_DCHECK(false);
        break;
    }
    s->force_evaluations += static_cast<int64_t>(n) * evaluations;
  }

  void StepInertial(const Field& field, size_t i, StepStats* s) {
    const T inv_tau = static_cast<T>(1 / params_.response_time);
    V g;
    for (int k = 0; k < D; ++k) g[k] = static_cast<T>(params_.gravity[k]);
    auto a = [&](const V& x, const V& v, T t) {
      return (FromGlm(field.Velocity(ToGlm(x), t)) - v) * inv_tau + g;
    };
    auto da = [&](const V& x, const V& /*v*/, T t, MatN<T, D>* da_dx, MatN<T, D>* da_dv) {
      typename Field::Mat j;
      field.VelocityJacobian(ToGlm(x), t, &j);
      *da_dv = MatN<T, D>::Zero();
      for (int r = 0; r < D; ++r) {
        for (int c = 0; c < D; ++c) (*da_dx)(r, c) = j[c][r] * inv_tau;
        (*da_dv)(r, r) = -inv_tau;
      }
    };
    V x = Position(i), v;
    for (int k = 0; k < D; ++k) v[k] = vel_[k][i];
    NewtonReport report;
    StepSecondOrder<T, D>(params_.integrator, a, da, static_cast<T>(time_), &x, &v,
                          static_cast<T>(params_.dt), params_.newton, &report);
    SetPosition(i, x);
    for (int k = 0; k < D; ++k) vel_[k][i] = v[k];
    s->force_evaluations += report.function_evaluations;
    if (!report.converged) ++s->newton_failures;
  }

  // Periodic wrap, respawn outside the domain, lifetime, and non-finite
  // positions (an unstable integration) always respawn.
  void ApplyDomain(const Field& field, size_t i, T t1, StepStats* s) {
    bool respawn = false;
    for (int k = 0; k < D; ++k) {
      if (!std::isfinite(pos_[k][i]) || (inertial() && !std::isfinite(vel_[k][i]))) respawn = true;
    }
    if (params_.lifetime > 0) {
      age_[i] += static_cast<T>(params_.dt);
      if (age_[i] >= static_cast<T>(params_.lifetime)) respawn = true;
    }
    if (!respawn && params_.domain != DomainPolicy::kNone) {
      for (int k = 0; k < D; ++k) {
        const T lo = static_cast<T>(params_.domain_min[k]);
        const T hi = static_cast<T>(params_.domain_max[k]);
        T& x = pos_[k][i];
        if (x >= lo && x < hi) continue;
        if (params_.domain == DomainPolicy::kRespawn) {
          respawn = true;
          break;
        }
        const T len = hi - lo;
        x = lo + (x - lo - len * std::floor((x - lo) / len));
        if (!(x >= lo && x < hi)) x = lo;  // rounding at the upper edge
      }
    }
    if (respawn) {
      ++generation_[i];
      age_[i] = T(0);
      Emit(field, i, t1);
      ++s->respawned;
    }
  }

  void Emit(const Field& field, size_t i, T t) {
    const uint64_t count = static_cast<uint64_t>(size());
    glm::dvec3 x = EmitPosition(params_.emitter, D, i, generation_[i], count);
    if (blocked_ && params_.emitter.kind != EmitterKind::kGrid) {
      for (uint64_t attempt = 1; attempt < kMaxEmitAttempts && blocked_(x); ++attempt) {
        x = EmitPosition(params_.emitter, D, i, generation_[i] + (attempt << 32), count);
      }
    }
    glm::vec<D, T> g;
    for (int k = 0; k < D; ++k) {
      g[k] = static_cast<T>(x[k]);
      pos_[k][i] = g[k];
    }
    if (inertial()) {
      const glm::vec<D, T> u = field.Velocity(g, t);
      for (int k = 0; k < D; ++k) vel_[k][i] = u[k];
    }
  }

  ParticleParams params_;
  BlockedFn blocked_;
  std::array<std::vector<T>, D> pos_;
  std::array<std::vector<T>, D> vel_;
  std::vector<T> age_;
  std::vector<uint32_t> generation_;
  int64_t step_ = 0;
  double time_ = 0;
};

}  // namespace eddy

#endif  // EDDY_SERVER_SIM_PARTICLES_H_
