#include "server/field/obstacles.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "gtest/gtest.h"
#include "server/field/jet.h"
#include "server/util/rng.h"
#include "tests/field/random_point.h"

namespace eddy {
namespace {

using J1 = Jet1<double, 3>;

// Shapes by aggregate initialisation (kind, center, radius, half_extents,
// normal, offset): the fields a kind does not use keep their defaults.
Shape Sphere(std::array<double, 3> center, double radius) {
  return Shape{ShapeKind::kSphere, center, radius};
}
Shape Box(std::array<double, 3> center, std::array<double, 3> half_extents) {
  return Shape{ShapeKind::kBox, center, 0.5, half_extents};
}
Shape Plane(std::array<double, 3> normal, double offset) {
  return Shape{ShapeKind::kPlane, {0, 0, 0}, 0.5, {0.5, 0.5, 0.5}, normal, offset};
}

ObstacleParams Params(std::vector<Shape> shapes, double influence = 0.5) {
  ObstacleParams p;
  p.shapes = std::move(shapes);
  p.influence = influence;
  return p;
}

std::array<double, 3> A(const glm::dvec3& x) { return {x.x, x.y, x.z}; }

TEST(ObstacleRamp, IsBridsonsOddC1RampSaturatingAtOne) {
  EXPECT_EQ(ObstacleRamp(0.0), 0.0);
  EXPECT_EQ(ObstacleRamp(1.0), 1.0);
  EXPECT_EQ(ObstacleRamp(-1.0), -1.0);
  EXPECT_EQ(ObstacleRamp(3.5), 1.0);
  EXPECT_EQ(ObstacleRamp(-7.0), -1.0);
  using J = Jet1<double, 1>;
  const double h = 1e-6;
  for (double s = -0.95; s < 1; s += 0.05) {
    EXPECT_NEAR(ObstacleRamp(s), 15.0 / 8 * s - 10.0 / 8 * s * s * s + 3.0 / 8 * std::pow(s, 5),
                1e-15);
    EXPECT_EQ(ObstacleRamp(-s), -ObstacleRamp(s));
    const J r = ObstacleRamp(J::Variable(s, 0));
    EXPECT_EQ(r.v, ObstacleRamp(s));
    EXPECT_NEAR(r.d[0], (ObstacleRamp(s + h) - ObstacleRamp(s - h)) / (2 * h), 1e-8) << s;
  }
  // The slope vanishes at ±1, so the ramp joins the constant parts C1.
  EXPECT_NEAR(ObstacleRamp(J::Variable(1 - 1e-9, 0)).d[0], 0.0, 1e-12);
  EXPECT_NEAR(ObstacleRamp(J::Variable(-1 + 1e-9, 0)).d[0], 0.0, 1e-12);
}

TEST(Obstacles, SignedDistancesOfSphereBoxAndPlane) {
  const Obstacles<double, 3> sphere(Params({Sphere({1, 2, 3}, 2)}));
  EXPECT_DOUBLE_EQ(sphere.Distance({1, 2, 3}), -2.0);  // the centre
  EXPECT_DOUBLE_EQ(sphere.Distance({4, 2, 3}), 1.0);
  EXPECT_DOUBLE_EQ(sphere.Distance({1, 2, 2}), -1.0);

  const Obstacles<double, 3> box(Params({Box({0, 0, 0}, {1, 2, 3})}));
  EXPECT_DOUBLE_EQ(box.Distance({0, 0, 0}), -1.0);  // nearest face: x = ±1
  EXPECT_DOUBLE_EQ(box.Distance({0, 1.5, 0}), -0.5);
  EXPECT_DOUBLE_EQ(box.Distance({3, 0, 0}), 2.0);                // facing a face
  EXPECT_DOUBLE_EQ(box.Distance({4, 6, 0}), 5.0);                // facing an edge: |(3, 4)|
  EXPECT_DOUBLE_EQ(box.Distance({-2, -3, -4}), std::sqrt(3.0));  // facing a corner

  // The normal is normalised on use: n = (0, 3, 4) / 5, n·x = offset.
  const Obstacles<double, 3> plane(Params({Plane({0, 3, 4}, 1)}));
  EXPECT_NEAR(plane.Distance({7, 0.6, 0.8}), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(plane.Distance({0, 0, 0}), -1.0);
  EXPECT_DOUBLE_EQ(plane.Distance({0, 3, 4}), 4.0);

  // In 2D a circle, a rectangle and a line, ignoring z.
  const Obstacles<double, 2> shapes2(Params({Sphere({0, 0, 9}, 1), Box({5, 0, 9}, {1, 1, 0.1})}));
  EXPECT_DOUBLE_EQ(shapes2.Distance({0, 2}), 1.0);
  EXPECT_DOUBLE_EQ(shapes2.Distance({7, 0}), 1.0);
}

TEST(Obstacles, UnionTakesTheNearestShape) {
  const Obstacles<double, 3> both(Params({Sphere({0, 0, 0}, 1), Box({5, 0, 0}, {1, 1, 1})}));
  EXPECT_DOUBLE_EQ(both.Distance({2, 0, 0}), 1.0);    // sphere and box both at 1
  EXPECT_DOUBLE_EQ(both.Distance({1.5, 0, 0}), 0.5);  // the sphere
  EXPECT_DOUBLE_EQ(both.Distance({3.5, 0, 0}), 0.5);  // the box
  EXPECT_DOUBLE_EQ(both.Distance({5, 0, 0}), -1.0);   // inside the box
}

// The plain Distance (no normal) is the value of the full one, bit for bit,
// for unions of every shape, in float and double, inside and out.
template <typename T>
void ExpectPlainDistanceIsTheFullOnesValue() {
  const Obstacles<T, 3> shapes(Params(
      {Sphere({0.5, 0, 0}, 0.7), Box({-1, 0.5, 0}, {0.4, 0.3, 0.5}), Plane({0.2, 1, -0.3}, -1.5)}));
  SplitMix64 rng(77);
  for (int i = 0; i < 3000; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 2);
    const std::array<T, 3> x = {T(q.x), T(q.y), T(q.z)};
    T d = 0;
    std::array<T, 3> n{};
    shapes.Distance(x, &d, &n);
    const T plain = shapes.Distance(x);
    ASSERT_EQ(std::memcmp(&plain, &d, sizeof d), 0) << i << ": " << plain << " vs " << d;
  }
  // The sphere's centre and a box's centre (zero radius vectors, ties).
  for (const std::array<T, 3>& x :
       {std::array<T, 3>{T(0.5), T(0), T(0)}, std::array<T, 3>{T(-1), T(0.5), T(0)}}) {
    T d = 0;
    std::array<T, 3> n{};
    shapes.Distance(x, &d, &n);
    EXPECT_EQ(shapes.Distance(x), d);
  }
}

TEST(Obstacles, PlainDistanceIsTheFullOnesValueBitForBit) {
  ExpectPlainDistanceIsTheFullOnesValue<float>();
  ExpectPlainDistanceIsTheFullOnesValue<double>();
}

TEST(Obstacles, NormalIsTheUnitGradientOfTheDistance) {
  const Obstacles<double, 3> obstacles(Params(
      {Sphere({0.3, -0.2, 0.1}, 0.8), Box({3, 0, 0}, {0.5, 0.7, 0.4}), Plane({0, 1, 0}, -3)}));
  SplitMix64 rng(51);
  const double h = 1e-6;
  int checked = 0;
  for (int i = 0; i < 600; ++i) {
    const glm::dvec3 x = RandomPoint(rng, 4);
    double d;
    std::array<double, 3> n;
    obstacles.Distance(A(x), &d, &n);
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-12) << i;
    // The jet's gradient of d is n; central differences agree away from
    // the medial surfaces, where d is only C0 (skip points near a tie).
    J1 dj;
    std::array<J1, 3> nj;
    obstacles.Distance(
        std::array<J1, 3>{J1::Variable(x.x, 0), J1::Variable(x.y, 1), J1::Variable(x.z, 2)}, &dj,
        &nj);
    EXPECT_EQ(dj.v, d);
    bool smooth = true;
    double fd[3];
    for (int k = 0; k < 3; ++k) {
      glm::dvec3 xp = x, xm = x;
      xp[k] += h;
      xm[k] -= h;
      fd[k] = (obstacles.Distance(A(xp)) - obstacles.Distance(A(xm))) / (2 * h);
      smooth = smooth && std::abs(fd[k] - dj.d[k]) < 1e-6;
    }
    if (!smooth) continue;  // a kink of the union or of the box's distance
    ++checked;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(dj.d[k], n[k], 1e-12) << i;
      EXPECT_NEAR(fd[k], n[k], 1e-6) << i;
    }
  }
  EXPECT_GT(checked, 550);  // kinks are a thin set
}

TEST(Obstacles, ModulationRemovesTheNormalPartOnTheSurfaceAndNothingFarAway) {
  const double influence = 0.6;
  const Obstacles<double, 3> obstacles(Params({Sphere({0, 0, 0}, 1)}, influence));
  const Obstacles<double, 2> obstacles2(Params({Sphere({0, 0, 0}, 1)}, influence));
  SplitMix64 rng(52);
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 dir = glm::normalize(RandomPoint(rng, 1));
    const glm::dvec3 psi0 = RandomPoint(rng, 2);
    // On the surface (d = 0, α = 0) ψ' = n (n·ψ): parallel to n, and its
    // tangential part is zero.
    std::array<double, 3> psi = A(psi0);
    ModulatePotential3(obstacles, A(dir), &psi);
    const glm::dvec3 on(psi[0], psi[1], psi[2]);
    EXPECT_NEAR(glm::length(on - dir * glm::dot(psi0, dir)), 0.0, 1e-12) << i;
    // Beyond the influence distance (α = 1) ψ is unchanged.
    psi = A(psi0);
    ModulatePotential3(obstacles, A(dir * (1 + influence + 0.1)), &psi);
    EXPECT_EQ(glm::dvec3(psi[0], psi[1], psi[2]), psi0) << i;
    // 2D: ψ' = r(d/d0) ψ, so 0 on the circle and ψ beyond the influence.
    const glm::dvec2 dir2 = glm::normalize(glm::dvec2(dir.x, dir.y));
    double psi2 = psi0.x;
    ModulatePotential2(obstacles2, std::array<double, 2>{dir2.x, dir2.y}, &psi2);
    EXPECT_NEAR(psi2, 0.0, 1e-14) << i;  // d is 0 to rounding
    psi2 = psi0.x;
    const glm::dvec2 far = dir2 * (1 + influence + 0.1);
    ModulatePotential2(obstacles2, std::array<double, 2>{far.x, far.y}, &psi2);
    EXPECT_EQ(psi2, psi0.x);
  }
}

// The modulation is skipped exactly where the ramp is 1: from d = d0 out.
// There a jet potential keeps its value and derivatives bit for bit; just
// inside the band both change.
TEST(Obstacles, InfluenceBandEndsWhereTheRampReachesOne) {
  const double influence = 0.5;
  const Obstacles<double, 3> obstacles(Params({Sphere({0, 0, 0}, 1)}, influence));
  using J = Jet1<double, 3>;
  auto at = [](double x) {
    return std::array<J, 3>{J::Variable(x, 0), J::Variable(0, 1), J::Variable(0, 2)};
  };
  auto psi0 = [] {
    std::array<J, 3> psi;
    for (int c = 0; c < 3; ++c) {
      psi[c].v = 0.3 * (c + 1);
      for (int k = 0; k < 3; ++k) psi[c].d[k] = 0.1 * (c + 1) - 0.2 * k;
    }
    return psi;
  };
  EXPECT_FALSE(obstacles.Influences(at(1.5)));  // d = d0: r(1) = 1
  EXPECT_FALSE(obstacles.Influences(at(3)));
  EXPECT_TRUE(obstacles.Influences(at(1.4999)));
  EXPECT_TRUE(obstacles.Influences(at(0.2)));  // inside the sphere
  std::array<J, 3> psi = psi0();
  ModulatePotential3(obstacles, at(1.5), &psi);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(psi[c].v, psi0()[c].v);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(psi[c].d[k], psi0()[c].d[k]);
  }
  psi = psi0();
  ModulatePotential3(obstacles, at(1.4), &psi);
  EXPECT_NE(psi[1].v, psi0()[1].v);  // the tangential part is damped
  EXPECT_NE(psi[1].d[0], psi0()[1].d[0]);
}

// MayInfluenceBlock never drops a point Influences() keeps (the batch
// velocity would lose the modulation there), and drops nearly all others.
template <typename T>
void ExpectMayInfluenceContainsTheBand(const ObstacleParams& params, const char* name) {
  const Obstacles<T, 3> obstacles(params);
  const Obstacles<double, 3> exact(params);
  SplitMix64 rng(7);
  constexpr int kBlock = 64;
  int influenced = 0, kept = 0, total = 0;
  for (int block = 0; block < 200; ++block) {
    T x[3][kBlock];
    for (int i = 0; i < kBlock; ++i) {
      glm::dvec3 p = RandomPoint(rng, 2.5);
      if (i % 4 == 0) {
        // Points within rounding of the band's edge, d = d0 (1 + e).
        std::array<double, 3> q = A(p), n{};
        double d = 0;
        exact.Distance(q, &d, &n);
        const double e = (static_cast<int>(rng.Next() % 9) - 4) * 1e-7;
        p += (params.influence * (1 + e) - d) * glm::dvec3(n[0], n[1], n[2]);
      }
      for (int k = 0; k < 3; ++k) x[k][i] = static_cast<T>(p[k]);
    }
    x[0][block % kBlock] = std::numeric_limits<T>::quiet_NaN();
    x[1][(block + 1) % kBlock] = std::numeric_limits<T>::infinity();
    uint8_t may[kBlock];
    const T* const xs[3] = {x[0], x[1], x[2]};
    obstacles.MayInfluenceBlock(kBlock, xs, may);
    for (int i = 0; i < kBlock; ++i) {
      const bool in = obstacles.Influences(std::array<T, 3>{x[0][i], x[1][i], x[2][i]});
      ASSERT_TRUE(!in || may[i]) << name << " drops (" << x[0][i] << ", " << x[1][i] << ", "
                                 << x[2][i] << ")";
      influenced += in;
      kept += may[i] != 0;
      ++total;
    }
  }
  EXPECT_GT(influenced, total / 50) << name;  // not vacuous
  // And it filters: it keeps little beyond the band and the quarter of the
  // points placed on the band's edge.
  EXPECT_LT(kept, influenced + total / 4 + total / 20) << name;
  EXPECT_LT(kept, total) << name;
}

TEST(Obstacles, MayInfluenceBlockKeepsEveryPointOfTheBand) {
  const std::vector<std::pair<const char*, ObstacleParams>> cases = {
      {"sphere", Params({Sphere({0.2, -0.1, 0.3}, 0.7)})},
      {"box", Params({Box({-0.3, 0.2, 0.1}, {0.6, 0.3, 0.9})})},
      {"plane", Params({Plane({0.3, 1, -0.2}, 0.4)})},
      {"union", Params({Sphere({1, 1, 1}, 0.4), Box({-1, 0, 0}, {0.3, 0.5, 0.2}),
                        Plane({0, 0, 1}, -1.8)},
                       0.3)},
  };
  for (const auto& [name, params] : cases) {
    ExpectMayInfluenceContainsTheBand<float>(params, name);
    ExpectMayInfluenceContainsTheBand<double>(params, name);
  }
}

TEST(Obstacles, InvalidParamsNameTheField) {
  auto expect_error = [](const ObstacleParams& p, int dimension, const std::string& needle) {
    const absl::Status s = ValidateObstacleParams(p, dimension, "obstacles.");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << needle;
    EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
  };
  EXPECT_TRUE(ValidateObstacleParams(Params({Sphere({0, 0, 0}, 1), Plane({0, 0, 1}, 0)}), 3).ok());
  expect_error(Params({}, 0), 3, "obstacles.influence = 0");
  expect_error(Params(std::vector<Shape>(kMaxShapes + 1)), 3, "obstacles.shapes has 65 entries");
  expect_error(Params({Sphere({0, 0, 0}, -1)}), 3, "obstacles.shapes[0].radius = -1");
  expect_error(Params({Sphere({0, 0, 0}, 1), Box({0, 0, 0}, {1, 0, 1})}), 3,
               "obstacles.shapes[1].half_extents[1] = 0");
  expect_error(Params({Sphere({2e6, 0, 0}, 1)}), 3, "obstacles.shapes[0].center[0] = 2e+06");
  // A plane whose normal is along z has no direction in 2D.
  expect_error(Params({Plane({0, 0, 1}, 0)}), 2,
               "obstacles.shapes[0].normal has zero length in 2D");
  Shape unknown;
  unknown.kind = static_cast<ShapeKind>(9);
  expect_error(Params({unknown}), 3, "obstacles.shapes[0].kind = 9 is unknown");
}

}  // namespace
}  // namespace eddy
