// Density CV (density.h): exact values for constructed distributions, the
// cell of points on faces and outside the box, the Poisson level of
// uniformly random particles, curl noise keeping a uniform density at that
// level, and the plain noise vector field clumping it.

#include "server/sim/density.h"

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "gtest/gtest.h"
#include "server/field/field_params.h"
#include "server/sim/simulation.h"
#include "server/util/rng.h"

namespace eddy {
namespace {

constexpr std::array<double, 3> kMin = {-2, -2, -2};
constexpr std::array<double, 3> kMax = {2, 2, 2};

// Particles as structure of arrays, the layout DensityCv reads.
struct Points {
  std::array<std::vector<double>, 3> x;
  void Add(double a, double b, double c = 0) {
    x[0].push_back(a);
    x[1].push_back(b);
    x[2].push_back(c);
  }
  size_t size() const { return x[0].size(); }
  double Cv(const DensityGrid& grid) const {
    std::vector<uint32_t> counts;
    return DensityCv(grid, size(), {x[0].data(), x[1].data(), x[2].data()}, &counts);
  }
};

// The centre of cell (i, j, k) of `grid`.
std::array<double, 3> CellCentre(const DensityGrid& g, int i, int j, int k) {
  const std::array<int, 3> c = {i, j, k};
  std::array<double, 3> x = {0, 0, 0};
  for (int a = 0; a < g.dimension; ++a) {
    x[a] = g.min[a] + (c[a] + 0.5) * (g.max[a] - g.min[a]) / g.cells_per_axis;
  }
  return x;
}

TEST(DensityGrid, HasTheDocumentedCells) {
  const DensityGrid g2 = DensityGrid::ForBox(2, kMin, kMax);
  const DensityGrid g3 = DensityGrid::ForBox(3, kMin, kMax);
  EXPECT_EQ(g2.cells_per_axis, 64);
  EXPECT_EQ(g3.cells_per_axis, 16);
  EXPECT_EQ(g2.CellCount(), 4096u);
  EXPECT_EQ(g3.CellCount(), 4096u);
}

TEST(DensityGrid, FacesBelongToTheCellAboveAndTheMaxFaceToTheLastCell) {
  // [-2, 2] in 16 cells of 0.25 (3D) or 64 of 1/16 (2D): every face is
  // exactly representable, so the documented rule decides alone.
  for (int dimension : {2, 3}) {
    const DensityGrid g = DensityGrid::ForBox(dimension, kMin, kMax);
    const int n = g.cells_per_axis;
    const double w = 4.0 / n;
    for (int j = 0; j < n; ++j) {
      EXPECT_EQ(g.CellIndex({-2 + j * w, -2, -2}), j) << dimension << " " << j;
      EXPECT_EQ(g.CellIndex({-2, -2 + j * w, -2}), int64_t{j} * n) << dimension << " " << j;
    }
    const int64_t last = static_cast<int64_t>(g.CellCount()) - 1;
    EXPECT_EQ(g.CellIndex({2, 2, 2}), last) << dimension;
    EXPECT_EQ(g.CellIndex({-2, -2, -2}), 0) << dimension;
    EXPECT_EQ(g.CellIndex({std::nextafter(2.0, 0.0), 2, 2}), last) << dimension;
    // Row-major, axis 0 fastest.
    if (dimension == 3) {
      EXPECT_EQ(g.CellIndex({-2 + w, -2 + 2 * w, -2 + 3 * w}), 1 + 2 * 16 + 3 * 256);
    }
  }
}

TEST(DensityGrid, PointsOutsideTheClosedBoxAreInNoCell) {
  const DensityGrid g = DensityGrid::ForBox(3, kMin, kMax);
  const double above = std::nextafter(2.0, 3.0), below = std::nextafter(-2.0, -3.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int axis = 0; axis < 3; ++axis) {
    for (double v : {above, below, nan, inf, -inf}) {
      std::array<double, 3> x = {0, 0, 0};
      x[axis] = v;
      EXPECT_EQ(g.CellIndex(x), -1) << axis << " " << v;
    }
  }
  // 2D ignores z entirely.
  EXPECT_GE(DensityGrid::ForBox(2, kMin, kMax).CellIndex({0, 0, 100}), 0);
}

TEST(DensityCv, OneParticlePerCellIsZero) {
  for (int dimension : {2, 3}) {
    const DensityGrid g = DensityGrid::ForBox(dimension, kMin, kMax);
    const int n = g.cells_per_axis;
    Points p;
    for (int k = 0; k < (dimension == 3 ? n : 1); ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const auto c = CellCentre(g, i, j, k);
          p.Add(c[0], c[1], c[2]);
        }
    ASSERT_EQ(p.size(), g.CellCount());
    EXPECT_EQ(p.Cv(g), 0.0) << dimension;
    // Outside particles change nothing: the mean is over those inside.
    for (int i = 0; i < 100; ++i) p.Add(5, 0, 0);
    EXPECT_EQ(p.Cv(g), 0.0) << dimension;
  }
}

TEST(DensityCv, AllParticlesInOneCellIsSqrtOfCellsMinusOne) {
  for (int dimension : {2, 3}) {
    const DensityGrid g = DensityGrid::ForBox(dimension, kMin, kMax);
    Points p;
    for (int i = 0; i < 1000; ++i) p.Add(0.1, 0.1, 0.1);
    const double m = static_cast<double>(g.CellCount());
    EXPECT_NEAR(p.Cv(g), std::sqrt(m - 1), 1e-12 * std::sqrt(m)) << dimension;
  }
}

TEST(DensityCv, ASmallCaseByHand) {
  // Two particles in cell 0, one in cell 1 of M = 4096: S = 3, Σc² = 5,
  // CV² = M Σc² / S² − 1 = (5 M − 9) / 9, CV = sqrt(20471) / 3 = 47.692...
  for (int dimension : {2, 3}) {
    const DensityGrid g = DensityGrid::ForBox(dimension, kMin, kMax);
    Points p;
    const auto c0 = CellCentre(g, 0, 0, 0), c1 = CellCentre(g, 1, 0, 0);
    p.Add(c0[0], c0[1], c0[2]);
    p.Add(-2, -2, -2);  // the min corner: cell 0 too
    p.Add(c1[0], c1[1], c1[2]);
    EXPECT_NEAR(p.Cv(g), std::sqrt(20471.0) / 3, 1e-12) << dimension;
  }
  // CountsCv alone: {1, 2, 3, 4}, mean 2.5, population variance 5/4,
  // CV = sqrt(1.25) / 2.5 = sqrt(0.2).
  EXPECT_NEAR(CountsCv({1, 2, 3, 4}), std::sqrt(0.2), 1e-15);
  EXPECT_EQ(CountsCv({0, 0, 0}), 0.0);
}

TEST(DensityCv, NoParticleInsideIsZero) {
  const DensityGrid g = DensityGrid::ForBox(3, kMin, kMax);
  Points p;
  EXPECT_EQ(p.Cv(g), 0.0);
  p.Add(3, 0, 0);
  EXPECT_EQ(p.Cv(g), 0.0);
}

TEST(DensityCv, FloatAndDoublePositionsAgree) {
  const DensityGrid g = DensityGrid::ForBox(3, kMin, kMax);
  SplitMix64 rng(7);
  std::array<std::vector<float>, 3> f;
  std::array<std::vector<double>, 3> d;
  for (int i = 0; i < 5000; ++i) {
    for (int k = 0; k < 3; ++k) {
      const float v = static_cast<float>(-2.5 + 5 * rng.NextDouble());  // some outside
      f[k].push_back(v);
      d[k].push_back(v);
    }
  }
  std::vector<uint32_t> cf, cd;
  const double a = DensityCv(g, 5000, {f[0].data(), f[1].data(), f[2].data()}, &cf);
  const double b = DensityCv(g, 5000, {d[0].data(), d[1].data(), d[2].data()}, &cd);
  EXPECT_EQ(a, b);
  EXPECT_EQ(cf, cd);
  EXPECT_GT(a, 0);
}

// The Poisson level of N uniform particles in M cells: sqrt(M/N (1 − 1/M)),
// and the standard deviation of a CV measured around it. Per cell, with
// λ = N/M, (c − λ)² has variance μ4 − σ⁴ = (λ + 3λ²) − λ² = λ + 2λ², so
// CV² = Σ(c − λ)² / (M λ²) has relative sd sqrt((2 + 1/λ) / M) and CV half
// of that (1/sqrt(2M) for large λ).
double PoissonCv(double n, double m) { return std::sqrt(m / n * (1 - 1 / m)); }
double PoissonCvSigma(double n, double m) {
  return PoissonCv(n, m) * 0.5 * std::sqrt((2 + m / n) / m);
}

TEST(DensityCv, UniformRandomParticlesAreAtThePoissonLevel) {
  for (int dimension : {2, 3}) {
    const DensityGrid g = DensityGrid::ForBox(dimension, kMin, kMax);
    const double m = static_cast<double>(g.CellCount());
    for (int n : {4096, 40960}) {
      SplitMix64 rng(1000 + n + dimension);
      Points p;
      for (int i = 0; i < n; ++i) {
        p.Add(-2 + 4 * rng.NextDouble(), -2 + 4 * rng.NextDouble(), -2 + 4 * rng.NextDouble());
      }
      const double cv = p.Cv(g);
      // 5 sigma: a correct CV fails by chance with probability ~6e-7.
      EXPECT_NEAR(cv, PoissonCv(n, m), 5 * PoissonCvSigma(n, m))
          << dimension << "D, " << n << " particles";
    }
  }
}

// A uniform emitter in a periodic domain whose side is a period of the
// field. Gradient noise repeats every 256 lattice cells (its permutation
// is of 0..255), so fBm at frequency f0 with lacunarity 2 repeats every
// 256 / f0: at f0 = 8 the box [-16, 16]^D wraps onto itself seamlessly.
// (In a box that is not a period the wrap makes the flow jump at the
// faces, and particles collect there; see the test after this one.) Two
// octaves at amplitude 0.05 give |v| ~ 0.6 units/s, and RK4 at dt = 0.01 s
// resolves the finest band (1/16 unit; 0.06 of it a step) well enough that
// its error does not act as a divergence (at amplitude 0.25 the orbits
// spiral into the eddies' centres). The flow changes with time (τ = 0.5 s),
// so particles leave their closed streamlines: in 500 steps they travel
// about two of the 2D grid's 0.5-unit cells.
constexpr double kPeriodicHalfSide = 16;

FieldTerm PeriodicCurlNoise(int dimension) {
  FieldTerm t = DefaultFieldParams(dimension).terms[0];
  t.curl.fbm.frequency = 8;
  t.curl.fbm.octaves = 2;
  t.curl.fbm.amplitude = 0.05;
  t.curl.time_scale = 0.5;
  return t;
}

// `count` tracers uniform in the periodic domain [-h, h]^dimension (the
// emitter box is the domain box), in the field `term`.
std::unique_ptr<Simulation> UniformPeriodicSimulation(int dimension, int64_t count,
                                                      const FieldTerm& term, double h) {
  SimulationConfig c = DefaultSimulationConfig();
  c.field = DefaultFieldParams(dimension);
  c.field.terms = {term};
  c.particles.count = count;
  c.particles.emitter.kind = EmitterKind::kBox;
  c.particles.emitter.half_extents = {h, h, h};
  c.particles.domain = DomainPolicy::kPeriodic;
  c.particles.domain_min = {-h, -h, -h};
  c.particles.domain_max = {h, h, h};
  c.precision = Precision::kDouble;
  EXPECT_TRUE(ValidateSimulationConfig(c).ok()) << ValidateSimulationConfig(c);
  return Simulation::Create(c);
}

TEST(DensityCv, CurlNoiseKeepsAUniformDensityAtThePoissonLevel) {
  // Curl noise is divergence-free: the flow map preserves area, so
  // independent uniform particles stay independent and uniform, and the CV
  // stays a draw from the Poisson distribution above.
  constexpr int64_t kCount = 16384;
  const std::unique_ptr<Simulation> sim =
      UniformPeriodicSimulation(2, kCount, PeriodicCurlNoise(2), kPeriodicHalfSide);
  std::vector<uint32_t> counts;
  const double level = PoissonCv(kCount, 4096), sigma = PoissonCvSigma(kCount, 4096);
  EXPECT_NEAR(sim->DensityCv(&counts), level, 5 * sigma) << "at the start";
  std::vector<float> start;
  sim->CopyPositions(1, kCount, &start);
  for (int i = 0; i < 500; ++i) sim->Step();
  EXPECT_NEAR(sim->DensityCv(&counts), level, 5 * sigma) << "after 500 steps";
  // ... and not because nothing moved: the mean |dx| + |dy| is more than a
  // cell's width (0.96 units; cells are 0.5).
  std::vector<float> end;
  sim->CopyPositions(1, kCount, &end);
  double moved = 0;
  for (size_t i = 0; i < end.size(); ++i) moved += std::abs(end[i] - start[i]);
  EXPECT_GT(moved / kCount, 2 * kPeriodicHalfSide / kDensityCellsPerAxis2);
}

TEST(DensityCv, CurlNoiseClumpsAtTheFacesOfADomainThatIsNotItsPeriod) {
  // The default field in the default domain [-2, 2]^2: the wrap joins the
  // face x = 2 to x = -2, where the flow is unrelated. Where u_x(2, y) > 0
  // > u_x(-2, y) both sides push particles into the seam, and they cross it
  // back and forth, trapped: the wrapped flow has sinks along the seams
  // (the same for y), and the CV measures them (9.8 after 500 steps, the
  // Poisson level 0.5).
  constexpr int64_t kCount = 16384;
  const std::unique_ptr<Simulation> sim =
      UniformPeriodicSimulation(2, kCount, DefaultFieldParams(2).terms[0], 2);
  for (int i = 0; i < 500; ++i) sim->Step();
  std::vector<uint32_t> counts;
  EXPECT_GT(sim->DensityCv(&counts), 5 * PoissonCv(kCount, 4096));
}

// The lecture's point: advecting particles through a vector field made of
// noise directly "doesn't work so well" — it has sinks, and particles clump
// — which is why curl noise exists. The same bands, seed, time scale and
// periodic domain as PeriodicCurlNoise, the amplitude raised to 1.5 so that
// both fields start at |v|rms ≈ 0.6 units/s (the noise vector field's
// velocity is the noise itself, curl noise's its derivative, ~f0 times
// larger). 65536 particles put the Poisson level at 0.25, below the
// clumping the grid resolves: a 2D cell is 4 x 4 base lattice cells, so
// the sinks' pull shows as cell-to-cell contrast. Measured (double): curl
// noise 0.2482 -> 0.2499 over 500 steps, the noise vector field 0.2482 ->
// 0.7148.
TEST(DensityCv, NoiseVectorFieldClumpsWhereCurlNoiseStaysUniform) {
  constexpr int64_t kCount = 65536;
  FieldTerm noise = PeriodicCurlNoise(2);
  noise.kind = FieldKind::kNoiseVector;
  noise.curl.fbm.amplitude = 1.5;
  const std::unique_ptr<Simulation> curl =
      UniformPeriodicSimulation(2, kCount, PeriodicCurlNoise(2), kPeriodicHalfSide);
  const std::unique_ptr<Simulation> plain =
      UniformPeriodicSimulation(2, kCount, noise, kPeriodicHalfSide);
  // The same start, and the same speed to within 10%.
  std::vector<uint32_t> counts;
  ASSERT_EQ(curl->DensityCv(&counts), plain->DensityCv(&counts));
  auto rms_speed = [](const Simulation& sim) {
    std::vector<float> v;
    sim.CopyVelocities(1, sim.size(), &v);
    double sum = 0;
    for (float c : v) sum += double(c) * c;
    return std::sqrt(sum / sim.size());
  };
  EXPECT_NEAR(rms_speed(*plain) / rms_speed(*curl), 1, 0.1);

  for (int i = 0; i < 500; ++i) {
    curl->Step();
    plain->Step();
  }
  const double curl_cv = curl->DensityCv(&counts), plain_cv = plain->DensityCv(&counts);
  const double level = PoissonCv(kCount, 4096);
  EXPECT_NEAR(curl_cv, level, 5 * PoissonCvSigma(kCount, 4096));
  EXPECT_GE(plain_cv, 2 * curl_cv) << "curl noise " << curl_cv;
}

}  // namespace
}  // namespace eddy
