// The plain noise vector field (noise_vector.h): its channels are curl
// noise's potential channels, its Jacobian is exact, and its divergence is
// not zero (curl noise's is).

#include "server/field/noise_vector.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "server/field/curl.h"
#include "server/field/field_params.h"
#include "server/field/simd.h"
#include "server/util/rng.h"
#include "tests/field/random_point.h"

namespace eddy {
namespace {

CurlNoiseParams TwoOctaves(uint64_t seed) {
  CurlNoiseParams p;
  p.seed = seed;
  p.fbm.octaves = 2;
  p.fbm.frequency = 0.8;
  return p;
}

template <typename T>
bool SameBits(T a, T b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

template <typename T, int D>
glm::vec<D, T> PointOf(const glm::dvec3& q) {
  glm::vec<D, T> x;
  for (int k = 0; k < D; ++k) x[k] = static_cast<T>(q[k]);
  return x;
}

// Central differences of the velocity, column j = ∂v/∂x_j.
template <typename T, int D>
glm::mat<D, D, T> FiniteDifferenceJacobian(const VelocityField<T, D>& f, glm::vec<D, T> x, T h) {
  glm::mat<D, D, T> j;
  for (int k = 0; k < D; ++k) {
    glm::vec<D, T> xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    j[k] = (f.Velocity(xp, 0) - f.Velocity(xm, 0)) / (T(2) * h);
  }
  return j;
}

TEST(NoiseVector, ThreeDChannelsAreCurlNoisesPotentialChannelsBitForBit) {
  // The potential of CurlNoise3 at a point, by the scalar point kernel that
  // the SIMD kernels equal bit for bit (fbm.h), on curl.h's channel seeds.
  const CurlNoiseParams p = TwoOctaves(7);
  const NoiseVectorField<double, 3> field(p);
  const CurlNoise3<double> curl(p);
  const FbmBands<double> bands(p.fbm);
  const Permutation perm[3] = {Permutation(Permutation::ChannelSeed(7, 0)),
                               Permutation(Permutation::ChannelSeed(7, 1)),
                               Permutation(Permutation::ChannelSeed(7, 2))};
  const Permutation* const perms[3] = {&perm[0], &perm[1], &perm[2]};
  SplitMix64 rng(1);
  for (int i = 0; i < 300; ++i) {
    const glm::dvec3 x = RandomPoint(rng, 5);
    double value[3];
    glm::dvec3 gradient[3];
    FbmGradient3<double, 3>(bands, perms, x, value, gradient);
    const glm::dvec3 v = field.Velocity(x, 0);
    std::array<double, 3> psi;
    curl.PotentialS(std::array<double, 3>{x.x, x.y, x.z}, 0.0, &psi);
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(SameBits(v[c], value[c])) << i << " channel " << c;
      // CurlNoise3's own potential (FbmNoise on scalars): equal to rounding.
      ASSERT_NEAR(v[c], psi[c], 1e-14) << i << " channel " << c;
    }
  }
}

TEST(NoiseVector, TwoDChannelsAreTheNoisesOfChannelSeedsZeroAndOne) {
  // Channel 0 is CurlNoise2's potential (ChannelSeed(s, 0) = s); channel 1
  // the same fBm on ChannelSeed(s, 1). Independently: FbmNoise on scalars.
  const CurlNoiseParams p = TwoOctaves(9);
  const NoiseVectorField<double, 2> field(p);
  const CurlNoise2<double> curl(p);
  const FbmBands<double> bands(p.fbm);
  const Permutation second(Permutation::ChannelSeed(9, 1));
  SplitMix64 rng(2);
  for (int i = 0; i < 300; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 5);
    const glm::dvec2 v = field.Velocity(glm::dvec2(q.x, q.y), 0);
    const std::array<double, 2> x = {q.x, q.y};
    ASSERT_NEAR(v.x, curl.PotentialS(x, 0.0), 1e-14) << i;
    ASSERT_NEAR(v.y, FbmNoise<2>(bands, second, x, false, 0.0), 1e-14) << i;
  }
  EXPECT_NE(field.Velocity(glm::dvec2(0.3, 0.4), 0).x, field.Velocity(glm::dvec2(0.3, 0.4), 0).y);
}

// The analytic Jacobian against central differences with h = 1e-4 in
// double: the error is h^2/6 |v'''| ~ 1e-8 |v'''| (|v'''| is a few hundred
// for frequency 0.8 * 2 and a C2 fade: f^3 * O(30)), plus rounding
// 1e-16/h = 1e-12; within h of a lattice face v''' jumps, which makes the
// error O(h^2) still (v'' is continuous). 1e-5 relative covers both.
template <int D>
void ExpectJacobianMatchesCentralDifferences(const CurlNoiseParams& p) {
  const NoiseVectorField<double, D> field(p);
  SplitMix64 rng(3);
  for (int i = 0; i < 300; ++i) {
    const glm::vec<D, double> x = PointOf<double, D>(RandomPoint(rng, 4));
    glm::mat<D, D, double> j;
    const glm::vec<D, double> v = field.VelocityJacobian(x, 0, &j);
    const glm::vec<D, double> u = field.Velocity(x, 0);
    const glm::mat<D, D, double> fd = FiniteDifferenceJacobian<double, D>(field, x, 1e-4);
    double norm = 0;
    for (int a = 0; a < D; ++a) {
      ASSERT_TRUE(SameBits(v[a], u[a])) << i;
      for (int b = 0; b < D; ++b) norm += j[a][b] * j[a][b];
    }
    for (int a = 0; a < D; ++a) {
      for (int b = 0; b < D; ++b) {
        ASSERT_NEAR(j[a][b], fd[a][b], 1e-5 * (1 + std::sqrt(norm))) << i << " " << a << b;
      }
    }
  }
}

TEST(NoiseVector, JacobianMatchesCentralDifferences3D) {
  ExpectJacobianMatchesCentralDifferences<3>(TwoOctaves(4));
}
TEST(NoiseVector, JacobianMatchesCentralDifferences2D) {
  ExpectJacobianMatchesCentralDifferences<2>(TwoOctaves(4));
}
TEST(NoiseVector, JacobianMatchesCentralDifferencesWithTimeRegionAndObstacle) {
  CurlNoiseParams p = TwoOctaves(5);
  p.time_scale = 2;
  p.fbm.region.enabled = true;
  p.fbm.region.radius = 1.5;
  p.fbm.region.falloff = 1;
  p.obstacles.shapes.resize(1);
  p.obstacles.shapes[0].kind = ShapeKind::kSphere;
  p.obstacles.shapes[0].radius = 1;
  p.obstacles.influence = 1.5;
  ExpectJacobianMatchesCentralDifferences<3>(p);
  ExpectJacobianMatchesCentralDifferences<2>(p);
}

// The divergence is the Jacobian's trace; over a grid its RMS is O(|∇ψ|)
// for the noise vector field and rounding for curl noise.
TEST(NoiseVector, DivergenceIsNotZeroWhereCurlNoisesIs) {
  const CurlNoiseParams p = TwoOctaves(6);
  const NoiseVectorField<double, 3> noise(p);
  const CurlNoise3<double> curl(p);
  double noise_div2 = 0, curl_div2 = 0, fd_err = 0;
  int n = 0;
  for (int a = 0; a < 8; ++a) {
    for (int b = 0; b < 8; ++b) {
      for (int c = 0; c < 8; ++c, ++n) {
        const glm::dvec3 x(-2 + a * 0.53, -2 + b * 0.53, -2 + c * 0.53);
        glm::dmat3 j, jc;
        noise.VelocityJacobian(x, 0, &j);
        curl.VelocityJacobian(x, 0, &jc);
        const double div = j[0][0] + j[1][1] + j[2][2];
        noise_div2 += div * div;
        curl_div2 += std::pow(jc[0][0] + jc[1][1] + jc[2][2], 2);
        // The trace equals the divergence by differences (error O(h^2)).
        const glm::dmat3 fd = FiniteDifferenceJacobian<double, 3>(noise, x, 1e-4);
        fd_err = std::max(fd_err, std::abs(div - (fd[0][0] + fd[1][1] + fd[2][2])));
      }
    }
  }
  const double noise_rms = std::sqrt(noise_div2 / n), curl_rms = std::sqrt(curl_div2 / n);
  // |∇ψ| ~ f * |noise gradient| ~ 0.8 * 1: the RMS divergence is of that
  // order (0.1 is far from anything rounding could give); curl noise's is
  // rounding of a few hundred operations on O(1) values.
  EXPECT_GT(noise_rms, 0.1);
  EXPECT_LT(curl_rms, 1e-13);
  EXPECT_LT(fd_err, 1e-6);
}

// VelocityBatch and VelocityJacobianBatch equal the per-point calls bit for
// bit, in float and double, 2D and 3D, with and without an obstacle (whose
// band takes the jet path), over several blocks (kSize = 64).
template <typename T, int D>
void ExpectBatchEqualsPointwise(const CurlNoiseParams& p) {
  const NoiseVectorField<T, D> field(p);
  const int n = 150;
  std::vector<T> x[D], v[D], w[D];
  SplitMix64 rng(8);
  for (int k = 0; k < D; ++k) x[k].resize(n), v[k].resize(n), w[k].resize(n);
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 3);
    for (int k = 0; k < D; ++k) x[k][i] = static_cast<T>(q[k]);
  }
  ConstSoaView<T, D> in;
  SoaView<T, D> out, out2;
  for (int k = 0; k < D; ++k) in.axis[k] = x[k].data(), out.axis[k] = v[k].data();
  for (int k = 0; k < D; ++k) out2.axis[k] = w[k].data();
  in.size = out.size = out2.size = n;
  std::vector<glm::mat<D, D, T>> jac(n);
  field.VelocityBatch(in, T(0.5), out);
  field.VelocityJacobianBatch(in, T(0.5), out2, jac.data());
  for (int i = 0; i < n; ++i) {
    glm::vec<D, T> q;
    for (int k = 0; k < D; ++k) q[k] = x[k][i];
    glm::mat<D, D, T> j;
    const glm::vec<D, T> u = field.VelocityJacobian(q, T(0.5), &j);
    const glm::vec<D, T> u2 = field.Velocity(q, T(0.5));
    for (int k = 0; k < D; ++k) {
      ASSERT_TRUE(SameBits(v[k][i], u2[k])) << i;
      ASSERT_TRUE(SameBits(w[k][i], u[k])) << i;
      ASSERT_TRUE(SameBits(u[k], u2[k])) << i;
      for (int l = 0; l < D; ++l) ASSERT_TRUE(SameBits(jac[i][k][l], j[k][l])) << i;
    }
  }
}

CurlNoiseParams WithObstacle() {
  CurlNoiseParams p = TwoOctaves(10);
  p.time_scale = 1;
  p.obstacles.shapes.resize(1);
  p.obstacles.shapes[0].kind = ShapeKind::kSphere;
  p.obstacles.shapes[0].radius = 0.8;
  return p;
}

TEST(NoiseVector, BatchEqualsPointwiseBitForBit) {
  ExpectBatchEqualsPointwise<float, 3>(TwoOctaves(10));
  ExpectBatchEqualsPointwise<double, 3>(TwoOctaves(10));
  ExpectBatchEqualsPointwise<float, 2>(TwoOctaves(10));
  ExpectBatchEqualsPointwise<double, 2>(TwoOctaves(10));
  ExpectBatchEqualsPointwise<float, 3>(WithObstacle());
  ExpectBatchEqualsPointwise<double, 2>(WithObstacle());
}

// Every SIMD target this machine runs gives the scalar target's bits for
// the velocity and Jacobian (fbm_kernels.h's rule), obstacles included.
template <typename T, int D>
void ExpectEveryTargetGivesTheScalarTargetsBits(const CurlNoiseParams& p) {
  const NoiseVectorField<T, D> field(p);
  const int n = 100;
  std::vector<T> x[D];
  SplitMix64 rng(14);
  for (int k = 0; k < D; ++k) x[k].resize(n);
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 3);
    for (int k = 0; k < D; ++k) x[k][i] = static_cast<T>(q[k]);
  }
  auto run = [&] {
    std::vector<T> v[D];
    ConstSoaView<T, D> in;
    SoaView<T, D> out;
    for (int k = 0; k < D; ++k) {
      v[k].resize(n);
      in.axis[k] = x[k].data();
      out.axis[k] = v[k].data();
    }
    in.size = out.size = n;
    std::vector<glm::mat<D, D, T>> jac(n);
    field.VelocityJacobianBatch(in, T(0.5), out, jac.data());
    std::vector<T> all;
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < D; ++k) {
        all.push_back(v[k][i]);
        for (int l = 0; l < D; ++l) all.push_back(jac[i][k][l]);
      }
    }
    return all;
  };
  ASSERT_TRUE(UseSimdTarget(SimdTarget::kScalar).ok());
  const std::vector<T> scalar = run();
  for (SimdTarget t : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(t));
    ASSERT_TRUE(UseSimdTarget(t).ok());
    const std::vector<T> v = run();
    ASSERT_EQ(v.size(), scalar.size());
    for (size_t i = 0; i < v.size(); ++i) ASSERT_TRUE(SameBits(v[i], scalar[i])) << i;
  }
}

// Leaves the process on the best target even when an assertion above
// returns early from the target loop.
class NoiseVectorSimd : public ::testing::Test {
 protected:
  void TearDown() override { ASSERT_TRUE(UseSimdTarget(SimdTarget::kAuto).ok()); }
};

TEST_F(NoiseVectorSimd, EveryTargetGivesTheScalarTargetsBits) {
  CurlNoiseParams cubic = WithObstacle();
  cubic.fbm.fade = NoiseFade::kCubic;
  ExpectEveryTargetGivesTheScalarTargetsBits<float, 3>(TwoOctaves(14));
  ExpectEveryTargetGivesTheScalarTargetsBits<double, 3>(WithObstacle());
  ExpectEveryTargetGivesTheScalarTargetsBits<float, 2>(cubic);
  ExpectEveryTargetGivesTheScalarTargetsBits<double, 2>(TwoOctaves(14));
}

TEST(NoiseVector, FloatAgreesWithDouble) {
  const NoiseVectorField<float, 3> f(TwoOctaves(11));
  const NoiseVectorField<double, 3> d(TwoOctaves(11));
  SplitMix64 rng(11);
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 x = glm::dvec3(glm::vec3(RandomPoint(rng, 3)));
    const glm::vec3 vf = f.Velocity(glm::vec3(x), 0.f);
    const glm::dvec3 vd = d.Velocity(x, 0.0);
    // Float rounding of a few dozen operations on values of order 1.
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(vf[k], vd[k], 1e-5) << i;
  }
}

TEST(NoiseVector, ObstacleRampStopsTheFlowOnTheSurfaceButNotTangentially) {
  CurlNoiseParams p = TwoOctaves(12);
  p.obstacles.shapes.resize(1);
  p.obstacles.shapes[0].kind = ShapeKind::kSphere;
  p.obstacles.shapes[0].radius = 1;
  p.obstacles.influence = 0.5;
  const NoiseVectorField<double, 3> field(p);
  CurlNoiseParams free = p;
  free.obstacles.shapes.clear();
  const NoiseVectorField<double, 3> unobstructed(free);
  SplitMix64 rng(12);
  double worst_surface = 0, normal_near = 0;
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 n = glm::normalize(RandomPoint(rng, 1));
    worst_surface = std::max(worst_surface, glm::length(field.Velocity(n, 0)));
    // Half the influence distance out: v = r(0.5) v_free, r(0.5) = 0.7773...
    const glm::dvec3 x = n * 1.25;
    const glm::dvec3 v = field.Velocity(x, 0), u = unobstructed.Velocity(x, 0);
    const double r = ObstacleRamp(0.5);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(v[k], r * u[k], 1e-12) << i;
    normal_near = std::max(normal_near, std::abs(glm::dot(v, n)));
  }
  // |v| <= |v'| |d| on the surface up to the rounding of d ~ 1e-16.
  EXPECT_LT(worst_surface, 1e-14);
  // The normal component is not removed: the flow does not go around.
  EXPECT_GT(normal_near, 0.1);
  // Far from it the field is the unobstructed one, bit for bit.
  EXPECT_EQ(field.Velocity(glm::dvec3(3, 0, 0), 0), unobstructed.Velocity(glm::dvec3(3, 0, 0), 0));
}

TEST(NoiseVector, FieldParamsMakeAndValidateIt) {
  FieldParams params;
  params.terms.push_back(FieldTerm::NoiseVector(TwoOctaves(13)));
  ASSERT_TRUE(ValidateFieldParams(params).ok());
  EXPECT_EQ(FieldKindName(FieldKind::kNoiseVector), "noise-vector");
  const std::unique_ptr<VelocityField<double, 3>> f = MakeField<double, 3>(params);
  const NoiseVectorField<double, 3> direct(TwoOctaves(13));
  EXPECT_EQ(f->Velocity(glm::dvec3(0.1, 0.2, 0.3), 0),
            direct.Velocity(glm::dvec3(0.1, 0.2, 0.3), 0));
  EXPECT_FALSE(f->TimeDependent());
  params.dimension = 2;
  EXPECT_TRUE(ValidateFieldParams(params).ok());
  EXPECT_NE((MakeField<float, 2>(params)), nullptr);

  FieldParams bad = params;
  bad.terms[0].curl.fbm.octaves = 0;
  absl::Status s = ValidateFieldParams(bad);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("field.terms[0].curl.fbm.octaves = 0"), std::string::npos) << s;
  bad = params;
  bad.terms[0].curl.time_scale = std::numeric_limits<double>::quiet_NaN();
  s = ValidateFieldParams(bad);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("field.terms[0].curl.time_scale"), std::string::npos) << s;
}

TEST(FieldParams, IsDivergenceFreeUnlessATermIsTheNoiseVectorField) {
  FieldParams p = DefaultFieldParams(3);
  EXPECT_TRUE(IsDivergenceFree(p));
  p.terms.push_back(FieldTerm::Uniform({1, 0, 0}));
  p.terms.push_back(FieldTerm::Rotation({0, 0, 0}, 1));
  EXPECT_TRUE(IsDivergenceFree(p));
  p.terms.push_back(FieldTerm::NoiseVector(CurlNoiseParams{}));
  EXPECT_FALSE(IsDivergenceFree(p));
  p.terms = {FieldTerm::NoiseVector(CurlNoiseParams{})};
  EXPECT_FALSE(IsDivergenceFree(p));
}

}  // namespace
}  // namespace eddy
