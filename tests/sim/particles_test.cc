#include "server/sim/particles.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "gtest/gtest.h"
#include "server/field/analytic.h"
#include "server/field/field_params.h"
#include "server/sim/simulation.h"

namespace eddy {
namespace {

// f(t, x) and its Jacobian (row-major, J(r, c) = ∂v_r/∂x_c) of a 2D field,
// for stepping one tracer with the integrators directly.
template <typename Field>
auto VelocityOf(const Field& field) {
  return [&field](double t, const VecN<double, 2>& x) {
    const glm::dvec2 u = field.Velocity(glm::dvec2(x[0], x[1]), t);
    return VecN<double, 2>{{u.x, u.y}};
  };
}

template <typename Field>
auto JacobianOf(const Field& field) {
  return [&field](double t, const VecN<double, 2>& x) {
    glm::dmat2 j;
    field.VelocityJacobian(glm::dvec2(x[0], x[1]), t, &j);
    MatN<double, 2> m;
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) m(r, c) = j[c][r];  // glm is column-major
    }
    return m;
  };
}

SimulationConfig CurlConfig(Integrator integrator, Dynamics dynamics, Precision precision) {
  SimulationConfig c = DefaultSimulationConfig();
  c.particles.count = 1001;  // not a multiple of any chunk or block size
  c.particles.integrator = integrator;
  c.particles.dynamics = dynamics;
  c.particles.dt = 0.02;
  c.particles.domain = DomainPolicy::kRespawn;
  c.particles.domain_min = {-1.2, -1.2, -1.2};
  c.particles.domain_max = {1.2, 1.2, 1.2};
  c.particles.lifetime = 0.25;  // respawns happen within the test's steps
  c.precision = precision;
  return c;
}

// Steps `sim` n times, each step split into `chunks` ranges run on that many
// threads; returns the state hash.
uint64_t HashAfter(const SimulationConfig& config, int steps, int chunks) {
  std::unique_ptr<Simulation> sim = Simulation::Create(config);
  const size_t n = sim->size();
  for (int s = 0; s < steps; ++s) {
    std::vector<std::thread> threads;
    std::vector<StepStats> stats(chunks);
    for (int c = 0; c < chunks; ++c) {
      const size_t begin = n * c / chunks, end = n * (c + 1) / chunks;
      threads.emplace_back([&, begin, end, c] { sim->StepRange(begin, end, &stats[c]); });
    }
    for (auto& t : threads) t.join();
    sim->FinishStep();
  }
  return sim->StateHash();
}

TEST(ParticleSystem, StateHashIdenticalFor1_2And8ThreadsEveryIntegrator) {
  struct Case {
    Integrator integrator;
    Dynamics dynamics;
    Precision precision;
  };
  const Case cases[] = {
      {Integrator::kRk4, Dynamics::kAdvection, Precision::kFloat},
      {Integrator::kRk4, Dynamics::kAdvection, Precision::kDouble},
      {Integrator::kForwardEuler, Dynamics::kAdvection, Precision::kFloat},
      {Integrator::kMidpoint, Dynamics::kAdvection, Precision::kFloat},
      {Integrator::kBackwardEuler, Dynamics::kAdvection, Precision::kDouble},
      {Integrator::kImplicitMidpoint, Dynamics::kAdvection, Precision::kFloat},
      {Integrator::kImplicitMidpoint, Dynamics::kInertial, Precision::kDouble},
      {Integrator::kSymplecticEuler, Dynamics::kInertial, Precision::kFloat},
      {Integrator::kRk4, Dynamics::kInertial, Precision::kDouble},
  };
  for (const Case& c : cases) {
    const SimulationConfig config = CurlConfig(c.integrator, c.dynamics, c.precision);
    ASSERT_TRUE(ValidateSimulationConfig(config).ok());
    const uint64_t h1 = HashAfter(config, 20, 1);
    EXPECT_EQ(h1, HashAfter(config, 20, 2)) << IntegratorName(c.integrator);
    EXPECT_EQ(h1, HashAfter(config, 20, 8)) << IntegratorName(c.integrator);
    // The hash really depends on the state: one more step changes it.
    EXPECT_NE(h1, HashAfter(config, 21, 1));
  }
}

TEST(ParticleSystem, RotationFieldKeepsRadiusWithRk4AndGrowsWithEuler) {
  FieldParams field;
  field.dimension = 2;
  field.terms.push_back(FieldTerm::Rotation({0, 0, 0}, 1.0));
  const auto f = MakeField<double, 2>(field);
  ParticleParams p;
  p.count = 64;
  p.emitter.kind = EmitterKind::kLine;
  p.emitter.start = {0.1, 0, 0};
  p.emitter.end = {1, 0, 0};
  p.dt = 2 * M_PI / 100;
  p.integrator = Integrator::kRk4;
  ASSERT_TRUE(ValidateParticleParams(p, 2).ok());
  ParticleSystem<double, 2> rk4(p, *f);
  p.integrator = Integrator::kForwardEuler;
  ParticleSystem<double, 2> euler(p, *f);
  std::vector<double> r0(p.count);
  for (int i = 0; i < p.count; ++i) r0[i] = std::hypot(rk4.positions(0)[i], rk4.positions(1)[i]);
  for (int s = 0; s < 100; ++s) {
    rk4.StepRange(*f, 0, rk4.size(), nullptr);
    rk4.FinishStep();
    euler.StepRange(*f, 0, euler.size(), nullptr);
    euler.FinishStep();
  }
  const double h = p.dt;
  for (int i = 0; i < p.count; ++i) {
    // RK4 on z' = i z multiplies z by R = 1 + ih - h^2/2 - ih^3/6 + h^4/24
    // per step (its stability polynomial), so z_N = r0 R^N exactly.
    const std::complex<double> R(1 - h * h / 2 + h * h * h * h / 24, h - h * h * h / 6);
    const std::complex<double> z = r0[i] * std::pow(R, 100);
    EXPECT_NEAR(rk4.positions(0)[i], z.real(), 1e-13);
    EXPECT_NEAR(rk4.positions(1)[i], z.imag(), 1e-13);
    EXPECT_NEAR(std::abs(z - r0[i]), 0, 1e-6 * r0[i]);  // one lap closes the orbit
    // Forward Euler's radius grows exactly as (1 + h^2)^(N/2).
    const double r = std::hypot(euler.positions(0)[i], euler.positions(1)[i]);
    EXPECT_NEAR(r / r0[i], std::pow(1 + h * h, 50), 1e-12);
  }
  EXPECT_NEAR(rk4.time(), 2 * M_PI, 1e-12);
  EXPECT_EQ(rk4.step(), 100);
}

// Advection dispatches every first-order method from the table to its own
// stepper (blocks of tracers for explicit methods, one tracer at a time for
// implicit ones): each tracer matches StepFirstOrder on its own VecN, and no
// two methods agree (none silently runs as another).
TEST(ParticleSystem, EveryFirstOrderMethodAdvectsAsItsOwnStepper) {
  FieldParams params;
  params.dimension = 2;
  params.terms.push_back(FieldTerm::Rotation({0.2, -0.1, 0}, 1.5));
  const auto field = MakeField<double, 2>(params);
  using V = VecN<double, 2>;
  const auto f = VelocityOf(*field);
  const auto jac = JacobianOf(*field);
  std::vector<double> first_x;  // tracer 0's x after the steps, per method
  for (const IntegratorInfo& info : kIntegrators) {
    if (IsSecondOrderOnly(info.integrator)) continue;
    ParticleParams p;
    p.count = 300;  // more than two blocks
    p.emitter.kind = EmitterKind::kLine;
    p.emitter.start = {0.1, 0, 0};
    p.emitter.end = {1, 0.5, 0};
    p.dt = 0.3;
    p.integrator = info.integrator;
    ASSERT_TRUE(ValidateParticleParams(p, 2).ok()) << info.name;
    ParticleSystem<double, 2> sys(p, *field);
    std::vector<V> expected(sys.size());
    for (size_t i = 0; i < sys.size(); ++i) {
      expected[i] = V{{sys.positions(0)[i], sys.positions(1)[i]}};
    }
    StepStats stats;
    for (int step = 0; step < 5; ++step) {
      sys.StepRange(*field, 0, sys.size(), &stats);
      for (V& x : expected) {
        x = StepFirstOrder(info.integrator, f, jac, sys.time(), x, p.dt, p.newton, nullptr);
      }
      sys.FinishStep();
    }
    for (size_t i = 0; i < sys.size(); ++i) {
      EXPECT_NEAR(sys.positions(0)[i], expected[i][0], 1e-12) << info.name << " " << i;
      EXPECT_NEAR(sys.positions(1)[i], expected[i][1], 1e-12) << info.name << " " << i;
    }
    if (!IsImplicit(info.integrator)) {
      EXPECT_EQ(stats.force_evaluations, 5 * 300 * info.force_evaluations_per_step) << info.name;
    }
    for (double other : first_x) EXPECT_GT(std::abs(sys.positions(0)[0] - other), 1e-4);
    first_x.push_back(sys.positions(0)[0]);
  }
  EXPECT_EQ(first_x.size(), 5u);  // euler, backward-euler, midpoint, rk4, implicit-midpoint
}

// The implicit methods step inertial particles one at a time in the system
// form y = (x, v) with the drag's Jacobian (da/dx = J_u / tau, da/dv =
// -I / tau): each particle gets StepSecondOrder's bits. Their Newton
// failures are counted: none by default, every particle-step when one
// iteration is allowed (the update from z = y is never below 1e-12).
TEST(ParticleSystem, ImplicitMethodsStepInertialParticlesAndCountNewtonFailures) {
  const FieldParams params = DefaultFieldParams();
  const auto field = MakeField<double, 3>(params);
  using V = VecN<double, 3>;
  const double inv_tau = 1 / 0.3;
  const V g{{0, -1, 0.5}};
  auto a = [&](const V& x, const V& v, double t) {
    const glm::dvec3 u = field->Velocity(glm::dvec3(x[0], x[1], x[2]), t);
    return (V{{u.x, u.y, u.z}} - v) * inv_tau + g;
  };
  auto da = [&](const V& x, const V&, double t, MatN<double, 3>* da_dx, MatN<double, 3>* da_dv) {
    glm::dmat3 j;
    field->VelocityJacobian(glm::dvec3(x[0], x[1], x[2]), t, &j);
    *da_dv = MatN<double, 3>::Zero();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) (*da_dx)(r, c) = j[c][r] * inv_tau;
      (*da_dv)(r, r) = -inv_tau;
    }
  };
  for (Integrator integrator : {Integrator::kBackwardEuler, Integrator::kImplicitMidpoint}) {
    const std::string name(IntegratorName(integrator));
    ParticleParams p;
    p.count = 50;
    p.dynamics = Dynamics::kInertial;
    p.response_time = 0.3;
    p.gravity = {0, -1, 0.5};
    p.integrator = integrator;
    p.dt = 0.02;
    p.domain = DomainPolicy::kNone;
    ASSERT_TRUE(ValidateParticleParams(p, 3).ok()) << name;
    ParticleSystem<double, 3> sys(p, *field);
    std::vector<V> x(sys.size()), v(sys.size());
    for (size_t i = 0; i < sys.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        x[i][k] = sys.positions(k)[i];
        v[i][k] = sys.velocities(k)[i];
      }
    }
    StepStats stats;
    int64_t evaluations = 0;
    for (int step = 0; step < 5; ++step) {
      sys.StepRange(*field, 0, sys.size(), &stats);
      for (size_t i = 0; i < sys.size(); ++i) {
        NewtonReport report;
        StepSecondOrder<double, 3>(integrator, a, da, sys.time(), &x[i], &v[i], p.dt, p.newton,
                                   &report);
        EXPECT_TRUE(report.converged) << name;
        evaluations += report.function_evaluations;
      }
      sys.FinishStep();
    }
    for (size_t i = 0; i < sys.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(sys.positions(k)[i], x[i][k]) << name << " " << i;
        ASSERT_EQ(sys.velocities(k)[i], v[i][k]) << name << " " << i;
      }
    }
    EXPECT_EQ(stats.newton_failures, 0) << name;
    EXPECT_EQ(stats.force_evaluations, evaluations) << name;
    EXPECT_GE(stats.force_evaluations, 5 * 50 * 2) << name;  // >= 2 Newton iterations each

    for (Dynamics dynamics : {Dynamics::kInertial, Dynamics::kAdvection}) {
      p.dynamics = dynamics;
      p.newton.max_iterations = 1;
      ParticleSystem<double, 3> capped(p, *field);
      StepStats capped_stats;
      for (int step = 0; step < 3; ++step) {
        capped.StepRange(*field, 0, capped.size(), &capped_stats);
        capped.FinishStep();
      }
      EXPECT_EQ(capped_stats.newton_failures, 3 * 50) << name;
      EXPECT_EQ(capped_stats.force_evaluations, 3 * 50) << name;  // one iteration each
      p.newton.max_iterations = 50;
    }
  }
}

// Advection by a 2D divergence-free field is Hamiltonian (the stream
// function is H, x and y conjugate): implicit midpoint's step map of a
// tracer in 2D curl noise has det 1 (to the Newton tolerance), RK4's
// 1 + O(h^5). Measured by central differences of the step map (delta =
// 1e-5: truncation O(delta^2) and rounding O(eps / delta) ~1e-10 here).
// The nonic fade makes the velocity C^3, so the differences converge (with
// the quintic fade the Jacobian has kinks at the lattice lines, and central
// differences across one are off by O(delta)); 2 octaves keep the
// derivatives behind the truncation small.
TEST(ParticleSystem, ImplicitMidpointPreservesAreaIn2DCurlNoise) {
  FieldParams params = DefaultFieldParams(2);
  params.terms[0].curl.fbm.fade = NoiseFade::kNonic;
  params.terms[0].curl.fbm.octaves = 2;
  const auto field = MakeField<double, 2>(params);
  using V = VecN<double, 2>;
  const auto f = VelocityOf(*field);
  const auto jac = JacobianOf(*field);
  NewtonOptions newton;
  newton.tolerance = 1e-12;
  const double delta = 1e-5;
  // The largest |det - 1| over a few start points.
  auto worst_det_error = [&](Integrator integrator, double h) {
    double worst = 0;
    for (const V& p : {V{{0.3, 0.4}}, V{{-1.1, 0.7}}, V{{1.5, -1.3}}, V{{-0.2, -1.8}}}) {
      MatN<double, 2> m;
      for (int j = 0; j < 2; ++j) {
        V plus = p, minus = p;
        plus[j] += delta;
        minus[j] -= delta;
        NewtonReport rp, rm;
        plus = StepFirstOrder(integrator, f, jac, 0.0, plus, h, newton, &rp);
        minus = StepFirstOrder(integrator, f, jac, 0.0, minus, h, newton, &rm);
        EXPECT_TRUE(rp.converged && rm.converged);
        for (int i = 0; i < 2; ++i) m(i, j) = (plus[i] - minus[i]) / (2 * delta);
      }
      worst = std::max(worst, std::abs(Determinant(m) - 1));
    }
    return worst;
  };
  EXPECT_LT(worst_det_error(Integrator::kImplicitMidpoint, 0.1), 1e-9);   // measured 3.7e-10
  EXPECT_LT(worst_det_error(Integrator::kImplicitMidpoint, 0.05), 1e-9);  // measured 8e-11
  const double rk4_coarse = worst_det_error(Integrator::kRk4, 0.1);       // measured 3.8e-4
  const double rk4_fine = worst_det_error(Integrator::kRk4, 0.05);        // measured 1.2e-5
  EXPECT_GT(rk4_fine, 1e-6);
  EXPECT_NEAR(rk4_coarse / rk4_fine, 32, 8);  // O(h^5)
}

// Inertial particles with an explicit method are stepped block by block
// (one VelocityBatch per evaluation); each particle still gets exactly the
// operations of StepSecondOrder on its own, in float and double.
template <typename T>
void ExpectInertialBlocksStepAsStepSecondOrder() {
  FieldParams params = DefaultFieldParams();
  const auto field = MakeField<T, 3>(params);
  using V = VecN<T, 3>;
  const T inv_tau = static_cast<T>(1 / 0.3);
  const T g[3] = {T(0), T(-1), T(0.5)};
  auto a = [&](const V& x, const V& v, T t) {
    const glm::vec<3, T> u = field->Velocity(glm::vec<3, T>(x[0], x[1], x[2]), t);
    V out;
    for (int k = 0; k < 3; ++k) out[k] = (u[k] - v[k]) * inv_tau + g[k];
    return out;
  };
  auto da = [](const V&, const V&, T, MatN<T, 3>*, MatN<T, 3>*) {};  // explicit: unused
  // (Leapfrog is refused for inertial particles: the drag depends on v.)
  for (Integrator integrator : {Integrator::kForwardEuler, Integrator::kMidpoint, Integrator::kRk4,
                                Integrator::kSymplecticEuler}) {
    ParticleParams p;
    p.count = 300;  // more than two blocks
    p.dynamics = Dynamics::kInertial;
    p.response_time = 0.3;
    p.gravity = {0, -1, 0.5};
    p.integrator = integrator;
    p.dt = 0.02;
    p.domain = DomainPolicy::kNone;
    ASSERT_TRUE(ValidateParticleParams(p, 3).ok()) << IntegratorName(integrator);
    ParticleSystem<T, 3> sys(p, *field);
    std::vector<V> x(sys.size()), v(sys.size());
    for (size_t i = 0; i < sys.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        x[i][k] = sys.positions(k)[i];
        v[i][k] = sys.velocities(k)[i];
      }
    }
    StepStats stats;
    for (int step = 0; step < 5; ++step) {
      sys.StepRange(*field, 0, 77, &stats);  // ranges that split blocks
      sys.StepRange(*field, 77, sys.size(), &stats);
      for (size_t i = 0; i < sys.size(); ++i) {
        StepSecondOrder<T, 3>(integrator, a, da, static_cast<T>(sys.time()), &x[i], &v[i],
                              static_cast<T>(p.dt), p.newton, nullptr);
      }
      sys.FinishStep();
    }
    for (size_t i = 0; i < sys.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(sys.positions(k)[i], x[i][k]) << IntegratorName(integrator) << " " << i;
        ASSERT_EQ(sys.velocities(k)[i], v[i][k]) << IntegratorName(integrator) << " " << i;
      }
    }
    const int per_step =
        integrator == Integrator::kLeapfrog ? 2 : ForceEvaluationsPerStep(integrator);
    EXPECT_EQ(stats.force_evaluations, 5 * 300 * per_step) << IntegratorName(integrator);
  }
}

TEST(ParticleSystem, InertialBlocksStepAsStepSecondOrderFloatAndDouble) {
  ExpectInertialBlocksStepAsStepSecondOrder<float>();
  ExpectInertialBlocksStepAsStepSecondOrder<double>();
}

TEST(ParticleSystem, InertialParticleRelaxesToUniformFlowWithTimeConstantTau) {
  FieldParams field;
  field.dimension = 3;
  field.terms.push_back(FieldTerm::Uniform({1, 0, 0}));
  const auto f = MakeField<double, 3>(field);
  ParticleParams p;
  p.count = 1;
  p.emitter.kind = EmitterKind::kSphere;
  p.emitter.radius = 0;
  p.dynamics = Dynamics::kInertial;
  p.response_time = 0.5;
  p.gravity = {0, 0, -2};
  p.integrator = Integrator::kRk4;
  p.dt = 0.01;
  p.domain = DomainPolicy::kNone;  // free fall, no wrapping
  ASSERT_TRUE(ValidateParticleParams(p, 3).ok());
  ParticleSystem<double, 3> sys(p, *f);
  // Starts with the flow: v = (1, 0, 0); then v_z(t) = g τ (1 − e^{−t/τ})
  // and z(t) = g τ (t − τ (1 − e^{−t/τ})).
  for (int s = 0; s < 200; ++s) {
    sys.StepRange(*f, 0, 1, nullptr);
    sys.FinishStep();
  }
  const double t = sys.time(), tau = 0.5, g = -2;
  EXPECT_NEAR(sys.velocities(0)[0], 1.0, 1e-12);
  EXPECT_NEAR(sys.velocities(2)[0], g * tau * (1 - std::exp(-t / tau)), 1e-9);
  EXPECT_NEAR(sys.positions(2)[0], g * tau * (t - tau * (1 - std::exp(-t / tau))), 1e-9);
  EXPECT_NEAR(sys.positions(0)[0], t, 1e-9);
}

TEST(ParticleSystem, PeriodicDomainWrapsIntoTheBoxAndRespawnReEmits) {
  FieldParams field;
  field.dimension = 2;
  field.terms.push_back(FieldTerm::Uniform({3, -1, 0}));
  const auto f = MakeField<float, 2>(field);
  ParticleParams p;
  p.count = 500;
  p.emitter.half_extents = {0.5, 0.5, 0.5};
  p.domain = DomainPolicy::kPeriodic;
  p.domain_min = {-1, -1, -1};
  p.domain_max = {1, 1, 1};
  p.integrator = Integrator::kForwardEuler;
  p.dt = 0.1;
  ParticleSystem<float, 2> periodic(p, *f);
  const float x0 = periodic.positions(0)[7];
  for (int s = 0; s < 30; ++s) {
    periodic.StepRange(*f, 0, periodic.size(), nullptr);
    periodic.FinishStep();
  }
  for (size_t i = 0; i < periodic.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      ASSERT_GE(periodic.positions(k)[i], -1.0f);
      ASSERT_LT(periodic.positions(k)[i], 1.0f);
    }
  }
  // 30 steps of 0.3 = 9 units along x = 4 periods + 1: x0 + 1 wrapped.
  float expect = x0 + 9.0f;
  expect = -1 + std::fmod(expect + 1, 2.0f);
  EXPECT_NEAR(periodic.positions(0)[7], expect, 1e-4);

  p.domain = DomainPolicy::kRespawn;
  ParticleSystem<float, 2> respawn(p, *f);
  StepStats stats;
  for (int s = 0; s < 30; ++s) {
    respawn.StepRange(*f, 0, respawn.size(), &stats);
    respawn.FinishStep();
  }
  EXPECT_GT(stats.respawned, 500);
  for (size_t i = 0; i < respawn.size(); ++i) {
    for (int k = 0; k < 2; ++k) ASSERT_LE(std::abs(respawn.positions(k)[i]), 1.0f);
  }
  EXPECT_EQ(stats.force_evaluations, 500 * 30);
}

TEST(ParticleParams, BadInputsAreRejectedWithTheRightCode) {
  ParticleParams ok;
  EXPECT_TRUE(ValidateParticleParams(ok, 3).ok());
  auto code = [](ParticleParams p) { return ValidateParticleParams(p, 3).code(); };
  ParticleParams p = ok;
  p.count = 0;
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
  p = ok;
  p.count = kMaxParticlesPerSystem + 1;
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
  p = ok;
  p.dt = -0.1;
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(ValidateParticleParams(p, 3).message().find("particles.dt = -0.1"), std::string::npos);
  p = ok;
  p.dt = std::nan("");
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
  p = ok;
  p.dynamics = Dynamics::kInertial;
  p.integrator = Integrator::kLeapfrog;
  EXPECT_EQ(code(p), absl::StatusCode::kFailedPrecondition);
  p = ok;
  p.integrator = Integrator::kSymplecticEuler;  // advection is first order
  EXPECT_EQ(code(p), absl::StatusCode::kFailedPrecondition);
  p = ok;
  p.integrator = static_cast<Integrator>(42);
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
  p = ok;
  p.domain_min[1] = 5;
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
  p = ok;
  p.emitter.radius = -1;
  p.emitter.kind = EmitterKind::kSphere;
  EXPECT_EQ(code(p), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace eddy
