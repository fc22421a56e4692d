#include "server/field/curl.h"

#include <cmath>
#include <memory>

#include "gtest/gtest.h"
#include "server/field/analytic.h"
#include "server/field/field_params.h"
#include "server/util/rng.h"
#include "tests/field/random_point.h"

namespace eddy {
namespace {

using Vec3 = glm::dvec3;
using Mat3 = glm::dmat3;

// Central-difference Jacobian, column j = ∂v/∂x_j (the field.h convention).
template <typename F>
Mat3 FiniteDifferenceJacobian(const F& field, const Vec3& x, double t, double h) {
  Mat3 j;
  for (int k = 0; k < 3; ++k) {
    Vec3 xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    j[k] = (field.Velocity(xp, t) - field.Velocity(xm, t)) / (2 * h);
  }
  return j;
}

double FrobeniusNorm(const Mat3& m) {
  double s = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += m[i][j] * m[i][j];
  return std::sqrt(s);
}

CurlNoiseParams FourOctaves(uint64_t seed) {
  CurlNoiseParams p;
  p.seed = seed;
  p.fbm.octaves = 4;
  p.fbm.frequency = 1.5;
  return p;
}

TEST(CurlNoise3, DivergenceFreeByFiniteDifferencesAndAnalyticTrace) {
  const CurlNoise3<double> field(FourOctaves(1));
  SplitMix64 rng(1);
  double worst_fd = 0, worst_trace = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec3 x = RandomPoint(rng, 4);
    const Mat3 fd = FiniteDifferenceJacobian(field, x, 0, 1e-5);
    Mat3 j;
    field.VelocityJacobian(x, 0, &j);
    const double scale = FrobeniusNorm(j);
    worst_fd = std::max(worst_fd, std::abs(fd[0][0] + fd[1][1] + fd[2][2]) / scale);
    worst_trace = std::max(worst_trace, std::abs(j[0][0] + j[1][1] + j[2][2]) / scale);
  }
  EXPECT_LT(worst_fd, 1e-4);
  EXPECT_LT(worst_trace, 1e-13);  // rounding of a few hundred operations
}

TEST(CurlNoise3, JacobianMatchesFiniteDifferences) {
  const CurlNoise3<double> field(FourOctaves(2));
  SplitMix64 rng(2);
  for (int i = 0; i < 300; ++i) {
    const Vec3 x = RandomPoint(rng, 4);
    Mat3 j;
    const Vec3 v = field.VelocityJacobian(x, 0, &j);
    const Vec3 v_fast = field.Velocity(x, 0);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(v[k], v_fast[k], 1e-12);
    // h = 1e-6: the FD error is ~h^2 |v'''| in smooth regions but O(h) within
    // h of a lattice plane, where the quintic fade's third derivative (and so
    // v'') jumps; rounding adds ~1e-16 |v| / h.
    const Mat3 fd = FiniteDifferenceJacobian(field, x, 0, 1e-6);
    ASSERT_LT(FrobeniusNorm(j - fd), 1e-5 * (1 + FrobeniusNorm(j))) << i;
  }
}

TEST(CurlNoise3, FastKernelEqualsGenericJetPath) {
  CurlNoiseParams p = FourOctaves(3);
  const CurlNoise3<double> field(p);
  SplitMix64 rng(4);
  for (int i = 0; i < 200; ++i) {
    const Vec3 x = RandomPoint(rng, 10);
    using J1 = Jet1<double, 3>;
    std::array<J1, 3> psi;
    field.PotentialS(
        std::array<J1, 3>{J1::Variable(x.x, 0), J1::Variable(x.y, 1), J1::Variable(x.z, 2)}, 0.0,
        &psi);
    const Vec3 generic(psi[2].d[1] - psi[1].d[2], psi[0].d[2] - psi[2].d[0],
                       psi[1].d[0] - psi[0].d[1]);
    const Vec3 fast = field.Velocity(x, 0);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(fast[k], generic[k], 1e-12);
  }
}

// n random float points, and the field's VelocityBatch at them; checks that
// every batched velocity equals the pointwise Velocity bit for bit.
struct FloatBatch {
  std::vector<float> x, y, z, u, v, w;

  FloatBatch(const CurlNoise3<float>& field, uint64_t seed, int n)
      : x(n), y(n), z(n), u(n), v(n), w(n) {
    SplitMix64 rng(seed);
    for (int i = 0; i < n; ++i) {
      const Vec3 p = RandomPoint(rng, 5);
      x[i] = float(p.x), y[i] = float(p.y), z[i] = float(p.z);
    }
    field.VelocityBatch({{x.data(), y.data(), z.data()}, size_t(n)}, 0.f,
                        {{u.data(), v.data(), w.data()}, size_t(n)});
    for (int i = 0; i < n; ++i) {
      const glm::vec3 ref = field.Velocity(glm::vec3(x[i], y[i], z[i]), 0.f);
      EXPECT_EQ(u[i], ref.x);
      EXPECT_EQ(v[i], ref.y);
      EXPECT_EQ(w[i], ref.z);
    }
  }
};

TEST(CurlNoise3, BatchEqualsPointwiseBitForBit) {
  const CurlNoise3<float> field(FourOctaves(5));
  FloatBatch(field, 6, 257);
}

// Batch equals point-wise (FloatBatch), and the exact field is
// divergence-free with a Jacobian that matches central differences, for a
// fade other than the quintic (whose field it is not).
void ExpectFadeBatchEqualsPointwiseAndDivergenceFree(NoiseFade fade, uint64_t seed) {
  CurlNoiseParams p = FourOctaves(seed);
  p.fbm.fade = fade;
  const CurlNoise3<float> field(p);
  const CurlNoise3<double> exact(p);
  const FloatBatch b(field, seed, 130);
  for (size_t i = 0; i < b.x.size(); ++i) {
    const Vec3 q(b.x[i], b.y[i], b.z[i]);
    Mat3 j;
    exact.VelocityJacobian(q, 0, &j);
    ASSERT_LT(std::abs(j[0][0] + j[1][1] + j[2][2]), 1e-12 * (1 + FrobeniusNorm(j)));
    ASSERT_LT(FrobeniusNorm(j - FiniteDifferenceJacobian(exact, q, 0, 1e-6)),
              1e-5 * (1 + FrobeniusNorm(j)));
  }
  // A different field from the quintic one.
  const CurlNoise3<float> quintic(FourOctaves(seed));
  EXPECT_NE(quintic.Velocity(glm::vec3(b.x[0], b.y[0], b.z[0]), 0.f).x, b.u[0]);
}

TEST(CurlNoise3, NonicFadeBatchEqualsPointwiseAndStaysDivergenceFree) {
  ExpectFadeBatchEqualsPointwiseAndDivergenceFree(NoiseFade::kNonic, 7);
}

// With Perlin's 1985 fade the potential is C1 only, so the velocity is
// continuous across a lattice face but its Jacobian jumps there; with the
// quintic both are continuous. One octave at frequency 1: the lattice faces
// of band 0 are the planes x_k = integer (band 0 has no shift).
TEST(CurlNoise3, CubicFadeVelocityIsContinuousButItsJacobianJumpsAcrossLatticeFaces) {
  CurlNoiseParams p;
  p.seed = 11;
  p.fbm.octaves = 1;
  p.fbm.frequency = 1;
  CurlNoiseParams quintic_params = p;
  p.fbm.fade = NoiseFade::kCubic;
  const CurlNoise3<double> cubic(p), quintic(quintic_params);
  SplitMix64 rng(11);
  const double eps = 1e-9;
  double worst_velocity_jump = 0, sum_jacobian_jump2 = 0, worst_quintic_jump = 0;
  const int kPoints = 200;
  for (int i = 0; i < kPoints; ++i) {
    Vec3 x = RandomPoint(rng, 6);
    const int axis = i % 3;
    x[axis] = std::round(x[axis]);
    Vec3 lo = x, hi = x;
    lo[axis] -= eps;
    hi[axis] += eps;
    Mat3 jlo, jhi, qlo, qhi;
    const Vec3 vlo = cubic.VelocityJacobian(lo, 0, &jlo), vhi = cubic.VelocityJacobian(hi, 0, &jhi);
    quintic.VelocityJacobian(lo, 0, &qlo);
    quintic.VelocityJacobian(hi, 0, &qhi);
    for (int k = 0; k < 3; ++k) {
      worst_velocity_jump = std::max(worst_velocity_jump, std::abs(vhi[k] - vlo[k]));
    }
    const double jump = FrobeniusNorm(jhi - jlo);
    sum_jacobian_jump2 += jump * jump;
    worst_quintic_jump = std::max(worst_quintic_jump, FrobeniusNorm(qhi - qlo));
    // The jump is in the derivatives along the face normal only: the
    // columns j != axis (derivatives within the face) stay continuous.
    for (int j = 0; j < 3; ++j) {
      if (j == axis) continue;
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(jhi[j][k], jlo[j][k], 1e-6) << i;
    }
  }
  // C0 velocity: it moves by |J| 2 eps ~ 1e-8 across the face.
  EXPECT_LT(worst_velocity_jump, 1e-6);
  // The Jacobian's RMS jump is O(6 |g|) (measured 7.5); the quintic's is
  // |v''| 2 eps ~ 1e-7.
  EXPECT_GT(std::sqrt(sum_jacobian_jump2 / kPoints), 1.0);
  EXPECT_LT(worst_quintic_jump, 1e-5);
}

TEST(CurlNoise3, CubicFadeBatchEqualsPointwiseAndStaysDivergenceFree) {
  ExpectFadeBatchEqualsPointwiseAndDivergenceFree(NoiseFade::kCubic, 12);
}

TEST(CurlNoise3, FloatAgreesWithDouble) {
  const CurlNoise3<float> f(FourOctaves(8));
  const CurlNoise3<double> d(FourOctaves(8));
  SplitMix64 rng(8);
  for (int i = 0; i < 200; ++i) {
    const Vec3 x = RandomPoint(rng, 3);
    const glm::vec3 vf = f.Velocity(glm::vec3(x), 0.f);
    const Vec3 vd = d.Velocity(glm::dvec3(glm::vec3(x)), 0.0);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(vf[k], vd[k], 1e-4 * (1 + std::abs(vd[k])));
  }
}

TEST(CurlNoise3, TimeVaryingFieldIsDivergenceFreeAndChangesWithTime) {
  CurlNoiseParams p = FourOctaves(9);
  p.time_scale = 2.0;
  const CurlNoise3<double> field(p);
  EXPECT_TRUE(field.TimeDependent());
  SplitMix64 rng(10);
  double changed = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3 x = RandomPoint(rng, 3);
    const double t = rng.NextDouble() * 10;
    Mat3 j;
    field.VelocityJacobian(x, t, &j);
    const Mat3 fd = FiniteDifferenceJacobian(field, x, t, 1e-6);
    ASSERT_LT(FrobeniusNorm(j - fd), 1e-5 * (1 + FrobeniusNorm(j)));
    ASSERT_LT(std::abs(j[0][0] + j[1][1] + j[2][2]), 1e-12 * (1 + FrobeniusNorm(j)));
    changed += glm::length(field.Velocity(x, t) - field.Velocity(x, t + 1.0));
  }
  EXPECT_GT(changed / 200, 0.05);
}

CurlNoiseParams WithObstacles() {
  CurlNoiseParams p = FourOctaves(11);
  Shape sphere;
  sphere.kind = ShapeKind::kSphere;
  sphere.center = {0.3, -0.2, 0.1};
  sphere.radius = 0.8;
  Shape box;
  box.kind = ShapeKind::kBox;
  box.center = {3, 0, 0};
  box.half_extents = {0.5, 0.7, 0.4};
  Shape plane;
  plane.kind = ShapeKind::kPlane;
  plane.normal = {0, 1, 0};
  plane.offset = -3;
  p.obstacles.shapes = {sphere, box, plane};
  p.obstacles.influence = 0.6;
  return p;
}

TEST(CurlNoise3, ZeroNormalVelocityOnObstacleSurfaces) {
  const CurlNoiseParams p = WithObstacles();
  const CurlNoise3<double> field(p);
  const CurlNoise3<double> free_field(FourOctaves(11));
  const Obstacles<double, 3> obstacles(p.obstacles);
  SplitMix64 rng(12);
  double typical = 0;
  for (int i = 0; i < 300; ++i) {
    // Points on the sphere surface, on the box faces, on the plane.
    Vec3 x;
    const int which = i % 3;
    if (which == 0) {
      Vec3 dir = RandomPoint(rng, 1);
      x = Vec3(0.3, -0.2, 0.1) + glm::normalize(dir) * 0.8;
    } else if (which == 1) {
      x = Vec3(3, 0, 0) + Vec3(rng.NextDouble() - 0.5, rng.NextDouble() * 1.4 - 0.7, 0.4);
    } else {
      x = Vec3(rng.NextDouble() * 6 - 3, -3, rng.NextDouble() * 6 - 3);
    }
    double d = 1;
    std::array<double, 3> n{};
    obstacles.Distance(std::array<double, 3>{x.x, x.y, x.z}, &d, &n);
    ASSERT_NEAR(d, 0, 1e-12);
    const Vec3 v = field.Velocity(x, 0);
    typical += glm::length(free_field.Velocity(x, 0));
    ASSERT_NEAR(glm::dot(v, Vec3(n[0], n[1], n[2])), 0, 1e-12) << "point " << i;
    // Still divergence-free right at the surface.
    Mat3 j;
    field.VelocityJacobian(x, 0, &j);
    ASSERT_LT(std::abs(j[0][0] + j[1][1] + j[2][2]), 1e-12 * (1 + FrobeniusNorm(j)));
  }
  EXPECT_GT(typical / 300, 0.1);  // the free field is not trivially zero there
}

TEST(CurlNoise3, ObstacleFieldDivergenceFreeAndJacobianExactNearObstacles) {
  const CurlNoise3<double> field(WithObstacles());
  SplitMix64 rng(13);
  int tested = 0;
  for (int i = 0; i < 400; ++i) {
    const Vec3 x =
        Vec3(0.3, -0.2, 0.1) + glm::normalize(RandomPoint(rng, 1)) * (0.8 + 0.6 * rng.NextDouble());
    Mat3 j;
    field.VelocityJacobian(x, 0, &j);
    const double scale = 1 + FrobeniusNorm(j);
    const Mat3 fd = FiniteDifferenceJacobian(field, x, 0, 1e-5);
    ASSERT_LT(std::abs(fd[0][0] + fd[1][1] + fd[2][2]) / scale, 1e-4);
    // Jacobian check at h = 1e-6 (see JacobianMatchesFiniteDifferences).
    const Mat3 fd_fine = FiniteDifferenceJacobian(field, x, 0, 1e-6);
    ASSERT_LT(FrobeniusNorm(j - fd_fine) / scale, 1e-5) << i;
    ++tested;
  }
  EXPECT_EQ(tested, 400);
}

TEST(CurlNoise3, SpatialBandWeightsAnalyticCurlMatchesFiniteDifferenceCurl) {
  CurlNoiseParams p = FourOctaves(14);
  p.fbm.band_weights = {1.0, 0.5, 2.0, 1.0};
  p.fbm.region.enabled = true;
  p.fbm.region.center = {0.5, 0.0, -0.5};
  p.fbm.region.radius = 1.0;
  p.fbm.region.falloff = 0.8;
  p.fbm.region.band_gain = {1.0, 3.0, 4.0, 6.0};
  const CurlNoise3<double> field(p);
  SplitMix64 rng(15);
  const double h = 1e-5;
  double differs_from_unweighted = 0;
  const CurlNoise3<double> plain(FourOctaves(14));
  for (int i = 0; i < 400; ++i) {
    // Concentrate points in the blend shell, where ∇w is non-zero.
    const Vec3 x =
        Vec3(0.5, 0.0, -0.5) + glm::normalize(RandomPoint(rng, 1)) * (0.4 + 1.2 * rng.NextDouble());
    // Finite-difference curl of the finite-difference potential... the
    // potential is exposed on plain scalars, so difference it directly.
    auto psi = [&](const Vec3& q) {
      std::array<double, 3> out;
      field.PotentialS(std::array<double, 3>{q.x, q.y, q.z}, 0.0, &out);
      return out;
    };
    double dpsi[3][3];  // dpsi[c][k] = ∂ψ_c/∂x_k
    for (int k = 0; k < 3; ++k) {
      Vec3 xp = x, xm = x;
      xp[k] += h;
      xm[k] -= h;
      const auto a = psi(xp), b = psi(xm);
      for (int c = 0; c < 3; ++c) dpsi[c][k] = (a[c] - b[c]) / (2 * h);
    }
    const Vec3 fd_curl(dpsi[2][1] - dpsi[1][2], dpsi[0][2] - dpsi[2][0], dpsi[1][0] - dpsi[0][1]);
    const Vec3 v = field.Velocity(x, 0);
    ASSERT_LT(glm::length(v - fd_curl), 1e-6 * (1 + glm::length(v))) << i;
    Mat3 j;
    field.VelocityJacobian(x, 0, &j);
    ASSERT_LT(std::abs(j[0][0] + j[1][1] + j[2][2]), 1e-12 * (1 + FrobeniusNorm(j)));
    differs_from_unweighted += glm::length(v - plain.Velocity(x, 0));
  }
  EXPECT_GT(differs_from_unweighted / 400, 0.1);  // the weights really act
}

TEST(CurlNoise2, DivergenceFreeWithObstacleAndJacobianExact) {
  CurlNoiseParams p = FourOctaves(31);
  Shape circle;
  circle.kind = ShapeKind::kSphere;
  circle.center = {0.2, 0.1, 0};
  circle.radius = 0.7;
  Shape rect;
  rect.kind = ShapeKind::kBox;
  rect.center = {-2, 1, 0};
  rect.half_extents = {0.5, 0.3, 1};
  p.obstacles.shapes = {circle, rect};
  p.obstacles.influence = 0.5;
  const CurlNoise2<double> field(p);
  SplitMix64 rng(32);
  const double h = 1e-5;
  for (int i = 0; i < 400; ++i) {
    const glm::dvec2 x((rng.NextDouble() * 2 - 1) * 4, (rng.NextDouble() * 2 - 1) * 4);
    glm::dmat2 j;
    const glm::dvec2 v = field.VelocityJacobian(x, 0, &j);
    glm::dmat2 fd;
    for (int k = 0; k < 2; ++k) {
      glm::dvec2 xp = x, xm = x;
      xp[k] += h;
      xm[k] -= h;
      fd[k] = (field.Velocity(xp, 0) - field.Velocity(xm, 0)) / (2 * h);
    }
    const double scale =
        1 + std::abs(j[0][0]) + std::abs(j[1][1]) + std::abs(j[0][1]) + std::abs(j[1][0]);
    ASSERT_LT(std::abs(j[0][0] + j[1][1]), 1e-13 * scale);
    ASSERT_LT(std::abs(fd[0][0] + fd[1][1]) / scale, 1e-4);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) ASSERT_NEAR(j[a][b], fd[a][b], 1e-5 * scale);
    EXPECT_EQ(v, field.Velocity(x, 0));
  }
  // On the circle the flow is tangential.
  for (int i = 0; i < 100; ++i) {
    const double a = 2 * 3.141592653589793 * i / 100;
    const glm::dvec2 n(std::cos(a), std::sin(a));
    const glm::dvec2 x = glm::dvec2(0.2, 0.1) + 0.7 * n;
    EXPECT_NEAR(glm::dot(field.Velocity(x, 0), n), 0, 1e-12);
  }
}

TEST(AnalyticFields, RotationPointVortexAndSumAreExact) {
  const RotationField<double, 3> rot(Vec3(1, 2, 3), Vec3(0, 0, 2), 0.5);
  EXPECT_EQ(rot.Velocity(Vec3(2, 2, 7), 0), Vec3(0, 0.5, 0));
  Mat3 j;
  rot.VelocityJacobian(Vec3(5, -1, 0), 0, &j);
  EXPECT_EQ(j[0], Vec3(0, 0.5, 0));   // ∂v/∂x
  EXPECT_EQ(j[1], Vec3(-0.5, 0, 0));  // ∂v/∂y
  EXPECT_EQ(j[2], Vec3(0, 0, 0));

  const double gamma = 2.0, eps = 1e-3;
  const PointVortexField<double, 2> vortex(glm::dvec2(0, 0), Vec3(0, 0, 1), gamma, eps);
  const double r = 0.5;
  const glm::dvec2 v = vortex.Velocity(glm::dvec2(r, 0), 0);
  EXPECT_NEAR(v.x, 0, 1e-15);
  EXPECT_NEAR(v.y, gamma / (2 * 3.141592653589793) * r / (r * r + eps * eps), 1e-14);

  const PointVortexField<double, 3> line(Vec3(0, 0, 0), Vec3(0, 0, 1), gamma, 0.1);
  SplitMix64 rng(41);
  for (int i = 0; i < 100; ++i) {
    const Vec3 x = RandomPoint(rng, 2);
    const Mat3 fd = FiniteDifferenceJacobian(line, x, 0, 1e-6);
    line.VelocityJacobian(x, 0, &j);
    ASSERT_LT(FrobeniusNorm(j - fd), 1e-6 * (1 + FrobeniusNorm(j)));
    ASSERT_NEAR(j[0][0] + j[1][1] + j[2][2], 0, 1e-12);
    ASSERT_NEAR(line.Velocity(x, 0).z, 0, 1e-15);
  }

  FieldParams params;
  params.dimension = 3;
  params.terms.push_back(FieldTerm::CurlNoise(FourOctaves(42)));
  params.terms.push_back(FieldTerm::Uniform({0, 0.5, 0}));
  ASSERT_TRUE(ValidateFieldParams(params).ok());
  const auto plume = MakeField<double, 3>(params);
  const CurlNoise3<double> noise(FourOctaves(42));
  const Vec3 x(0.1, 0.2, 0.3);
  EXPECT_EQ(plume->Velocity(x, 0), noise.Velocity(x, 0) + Vec3(0, 0.5, 0));
}

TEST(FieldParams, InvalidValuesNameTheField) {
  FieldParams params;
  params.terms.push_back(FieldTerm::CurlNoise(FourOctaves(1)));
  EXPECT_TRUE(ValidateFieldParams(params).ok());

  auto expect_error = [](FieldParams p, const std::string& needle) {
    const absl::Status s = ValidateFieldParams(p);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << needle;
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
  };
  FieldParams bad = params;
  bad.terms[0].curl.fbm.octaves = 0;
  expect_error(bad, "field.terms[0].curl.fbm.octaves = 0 is out of range [1, 12]");
  bad = params;
  bad.terms[0].curl.fbm.frequency = std::nan("");
  expect_error(bad, "frequency = nan must be finite");
  bad = params;
  bad.terms[0].curl.fbm.lacunarity = 1.0;
  expect_error(bad, "lacunarity");
  bad = params;
  bad.terms[0].curl.obstacles.influence = 0;
  expect_error(bad, "obstacles.influence");
  bad = params;
  bad.terms[0].curl.obstacles.shapes.resize(1);
  bad.terms[0].curl.obstacles.shapes[0].radius = -1;
  expect_error(bad, "shapes[0].radius = -1");
  bad = params;
  bad.terms[0].curl.fbm.band_weights = {1, 2};
  expect_error(bad, "band_weights has 2 entries");
  bad = params;
  bad.dimension = 4;
  expect_error(bad, "field.dimension = 4");
  bad = params;
  bad.terms.clear();
  expect_error(bad, "terms has 0 entries");
  bad = params;
  bad.terms[0].kind = static_cast<FieldKind>(99);
  expect_error(bad, "kind = 99 is unknown");
  bad = params;
  bad.terms[0] = FieldTerm::Uniform({0, std::numeric_limits<double>::infinity(), 0});
  expect_error(bad, "velocity[1] = inf must be finite");
}

}  // namespace
}  // namespace eddy
