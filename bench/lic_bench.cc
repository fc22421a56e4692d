// Line integral convolution (server/analysis/lic.h): the default request
// shape at 512^2 on 2D curl noise, with the field sampled at pixel centres
// (the default) against the exact field at every stage (the in-run
// baseline: Cabral & Leedom literally); the same on two threads (rows dealt
// round-robin; the service lets threads claim rows; wall time), and the
// default slice of 3D curl noise at 512^2.

#include <thread>
#include <utility>
#include <vector>

#include "benchmark/benchmark.h"
#include "server/analysis/lic.h"
#include "server/field/curl.h"

namespace eddy {
namespace {

// The renderer's phases with rows dealt round-robin to `threads` threads
// (CPU time counts the calling thread only: report wall time).
LicImage RenderOnThreads(LicRenderer renderer, int threads) {
  auto run = [&renderer, threads](auto row) {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&renderer, &row, threads, t] {
        for (int j = t; j < renderer.height(); j += threads) row(j);
      });
    }
    for (std::thread& thread : pool) thread.join();
  };
  run([&renderer](int j) { renderer.SampleRows(j, j + 1); });
  run([&renderer](int j) { renderer.TraceRows(j, j + 1); });
  return std::move(renderer).Finish();
}

LicParams Params512(LicFieldSampling sampling) {
  LicParams params;  // L = 10 px, step 1 px, RK4
  params.width = params.height = 512;
  params.field_sampling = sampling;
  return params;
}

CurlNoiseParams Curl() {
  CurlNoiseParams curl;
  curl.fbm.frequency = 0.5;
  return curl;
}

void RunLic(benchmark::State& state, LicFieldSampling sampling, int threads) {
  const CurlNoise2<double> field(Curl());
  const LicParams params = Params512(sampling);
  for (auto _ : state) {
    if (threads == 1) {
      absl::StatusOr<LicImage> image = RenderLic(field, params);
      benchmark::DoNotOptimize(image);
    } else {
      LicImage image = RenderOnThreads(*LicRenderer::Create(field, params), threads);
      benchmark::DoNotOptimize(image);
    }
  }
  state.SetItemsProcessed(state.iterations() * params.width * params.height);
}

void BM_Lic2D_512(benchmark::State& state) { RunLic(state, LicFieldSampling::kPixelCentres, 1); }
BENCHMARK(BM_Lic2D_512)->Unit(benchmark::kMillisecond);

void BM_Lic2D_512_ExactField(benchmark::State& state) {
  RunLic(state, LicFieldSampling::kExact, 1);
}
BENCHMARK(BM_Lic2D_512_ExactField)->Unit(benchmark::kMillisecond);

void BM_Lic2D_512_2Threads(benchmark::State& state) {
  RunLic(state, LicFieldSampling::kPixelCentres, 2);
}
BENCHMARK(BM_Lic2D_512_2Threads)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LicSlice3D_512(benchmark::State& state) {
  const CurlNoise3<double> field(Curl());
  const LicParams params = Params512(LicFieldSampling::kPixelCentres);
  for (auto _ : state) {
    absl::StatusOr<LicImage> image = RenderLicSlice(field, LicSlice(), params);
    benchmark::DoNotOptimize(image);
  }
  state.SetItemsProcessed(state.iterations() * params.width * params.height);
}
BENCHMARK(BM_LicSlice3D_512)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace eddy
