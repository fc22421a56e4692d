// Simulation: the documented default config, validation names, determinism
// for each dimension and precision, live field and dt changes, obstacles at
// emission, and the snapshot copies.

#include "server/sim/simulation.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "server/field/curl.h"
#include "server/field/field_params.h"
#include "server/field/obstacles.h"

namespace eddy {
namespace {

// A valid config of `dimension` (2 or 3): the default curl noise, 600
// particles (not a multiple of any block size).
SimulationConfig SmallConfig(int dimension, Precision precision) {
  SimulationConfig c = DefaultSimulationConfig();
  c.field = DefaultFieldParams(dimension);
  c.particles.count = 600;
  c.precision = precision;
  return c;
}

TEST(Simulation, DefaultConfigIsTheDocumentedStart) {
  // simulation.h: DefaultFieldParams(3) (steady 3D curl noise, 4 octaves at
  // kDefaultFieldFrequency) and ParticleParams' defaults: 4096 tracers in
  // the box [-1, 1]^3, RK4, dt = 0.01 s, periodic domain [-2, 2]^3; float.
  const SimulationConfig c = DefaultSimulationConfig();
  ASSERT_TRUE(ValidateSimulationConfig(c).ok()) << ValidateSimulationConfig(c);
  EXPECT_EQ(c.field.dimension, 3);
  ASSERT_EQ(c.field.terms.size(), 1u);
  EXPECT_EQ(c.field.terms[0].kind, FieldKind::kCurlNoise);
  EXPECT_EQ(c.field.terms[0].curl.fbm.octaves, 4);
  EXPECT_EQ(c.field.terms[0].curl.fbm.frequency, kDefaultFieldFrequency);
  EXPECT_EQ(c.field.terms[0].curl.time_scale, 0);
  EXPECT_EQ(c.particles.count, 4096);
  EXPECT_EQ(c.particles.dynamics, Dynamics::kAdvection);
  EXPECT_EQ(c.particles.integrator, Integrator::kRk4);
  EXPECT_EQ(c.particles.dt, 0.01);
  EXPECT_EQ(c.particles.domain, DomainPolicy::kPeriodic);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(c.particles.domain_min[k], -2) << k;
    EXPECT_EQ(c.particles.domain_max[k], 2) << k;
  }
  EXPECT_EQ(c.precision, Precision::kFloat);

  const std::unique_ptr<Simulation> sim = Simulation::Create(c);
  EXPECT_EQ(sim->dimension(), 3);
  EXPECT_EQ(sim->size(), 4096u);
  EXPECT_EQ(sim->step(), 0);
  EXPECT_EQ(sim->time(), 0);
  // The tracers start in the box [-1, 1]^3.
  std::vector<float> xyz;
  sim->CopyPositions(1, sim->size(), &xyz);
  ASSERT_EQ(xyz.size(), 3u * 4096);
  for (float x : xyz) ASSERT_LE(std::abs(x), 1.0f);
}

TEST(Simulation, ValidationNamesThePartThatFails) {
  auto message = [](const SimulationConfig& c) {
    const absl::Status s = ValidateSimulationConfig(c);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    return std::string(s.message());
  };
  SimulationConfig c = DefaultSimulationConfig();
  c.field.terms[0].curl.fbm.octaves = 0;
  EXPECT_NE(message(c).find("field.terms[0].curl.fbm.octaves"), std::string::npos) << message(c);
  c = DefaultSimulationConfig();
  c.particles.dt = 0;
  EXPECT_NE(message(c).find("particles.dt"), std::string::npos) << message(c);
  c = DefaultSimulationConfig();
  c.precision = static_cast<Precision>(7);
  EXPECT_NE(message(c).find("precision = 7"), std::string::npos) << message(c);
}

TEST(Simulation, SameConfigGivesTheSameStateInEveryDimensionAndPrecision) {
  for (int dimension : {2, 3}) {
    for (Precision precision : {Precision::kFloat, Precision::kDouble}) {
      const SimulationConfig c = SmallConfig(dimension, precision);
      ASSERT_TRUE(ValidateSimulationConfig(c).ok()) << ValidateSimulationConfig(c);
      const std::unique_ptr<Simulation> a = Simulation::Create(c), b = Simulation::Create(c);
      const std::string what = absl::StrCat(dimension, "D ", PrecisionName(precision));
      EXPECT_EQ(a->dimension(), dimension) << what;
      EXPECT_EQ(a->StateHash(), b->StateHash()) << what;
      const uint64_t start = a->StateHash();
      for (int i = 0; i < 10; ++i) {
        a->Step();
        b->Step();
      }
      EXPECT_EQ(a->step(), 10) << what;
      EXPECT_NEAR(a->time(), 0.1, 1e-12) << what;
      EXPECT_EQ(a->StateHash(), b->StateHash()) << what;
      EXPECT_NE(a->StateHash(), start) << what;  // the hash follows the state
      std::vector<float> pa, pb;
      a->CopyPositions(1, a->size(), &pa);
      b->CopyPositions(1, b->size(), &pb);
      EXPECT_EQ(pa, pb) << what;
    }
  }
}

TEST(Simulation, SetFieldAndSetDtTakeEffectFromTheNextStep) {
  SimulationConfig c = SmallConfig(3, Precision::kDouble);
  const std::unique_ptr<Simulation> sim = Simulation::Create(c);
  for (int i = 0; i < 3; ++i) sim->Step();
  FieldParams wind;
  wind.dimension = 3;
  wind.terms.push_back(FieldTerm::Uniform({1, 0, 0}));
  ASSERT_TRUE(ValidateFieldParams(wind).ok());
  sim->SetField(wind);
  sim->SetDt(0.05);
  EXPECT_EQ(sim->config().field.terms[0].kind, FieldKind::kUniform);
  EXPECT_EQ(sim->config().particles.dt, 0.05);

  std::vector<float> before, after;
  sim->CopyPositions(1, sim->size(), &before);
  sim->Step();
  sim->CopyPositions(1, sim->size(), &after);
  EXPECT_NEAR(sim->time(), 0.03 + 0.05, 1e-12);
  // Every tracer moved by exactly dt * wind (RK4 is exact on a uniform
  // field; no tracer is near the periodic boundary at |x| = 2).
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < sim->size(); ++i) {
    ASSERT_NEAR(after[3 * i], before[3 * i] + 0.05f, 1e-6) << i;
    ASSERT_EQ(after[3 * i + 1], before[3 * i + 1]) << i;
    ASSERT_EQ(after[3 * i + 2], before[3 * i + 2]) << i;
  }
}

TEST(Simulation, ParticlesNeverStartOrRespawnInsideObstacles) {
  SimulationConfig c = DefaultSimulationConfig();
  Shape sphere;
  sphere.center = {0.2, 0, 0};
  sphere.radius = 0.6;  // a third of the unit emitter box
  Shape box;
  box.kind = ShapeKind::kBox;
  box.center = {-0.7, 0.7, 0};
  box.half_extents = {0.3, 0.3, 0.3};
  c.field.terms[0].curl.obstacles.shapes = {sphere, box};
  c.particles.count = 5000;
  c.particles.lifetime = 0.05;  // every particle respawns within the test
  ASSERT_TRUE(ValidateSimulationConfig(c).ok());
  const Obstacles<double, 3> obstacles(c.field.terms[0].curl.obstacles);
  auto sim = Simulation::Create(c);
  auto check = [&](const char* when) {
    std::vector<float> xyz;
    sim->CopyPositions(1, sim->size(), &xyz);
    int inside = 0;
    for (size_t i = 0; i < sim->size(); ++i) {
      if (obstacles.Distance({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}) < 0) ++inside;
    }
    EXPECT_EQ(inside, 0) << when;
  };
  check("at emission");
  for (int s = 0; s < 5; ++s) sim->Step();  // lifetime 0.05 s = 5 steps: all respawn
  check("after respawn");
  // Without obstacles the same emitter puts ~(4/3 π 0.6³ + 0.6³)/8 ≈ 14% inside.
  SimulationConfig plain = c;
  plain.field.terms[0].curl.obstacles.shapes.clear();
  auto free_sim = Simulation::Create(plain);
  std::vector<float> xyz;
  free_sim->CopyPositions(1, free_sim->size(), &xyz);
  int would_be_inside = 0;
  for (size_t i = 0; i < free_sim->size(); ++i) {
    if (obstacles.Distance({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}) < 0) ++would_be_inside;
  }
  EXPECT_GT(would_be_inside, 400);
}

TEST(Simulation, SnapshotCopiesHonourStrideAndCap) {
  SimulationConfig c = DefaultSimulationConfig();
  c.particles.count = 100;
  auto sim = Simulation::Create(c);
  std::vector<float> xyz;
  sim->CopyPositions(7, 1000, &xyz);
  EXPECT_EQ(xyz.size(), 3u * 15);  // 0, 7, ..., 98
  xyz.clear();
  sim->CopyPositions(1, 10, &xyz);
  EXPECT_EQ(xyz.size(), 30u);
  std::vector<float> vel;
  sim->CopyVelocities(1, 10, &vel);
  ASSERT_EQ(vel.size(), 30u);
  // Tracer velocity is the field at the particle.
  CurlNoise3<float> field(c.field.terms[0].curl);
  const glm::vec3 u = field.Velocity(glm::vec3(xyz[3], xyz[4], xyz[5]), 0.f);
  EXPECT_EQ(vel[3], u.x);
  EXPECT_EQ(vel[5], u.z);
}

TEST(Simulation, SnapshotCopiesOfA2DSimulationHaveZeroZ) {
  const auto sim = Simulation::Create(SmallConfig(2, Precision::kFloat));
  sim->Step();
  std::vector<float> xyz, vel;
  sim->CopyPositions(1, sim->size(), &xyz);
  sim->CopyVelocities(1, sim->size(), &vel);
  ASSERT_EQ(xyz.size(), 3 * sim->size());
  ASSERT_EQ(vel.size(), 3 * sim->size());
  bool moved_in_plane = false;
  for (size_t i = 0; i < sim->size(); ++i) {
    ASSERT_EQ(xyz[3 * i + 2], 0.0f) << i;
    ASSERT_EQ(vel[3 * i + 2], 0.0f) << i;
    moved_in_plane = moved_in_plane || vel[3 * i] != 0 || vel[3 * i + 1] != 0;
  }
  EXPECT_TRUE(moved_in_plane);
}

// A config that exercises every part of the dynamic state: inertial
// particles (velocities), a lifetime (ages, generations) shorter than the
// run, the respawn domain policy, and a dt changed mid-run (time is not
// step * dt).
SimulationConfig RichConfig(int dimension, Precision precision, bool inertial) {
  SimulationConfig c = SmallConfig(dimension, precision);
  c.particles.lifetime = 0.07;
  c.particles.domain = DomainPolicy::kRespawn;
  c.particles.domain_min = {-1.2, -1.2, -1.2};
  c.particles.domain_max = {1.2, 1.2, 1.2};
  if (inertial) {
    c.particles.dynamics = Dynamics::kInertial;
    c.particles.integrator = Integrator::kSymplecticEuler;
    c.particles.gravity = {0, -0.5, 0};
  }
  return c;
}

TEST(Simulation, RestoredStateContinuesBitIdentically) {
  for (int dimension : {2, 3}) {
    for (Precision precision : {Precision::kFloat, Precision::kDouble}) {
      for (bool inertial : {false, true}) {
        SCOPED_TRACE(absl::StrCat(dimension, "D ", PrecisionName(precision),
                                  inertial ? " inertial" : " advection"));
        const SimulationConfig c = RichConfig(dimension, precision, inertial);
        ASSERT_TRUE(ValidateSimulationConfig(c).ok()) << ValidateSimulationConfig(c);
        const std::unique_ptr<Simulation> original = Simulation::Create(c);
        for (int s = 0; s < 9; ++s) original->Step();
        original->SetDt(0.013);
        for (int s = 0; s < 4; ++s) original->Step();
        SimState saved;
        original->SaveState(&saved);
        EXPECT_EQ(saved.step, 13);
        EXPECT_EQ(saved.time, original->time());
        EXPECT_EQ(saved.count, 600);
        EXPECT_EQ(saved.ages.size(), 600 * saved.element_bytes());

        // A fresh simulation of the config as it is now (dt changed).
        SimulationConfig now = c;
        now.particles.dt = 0.013;
        const std::unique_ptr<Simulation> restored = Simulation::Create(now);
        EXPECT_NE(restored->StateHash(), original->StateHash());
        ASSERT_TRUE(restored->RestoreState(saved).ok());
        EXPECT_EQ(restored->StateHash(), original->StateHash());
        EXPECT_EQ(restored->step(), 13);
        EXPECT_EQ(restored->time(), original->time());
        // 20 more steps: particles age out and respawn (lifetime 0.07 s),
        // which depends on ages and generations being restored too.
        StepStats a, b;
        for (int s = 0; s < 20; ++s) {
          original->Step(&a);
          restored->Step(&b);
        }
        EXPECT_GT(a.respawned, 600);
        EXPECT_EQ(a.respawned, b.respawned);
        EXPECT_EQ(restored->StateHash(), original->StateHash());
        EXPECT_EQ(restored->time(), original->time());
      }
    }
  }
}

TEST(Simulation, RestoreRefusesAStateThatDoesNotFitAndChangesNothing) {
  const SimulationConfig c = RichConfig(3, Precision::kFloat, /*inertial=*/true);
  const std::unique_ptr<Simulation> sim = Simulation::Create(c);
  sim->Step();
  SimState good;
  sim->SaveState(&good);
  const uint64_t hash = sim->StateHash();
  struct Case {
    const char* name;
    void (*spoil)(SimState*);
  };
  const Case cases[] = {
      {"dimension", [](SimState* s) { s->dimension = 2; }},
      {"precision", [](SimState* s) { s->precision = Precision::kDouble; }},
      {"dynamics", [](SimState* s) { s->inertial = false; }},
      {"particle count", [](SimState* s) { s->count = 599; }},
      {"step", [](SimState* s) { s->step = -1; }},
      {"time", [](SimState* s) { s->time = NAN; }},
      {"axis 1 array size", [](SimState* s) { s->positions[1].pop_back(); }},
      {"axis 2 array size", [](SimState* s) { s->velocities[2].clear(); }},
      {"ages size", [](SimState* s) { s->ages.resize(4); }},
      {"generations size", [](SimState* s) { s->generations.push_back(0); }},
  };
  for (const Case& k : cases) {
    SimState bad = good;
    k.spoil(&bad);
    sim->Step();  // the state differs from `good` from here on
    const uint64_t before = sim->StateHash();
    const absl::Status st = sim->RestoreState(bad);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << k.name;
    EXPECT_EQ(sim->StateHash(), before) << k.name;
  }
  EXPECT_NE(sim->StateHash(), hash);
  ASSERT_TRUE(sim->RestoreState(good).ok());
  EXPECT_EQ(sim->StateHash(), hash);
}

}  // namespace
}  // namespace eddy
