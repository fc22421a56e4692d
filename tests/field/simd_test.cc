// The SIMD kernels (fbm_kernels.h) on every target this machine runs
// (simd.h): the same bits as the scalar target and as the scalar point
// kernel FbmGradient3, for float and double, and the values of FbmNoise on
// jets to rounding.

#include "server/field/simd.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "glm/glm.hpp"
#include "gtest/gtest.h"
#include "server/field/curl.h"
#include "server/field/fbm.h"
#include "server/field/fbm_kernels.h"
#include "server/field/permutation.h"
#include "server/util/rng.h"
#include "tests/field/random_point.h"

namespace eddy {
namespace {

// Every test leaves the process on the best target.
class Simd : public ::testing::Test {
 protected:
  void TearDown() override { ASSERT_TRUE(UseSimdTarget(SimdTarget::kAuto).ok()); }
};

// Runs body() once on every target this machine runs, named in failures.
template <typename Body>
void ForEachTarget(Body&& body) {
  for (SimdTarget t : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(t));
    ASSERT_TRUE(UseSimdTarget(t).ok());
    body();
  }
}

// One kernel configuration.
struct Case {
  std::string name;
  int dims = 3;
  int channels = 3;
  bool has_time = false;
  NoiseFade fade = NoiseFade::kQuintic;
  bool region = false;
};

std::string FadeName(NoiseFade fade) {
  switch (fade) {
    case NoiseFade::kQuintic:
      return " quintic";
    case NoiseFade::kNonic:
      return " nonic";
    case NoiseFade::kCubic:
      return " cubic";
  }
  return " ?";
}

std::vector<Case> Cases() {
  std::vector<Case> cases;
  for (int dims : {2, 3}) {
    for (bool time : {false, true}) {
      for (NoiseFade fade : {NoiseFade::kQuintic, NoiseFade::kNonic, NoiseFade::kCubic}) {
        for (bool region : {false, true}) {
          Case c;
          c.dims = dims;
          c.channels = dims == 3 ? 3 : 1;
          c.has_time = time;
          c.fade = fade;
          c.region = region;
          c.name = std::to_string(dims) + "D" + (time ? " time" : " steady") + FadeName(fade) +
                   (region ? " region" : "");
          cases.push_back(c);
        }
      }
    }
  }
  return cases;
}

FbmParams ParamsOf(const Case& c) {
  FbmParams p;
  p.octaves = 4;
  p.frequency = 0.7;
  p.lacunarity = 2.1;
  p.gain = 0.55;
  p.fade = c.fade;
  p.band_weights = {1, 0.5, 2, 1.5};
  if (c.region) {
    p.region.enabled = true;
    p.region.center = {0.3, -0.2, 0.1};
    p.region.radius = 1.5;
    p.region.falloff = 1;
    p.region.band_gain = {1, 2, 3, 0.5};
  }
  return p;
}

// The permutations of the three channels of seed 5, as curl noise uses them.
struct ChannelPerms {
  const Permutation p[3] = {Permutation(5), Permutation(Permutation::ChannelSeed(5, 1)),
                            Permutation(Permutation::ChannelSeed(5, 2))};
  const Permutation* const ptr[3] = {&p[0], &p[1], &p[2]};
};

// Points: random ones in a few cells, far ones, and every pair of edge
// coordinates (signed zeros, cell borders, the ends of the float range).
template <typename T>
std::vector<std::array<T, 3>> TestPoints() {
  std::vector<std::array<T, 3>> pts;
  SplitMix64 rng(12);
  for (int i = 0; i < 300; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 6);
    pts.push_back({T(q.x), T(q.y), T(q.z)});
  }
  for (int i = 0; i < 40; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 3e9);
    pts.push_back({T(q.x), T(q.y), T(q.z)});
  }
  const T edge[] = {T(0),
                    -T(0),
                    T(1),
                    T(-1),
                    T(255),
                    T(-256),
                    T(0.5),
                    T(-0.5),
                    T(1e20),
                    T(0x1p63),
                    T(0x1p31),
                    -T(0x1p31),
                    std::numeric_limits<T>::max(),
                    std::numeric_limits<T>::lowest()};
  for (const T a : edge) {
    for (const T b : edge) pts.push_back({a, b, -a});
  }
  return pts;
}

// The kernel's outputs for every point, in order, evaluated in blocks of
// varying sizes (so a point's result cannot depend on its block).
template <typename T>
struct Outputs {
  std::vector<T> value[3], gradient[3][3];
  std::vector<T> hessian[3][6];  // with second derivatives only
};

// With `hessians`, FbmGradientHessianBlock, else FbmGradientBlock.
template <typename T>
Outputs<T> Evaluate(const Case& c, const std::vector<std::array<T, 3>>& pts, T time,
                    bool hessians = false) {
  const FbmBands<T> bands(ParamsOf(c));
  const ChannelPerms channel_perms;
  const auto& perms = channel_perms.ptr;
  Outputs<T> out;
  const int sizes[] = {1, 5, 64, 17, 3, 64, 33};
  FbmBlock2<T> block;
  size_t start = 0;
  for (int s = 0; start < pts.size(); ++s) {
    const int n = static_cast<int>(std::min<size_t>(sizes[s % 7], pts.size() - start));
    T x[3][FbmBlock<T>::kSize];
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) x[k][i] = pts[start + i][k];
    }
    block.SetPoints(n, x[0], x[1], c.dims == 3 ? x[2] : nullptr);
    if (hessians) {
      FbmGradientHessianBlock(bands, perms, c.channels, c.dims, c.has_time, time, &block);
    } else {
      FbmGradientBlock(bands, perms, c.channels, c.dims, c.has_time, time, &block);
    }
    for (int i = 0; i < n; ++i) {
      for (int ch = 0; ch < c.channels; ++ch) {
        out.value[ch].push_back(block.value[ch][i]);
        for (int k = 0; k < c.dims; ++k) out.gradient[ch][k].push_back(block.gradient[ch][k][i]);
        for (int a = 0; hessians && a < c.dims; ++a) {
          for (int b = a; b < c.dims; ++b) {
            const int slot = kHessianSlot[a][b];
            out.hessian[ch][slot].push_back(block.hessian[ch][slot][i]);
          }
        }
      }
    }
    start += n;
  }
  return out;
}

template <typename T>
bool SameBits(T a, T b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

template <typename T>
void ExpectSameBits(const Outputs<T>& a, const Outputs<T>& b, const Case& c) {
  for (int ch = 0; ch < c.channels; ++ch) {
    ASSERT_EQ(a.value[ch].size(), b.value[ch].size());
    for (size_t i = 0; i < a.value[ch].size(); ++i) {
      ASSERT_TRUE(SameBits(a.value[ch][i], b.value[ch][i]))
          << c.name << " channel " << ch << " point " << i << ": " << a.value[ch][i] << " vs "
          << b.value[ch][i];
      for (int k = 0; k < c.dims; ++k) {
        ASSERT_TRUE(SameBits(a.gradient[ch][k][i], b.gradient[ch][k][i]))
            << c.name << " channel " << ch << " axis " << k << " point " << i << ": "
            << a.gradient[ch][k][i] << " vs " << b.gradient[ch][k][i];
      }
    }
    for (int slot = 0; slot < 6; ++slot) {
      ASSERT_EQ(a.hessian[ch][slot].size(), b.hessian[ch][slot].size());
      for (size_t i = 0; i < a.hessian[ch][slot].size(); ++i) {
        ASSERT_TRUE(SameBits(a.hessian[ch][slot][i], b.hessian[ch][slot][i]))
            << c.name << " channel " << ch << " Hessian slot " << slot << " point " << i;
      }
    }
  }
}

template <typename T>
void ExpectEveryTargetEqualsScalar() {
  const std::vector<std::array<T, 3>> pts = TestPoints<T>();
  const std::vector<SimdTarget> targets = SupportedSimdTargets();
  for (const Case& c : Cases()) {
    ASSERT_TRUE(UseSimdTarget(SimdTarget::kScalar).ok());
    const Outputs<T> scalar = Evaluate<T>(c, pts, T(0.37));
    const Outputs<T> scalar2 = Evaluate<T>(c, pts, T(0.37), /*hessians=*/true);
    for (SimdTarget t : targets) {
      SCOPED_TRACE(SimdTargetName(t));
      ASSERT_TRUE(UseSimdTarget(t).ok());
      ExpectSameBits(Evaluate<T>(c, pts, T(0.37)), scalar, c);
      const Outputs<T> second = Evaluate<T>(c, pts, T(0.37), /*hessians=*/true);
      ExpectSameBits(second, scalar2, c);
      // The Hessian kernel's values and gradients are the first one's.
      Outputs<T> first_part = second;
      for (auto& h : first_part.hessian) {
        for (auto& slot : h) slot.clear();
      }
      ExpectSameBits(first_part, scalar, c);
    }
  }
}

TEST_F(Simd, EveryTargetGivesTheScalarTargetsBitsFloat) { ExpectEveryTargetEqualsScalar<float>(); }
TEST_F(Simd, EveryTargetGivesTheScalarTargetsBitsDouble) {
  ExpectEveryTargetEqualsScalar<double>();
}

// Steady 3D on every target equals the scalar point kernel FbmGradient3,
// bit for bit, which also checks the floor and the lattice wrap against
// std::floor and the int64 wrap of noise.h.
template <typename T>
void ExpectSteady3DEqualsPointKernel() {
  std::vector<std::array<T, 3>> pts = TestPoints<T>();
  // Every 4099th bit pattern of float (all exponents, both signs) as x.
  for (uint64_t bits = 0; bits < (uint64_t{1} << 32); bits += 4099 * 4099) {
    const uint32_t b = static_cast<uint32_t>(bits);
    float f;
    std::memcpy(&f, &b, sizeof f);
    if (std::isfinite(f)) pts.push_back({T(f), T(0.25), T(-0.75)});
  }
  for (NoiseFade fade : {NoiseFade::kQuintic, NoiseFade::kNonic, NoiseFade::kCubic}) {
    for (bool region : {false, true}) {
      Case c;
      c.fade = fade;
      c.region = region;
      c.name = std::string(region ? "region" : "plain") + FadeName(fade);
      const FbmBands<T> bands(ParamsOf(c));
      const ChannelPerms channel_perms;
      const auto& perms = channel_perms.ptr;
      ForEachTarget([&] {
        const Outputs<T> out = Evaluate<T>(c, pts, T(0));
        for (size_t i = 0; i < pts.size(); ++i) {
          T value[3];
          glm::vec<3, T> gradient[3];
          FbmGradient3<T, 3>(bands, perms, glm::vec<3, T>(pts[i][0], pts[i][1], pts[i][2]), value,
                             gradient);
          for (int ch = 0; ch < 3; ++ch) {
            ASSERT_TRUE(SameBits(out.value[ch][i], value[ch]))
                << c.name << " point " << i << " x = " << pts[i][0] << ": " << out.value[ch][i]
                << " vs " << value[ch];
            for (int k = 0; k < 3; ++k) {
              ASSERT_TRUE(SameBits(out.gradient[ch][k][i], gradient[ch][k]))
                  << c.name << " point " << i << " axis " << k;
            }
          }
        }
      });
    }
  }
}

TEST_F(Simd, Steady3DEqualsThePointKernelBitForBitFloat) {
  ExpectSteady3DEqualsPointKernel<float>();
}
TEST_F(Simd, Steady3DEqualsThePointKernelBitForBitDouble) {
  ExpectSteady3DEqualsPointKernel<double>();
}

// CurlPotentialBlock gives FbmGradientBlock's bits for everything but
// channel c's derivative along axis c, on every target.
template <typename T>
void ExpectCurlPotentialIsTheGradientKernelLessItsOwnAxes() {
  const std::vector<std::array<T, 3>> pts = TestPoints<T>();
  for (bool time : {false, true}) {
    for (bool region : {false, true}) {
      Case c;
      c.has_time = time;
      c.region = region;
      const FbmBands<T> bands(ParamsOf(c));
      const ChannelPerms channel_perms;
      const auto& perms = channel_perms.ptr;
      ForEachTarget([&] {
        FbmBlock<T> full, curl;
        for (size_t start = 0; start < pts.size(); start += FbmBlock<T>::kSize) {
          const int n = static_cast<int>(std::min<size_t>(FbmBlock<T>::kSize, pts.size() - start));
          T x[3][FbmBlock<T>::kSize];
          for (int i = 0; i < n; ++i) {
            for (int k = 0; k < 3; ++k) x[k][i] = pts[start + i][k];
          }
          full.SetPoints(n, x[0], x[1], x[2]);
          curl.SetPoints(n, x[0], x[1], x[2]);
          FbmGradientBlock(bands, perms, 3, 3, time, T(0.37), &full);
          CurlPotentialBlock(bands, perms, time, T(0.37), &curl);
          for (int i = 0; i < n; ++i) {
            for (int ch = 0; ch < 3; ++ch) {
              for (int k = 0; k < 3; ++k) {
                if (k == ch) continue;  // unspecified
                ASSERT_TRUE(SameBits(curl.gradient[ch][k][i], full.gradient[ch][k][i]))
                    << "time " << time << " region " << region << " point " << start + i;
              }
            }
          }
        }
      });
    }
  }
}

TEST_F(Simd, CurlPotentialIsTheGradientKernelLessItsOwnAxes) {
  ExpectCurlPotentialIsTheGradientKernelLessItsOwnAxes<float>();
  ExpectCurlPotentialIsTheGradientKernelLessItsOwnAxes<double>();
}

// Every case equals FbmNoise on jets (the definition, fbm.h) to rounding:
// this checks the 2D and 4D (time-varying) kernels' values and gradients,
// and every kernel's Hessians against Jet2.
TEST_F(Simd, EveryCaseEqualsFbmNoiseOnJetsToRounding) {
  using J3 = Jet2<double, 3>;
  using J2 = Jet2<double, 2>;
  const std::vector<std::array<double, 3>> all = TestPoints<double>();
  const std::vector<std::array<double, 3>> pts(all.begin(), all.begin() + 300);  // random ones
  const double time = 0.37;
  for (const Case& c : Cases()) {
    const Outputs<double> out = Evaluate<double>(c, pts, time, /*hessians=*/true);
    const FbmBands<double> bands(ParamsOf(c));
    for (int ch = 0; ch < c.channels; ++ch) {
      const Permutation p(Permutation::ChannelSeed(5, ch));
      for (size_t i = 0; i < pts.size(); ++i) {
        double v, d[3], h[3][3];
        if (c.dims == 3) {
          const J3 j =
              FbmNoise<3>(bands, p,
                          std::array<J3, 3>{J3::Variable(pts[i][0], 0), J3::Variable(pts[i][1], 1),
                                            J3::Variable(pts[i][2], 2)},
                          c.has_time, time);
          v = j.v;
          std::copy(j.d, j.d + 3, d);
          for (int a = 0; a < 3; ++a) std::copy(j.h[a], j.h[a] + 3, h[a]);
        } else {
          const J2 j = FbmNoise<2>(
              bands, p, std::array<J2, 2>{J2::Variable(pts[i][0], 0), J2::Variable(pts[i][1], 1)},
              c.has_time, time);
          v = j.v;
          std::copy(j.d, j.d + 2, d);
          for (int a = 0; a < 2; ++a) std::copy(j.h[a], j.h[a] + 2, h[a]);
        }
        // Values about 1, gradients about 10 (four bands at f up to 6):
        // a few hundred roundings each.
        ASSERT_NEAR(out.value[ch][i], v, 1e-13) << c.name << " point " << i;
        for (int k = 0; k < c.dims; ++k) {
          ASSERT_NEAR(out.gradient[ch][k][i], d[k], 1e-12) << c.name << " point " << i << " " << k;
        }
        // Hessians about 100 (f^2 up to 36 times the fades' second derivatives).
        for (int a = 0; a < c.dims; ++a) {
          for (int b = a; b < c.dims; ++b) {
            ASSERT_NEAR(out.hessian[ch][kHessianSlot[a][b]][i], h[a][b], 1e-10)
                << c.name << " point " << i << " (" << a << ", " << b << ")";
          }
        }
      }
    }
  }
}

// Curl noise: one point (Velocity, and VelocityJacobian's velocity) and a
// batch give the same bits on every target, and every target the same bits
// as the scalar one; the Jacobian's trace (divergence) vanishes.
template <typename T, int D>
void ExpectCurlNoiseAgreesAcrossTargets(bool time_varying, bool obstacles) {
  CurlNoiseParams p;
  p.seed = 9;
  p.fbm.octaves = 3;
  p.time_scale = time_varying ? 2 : 0;
  if (obstacles) {
    Shape s;
    s.radius = 0.6;
    p.obstacles.shapes.push_back(s);
  }
  using Field = std::conditional_t<D == 3, CurlNoise3<T>, CurlNoise2<T>>;
  const Field field(p);
  SplitMix64 rng(3);
  constexpr int kN = 150;
  std::vector<T> x[D];
  for (int i = 0; i < kN; ++i) {
    const glm::dvec3 q = RandomPoint(rng, 2);
    for (int k = 0; k < D; ++k) x[k].push_back(T(q[k]));
  }
  auto run = [&] {
    std::vector<T> v[D];
    ConstSoaView<T, D> in;
    SoaView<T, D> out;
    for (int k = 0; k < D; ++k) {
      v[k].resize(kN);
      in.axis[k] = x[k].data();
      out.axis[k] = v[k].data();
    }
    in.size = out.size = kN;
    field.VelocityBatch(in, T(0.8), out);
    for (int i = 0; i < kN; ++i) {
      glm::vec<D, T> q;
      for (int k = 0; k < D; ++k) q[k] = x[k][i];
      const glm::vec<D, T> u = field.Velocity(q, T(0.8));
      glm::mat<D, D, T> jac;
      const glm::vec<D, T> w = field.VelocityJacobian(q, T(0.8), &jac);
      T trace = 0, scale = 1;
      for (int k = 0; k < D; ++k) {
        EXPECT_TRUE(SameBits(u[k], v[k][i])) << i;
        EXPECT_TRUE(SameBits(w[k], v[k][i])) << "VelocityJacobian's velocity, point " << i;
        trace += jac[k][k];
        for (int l = 0; l < D; ++l) scale += std::abs(jac[k][l]);
      }
      EXPECT_LT(std::abs(trace), (sizeof(T) == 4 ? 1e-5 : 1e-13) * scale) << "divergence " << i;
    }
    return std::vector<T>(v[0]);
  };
  ASSERT_TRUE(UseSimdTarget(SimdTarget::kScalar).ok());
  const std::vector<T> scalar = run();
  for (SimdTarget t : SupportedSimdTargets()) {
    SCOPED_TRACE(SimdTargetName(t));
    ASSERT_TRUE(UseSimdTarget(t).ok());
    const std::vector<T> v = run();
    for (int i = 0; i < kN; ++i) ASSERT_TRUE(SameBits(v[i], scalar[i])) << i;
  }
}

TEST_F(Simd, CurlNoisePointAndBatchAgreeOnEveryTarget) {
  for (bool time : {false, true}) {
    for (bool obstacles : {false, true}) {
      SCOPED_TRACE(std::string(time ? "time-varying" : "steady") + (obstacles ? " obstacles" : ""));
      ExpectCurlNoiseAgreesAcrossTargets<float, 3>(time, obstacles);
      ExpectCurlNoiseAgreesAcrossTargets<double, 3>(time, obstacles);
      ExpectCurlNoiseAgreesAcrossTargets<float, 2>(time, obstacles);
      ExpectCurlNoiseAgreesAcrossTargets<double, 2>(time, obstacles);
    }
  }
}

TEST_F(Simd, TargetNamesRoundTripAndUnknownNamesAreRejected) {
  for (SimdTarget t : {SimdTarget::kAuto, SimdTarget::kAvx512Vbmi, SimdTarget::kAvx512,
                       SimdTarget::kAvx2, SimdTarget::kSse4, SimdTarget::kScalar}) {
    const absl::StatusOr<SimdTarget> parsed = ParseSimdTarget(SimdTargetName(t));
    ASSERT_TRUE(parsed.ok()) << SimdTargetName(t);
    EXPECT_EQ(*parsed, t);
  }
  const absl::StatusOr<SimdTarget> bad = ParseSimdTarget("avx3");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("'avx3'"), std::string::npos) << bad.status();
  EXPECT_NE(bad.status().message().find("auto, avx512vbmi, avx512, avx2, sse4, scalar"), std::string::npos)
      << bad.status();
}

TEST_F(Simd, UseSimdTargetSelectsEachSupportedTargetAndAutoTheBest) {
  const std::vector<SimdTarget> targets = SupportedSimdTargets();
  ASSERT_FALSE(targets.empty());
  EXPECT_EQ(targets.back(), SimdTarget::kScalar);
  for (SimdTarget t : targets) {
    ASSERT_TRUE(UseSimdTarget(t).ok()) << SimdTargetName(t);
    EXPECT_EQ(CurrentSimdTarget(), t);
    EXPECT_EQ(SupportedSimdTargets(), targets) << "the CPU's list does not change";
  }
  ASSERT_TRUE(UseSimdTarget(SimdTarget::kAuto).ok());
  EXPECT_EQ(CurrentSimdTarget(), targets.front());
  // A target the CPU lacks (if any) is refused and changes nothing.
  for (SimdTarget t :
       {SimdTarget::kAvx512Vbmi, SimdTarget::kAvx512, SimdTarget::kAvx2, SimdTarget::kSse4}) {
    if (std::find(targets.begin(), targets.end(), t) != targets.end()) continue;
    const absl::Status s = UseSimdTarget(t);
    EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
    EXPECT_EQ(CurrentSimdTarget(), targets.front());
  }
}

}  // namespace
}  // namespace eddy
