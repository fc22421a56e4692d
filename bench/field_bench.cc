// Field benchmarks: gradient noise and curl noise, 2D and 3D, float.
//
// Every benchmark reports items_per_second = points evaluated per second
// (velocity samples for fields, value+gradient samples for noise) over one
// batch of kBatch points in [-2, 2]^D.
//
// BM_CurlNoise3_GlmFiniteDifference is the reference the fast kernel is
// measured against: the same 4-octave fBm vector potential built on
// glm::perlin (classic 3D Perlin noise), with the curl taken by central
// differences as most published curl-noise code does it.

#include <algorithm>
#include <cstddef>
#include <vector>

#include "bench/bench_points.h"
#include "benchmark/benchmark.h"
#include "glm/glm.hpp"
#include "server/field/curl.h"
#include "server/field/noise_vector.h"
#include "server/field/fbm_kernels.h"
#include "server/field/noise.h"

namespace eddy {
namespace bench {
namespace {

constexpr double kExtent = 2;  // points in [-2, 2]^D

// The field of the headline benchmarks: 4 octaves, frequency 1,
// lacunarity 2, gain 0.5 (the FbmParams defaults but for the octaves).
CurlNoiseParams FourOctaves() {
  CurlNoiseParams p;
  p.seed = 0;
  p.fbm.octaves = 4;
  p.fbm.frequency = 1;
  p.fbm.lacunarity = 2;
  p.fbm.gain = 0.5;
  return p;
}

// Output arrays of one batch of 3D velocities.
struct Out3 {
  std::vector<float> axis[3];
  explicit Out3(size_t n) {
    for (auto& a : axis) a.resize(n);
  }
  SoaView<float, 3> View() {
    return {{axis[0].data(), axis[1].data(), axis[2].data()}, axis[0].size()};
  }
};

ConstSoaView<float, 3> View(const Points<3>& p) {
  return {{p.axis[0].data(), p.axis[1].data(), p.axis[2].data()}, p.size()};
}

// --- Noise -----------------------------------------------------------------

// eddy::Noise3 with its analytic gradient, one point at a time.
void BM_Noise3(benchmark::State& state) {
  const Permutation perm(0);
  const Points<3> pts(kBatch, kExtent);
  std::vector<float> value(kBatch);
  Out3 grad(kBatch);
  for (auto _ : state) {
    for (size_t i = 0; i < kBatch; ++i) {
      glm::vec3 g;
      value[i] = Noise3(perm, glm::vec3(pts.axis[0][i], pts.axis[1][i], pts.axis[2][i]), &g);
      grad.axis[0][i] = g.x;
      grad.axis[1][i] = g.y;
      grad.axis[2][i] = g.z;
    }
    benchmark::DoNotOptimize(value.data());
    benchmark::DoNotOptimize(grad.axis[0].data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}
BENCHMARK(BM_Noise3);

// Perlin noise value + gradient, batched: the SIMD kernel (fbm_kernels.h)
// on one band of frequency 1 and amplitude 1, which is Noise3 with its
// gradient, over blocks of FbmBlock::kSize points.
void BM_Perlin3(benchmark::State& state) {
  FbmParams params;
  params.octaves = 1;
  params.frequency = 1;
  const FbmBands<float> bands(params);
  const Permutation perm(0);
  const Permutation* const perms[1] = {&perm};
  const Points<3> pts(kBatch, kExtent);
  std::vector<float> value(kBatch);
  Out3 grad(kBatch);
  FbmBlock<float> block;
  constexpr size_t kBlock = FbmBlock<float>::kSize;
  for (auto _ : state) {
    for (size_t b = 0; b < kBatch; b += kBlock) {
      const int n = static_cast<int>(std::min(kBlock, kBatch - b));
      block.SetPoints(n, pts.axis[0].data() + b, pts.axis[1].data() + b, pts.axis[2].data() + b);
      FbmGradientBlock(bands, perms, 1, 3, false, 0.f, &block);
      std::copy(block.value[0], block.value[0] + n, value.data() + b);
      for (int k = 0; k < 3; ++k) {
        std::copy(block.gradient[0][k], block.gradient[0][k] + n, grad.axis[k].data() + b);
      }
    }
    benchmark::DoNotOptimize(value.data());
    benchmark::DoNotOptimize(grad.axis[0].data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}
BENCHMARK(BM_Perlin3);

// --- 3D curl noise ---------------------------------------------------------

// field.VelocityBatch over one batch at time t.
void RunBatch3(benchmark::State& state, const VelocityField<float, 3>& field, float t) {
  const Points<3> pts(kBatch, kExtent);
  Out3 out(kBatch);
  for (auto _ : state) {
    field.VelocityBatch(View(pts), t, out.View());
    benchmark::DoNotOptimize(out.axis[0].data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}

// CurlNoise3<float>::VelocityBatch of `params` over one batch at time t.
void RunCurlNoise3Batch(benchmark::State& state, const CurlNoiseParams& params, float t) {
  RunBatch3(state, CurlNoise3<float>(params), t);
}

// The fast path: CurlNoise3<float>::VelocityBatch over one batch.
void BM_CurlNoise3(benchmark::State& state) { RunCurlNoise3Batch(state, FourOctaves(), 0.f); }
BENCHMARK(BM_CurlNoise3);

// The same field in double precision.
void BM_CurlNoise3_Double(benchmark::State& state) {
  const CurlNoise3<double> field(FourOctaves());
  const Points<3> pts(kBatch, kExtent);
  std::vector<double> in[3], out[3];
  for (int k = 0; k < 3; ++k) {
    in[k].assign(pts.axis[k].begin(), pts.axis[k].end());
    out[k].resize(kBatch);
  }
  for (auto _ : state) {
    field.VelocityBatch({{in[0].data(), in[1].data(), in[2].data()}, kBatch}, 0.0,
                        {{out[0].data(), out[1].data(), out[2].data()}, kBatch});
    benchmark::DoNotOptimize(out[0].data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}
BENCHMARK(BM_CurlNoise3_Double);

// The same field with the C4 (nonic) interpolant.
void BM_CurlNoise3_Nonic(benchmark::State& state) {
  CurlNoiseParams p = FourOctaves();
  p.fbm.fade = NoiseFade::kNonic;
  RunCurlNoise3Batch(state, p, 0.f);
}
BENCHMARK(BM_CurlNoise3_Nonic);

// The same field with Perlin's 1985 cubic interpolant (C1 noise).
void BM_CurlNoise3_Cubic(benchmark::State& state) {
  CurlNoiseParams p = FourOctaves();
  p.fbm.fade = NoiseFade::kCubic;
  RunCurlNoise3Batch(state, p, 0.f);
}
BENCHMARK(BM_CurlNoise3_Cubic);

// The plain noise vector field of the same parameters (noise_vector.h):
// the full gradient kernel of three channels, no curl.
void BM_NoiseVector3(benchmark::State& state) {
  RunBatch3(state, NoiseVectorField<float, 3>(FourOctaves()), 0.f);
}
BENCHMARK(BM_NoiseVector3);

// The same field point by point through the virtual Velocity().
void BM_CurlNoise3_Pointwise(benchmark::State& state) {
  const CurlNoise3<float> field(FourOctaves());
  const VelocityField<float, 3>& f = field;
  const Points<3> pts(kBatch, kExtent);
  Out3 out(kBatch);
  for (auto _ : state) {
    for (size_t i = 0; i < kBatch; ++i) {
      const glm::vec3 v =
          f.Velocity(glm::vec3(pts.axis[0][i], pts.axis[1][i], pts.axis[2][i]), 0.f);
      out.axis[0][i] = v.x;
      out.axis[1][i] = v.y;
      out.axis[2][i] = v.z;
    }
    benchmark::DoNotOptimize(out.axis[0].data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}
BENCHMARK(BM_CurlNoise3_Pointwise);

// Velocity and exact Jacobian (the kernel's second derivatives),
// CurlNoise3<float>::VelocityJacobianBatch over one batch.
void BM_CurlNoise3Jacobian(benchmark::State& state) {
  const CurlNoise3<float> field(FourOctaves());
  const Points<3> pts(kBatch, kExtent);
  Out3 out(kBatch);
  std::vector<glm::mat3> jac(kBatch);
  for (auto _ : state) {
    field.VelocityJacobianBatch(View(pts), 0.f, out.View(), jac.data());
    benchmark::DoNotOptimize(out.axis[0].data());
    benchmark::DoNotOptimize(jac.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}
BENCHMARK(BM_CurlNoise3Jacobian);

// The field with one sphere obstacle (radius 0.5 at the origin, influence
// 0.5), so most of the batch lies in or near its influence band.
void BM_CurlNoise3_Obstacles(benchmark::State& state) {
  CurlNoiseParams p = FourOctaves();
  Shape sphere;
  sphere.kind = ShapeKind::kSphere;
  sphere.center = {0, 0, 0};
  sphere.radius = 0.5;
  p.obstacles.shapes.push_back(sphere);
  p.obstacles.influence = 0.5;
  RunCurlNoise3Batch(state, p, 0.f);
}
BENCHMARK(BM_CurlNoise3_Obstacles);

// Time-varying 3D curl noise (4D noise).
void BM_CurlNoise3_TimeVarying(benchmark::State& state) {
  CurlNoiseParams p = FourOctaves();
  p.time_scale = 1;
  RunCurlNoise3Batch(state, p, 0.25f);
}
BENCHMARK(BM_CurlNoise3_TimeVarying);

// --- 2D curl noise ---------------------------------------------------------

void BM_CurlNoise2(benchmark::State& state) {
  const CurlNoise2<float> field(FourOctaves());
  const Points<2> pts(kBatch, kExtent);
  std::vector<float> u(kBatch), v(kBatch);
  for (auto _ : state) {
    field.VelocityBatch({{pts.axis[0].data(), pts.axis[1].data()}, kBatch}, 0.f,
                        {{u.data(), v.data()}, kBatch});
    benchmark::DoNotOptimize(u.data());
    benchmark::DoNotOptimize(v.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kBatch);
}
BENCHMARK(BM_CurlNoise2);

}  // namespace
}  // namespace bench
}  // namespace eddy
