// Simulation benchmarks: particle advection through 3D curl noise.
//
// items_per_second = particle-steps per second (one RK4 step of one
// particle = four velocity samples).

#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include "benchmark/benchmark.h"
#include "server/field/curl.h"
#include "server/sim/particles.h"

namespace eddy {
namespace bench {
namespace {

// 100k tracers, RK4, dt = 0.01 s, in the 4-octave field of field_bench.cc,
// emitted in the unit box and wrapped into the periodic domain [-2, 2]^3
// (the DefaultSimulationConfig set-up but for the count): StepRange over
// every particle (split across `threads`), then FinishStep.
template <typename T>
void RunStepRk4Curl3(benchmark::State& state, int threads) {
  CurlNoiseParams fp;
  fp.seed = 0;
  fp.fbm.octaves = 4;
  fp.fbm.frequency = 1;
  const CurlNoise3<T> field(fp);

  ParticleParams pp;
  pp.count = 100'000;
  pp.integrator = Integrator::kRk4;
  pp.dt = 0.01;
  pp.domain = DomainPolicy::kPeriodic;
  ParticleSystem<T, 3> sys(pp, field);

  // Each thread steps one contiguous share, as the session scheduler's
  // workers do; the main thread takes the first.
  std::vector<StepStats> stats(threads);
  const size_t n = sys.size();
  auto share = [&](int t) {
    sys.StepRange(field, n * t / threads, n * (t + 1) / threads, &stats[t]);
  };
  for (auto _ : state) {
    std::vector<std::thread> workers;
    for (int t = 1; t < threads; ++t) workers.emplace_back(share, t);
    share(0);
    for (std::thread& w : workers) w.join();
    sys.FinishStep();
  }
  benchmark::DoNotOptimize(sys.StateHash());
  int64_t samples = 0;
  for (const StepStats& s : stats) samples += s.force_evaluations;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n));
  state.counters["velocity_samples_per_second"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
}

void BM_StepRk4Curl3(benchmark::State& state) { RunStepRk4Curl3<float>(state, 1); }
BENCHMARK(BM_StepRk4Curl3)->Unit(benchmark::kMillisecond);

// Two threads (the machine's two cores); wall time, since the work is
// split across threads.
void BM_StepRk4Curl3_2Threads(benchmark::State& state) { RunStepRk4Curl3<float>(state, 2); }
BENCHMARK(BM_StepRk4Curl3_2Threads)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StepRk4Curl3_Double(benchmark::State& state) { RunStepRk4Curl3<double>(state, 1); }
BENCHMARK(BM_StepRk4Curl3_Double)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace bench
}  // namespace eddy
