// Simulation benchmarks: particle advection through 3D curl noise.
//
// items_per_second = particle-steps per second (one RK4 step of one
// particle = four velocity samples).

#include <cstddef>
#include <cstdint>

#include "benchmark/benchmark.h"
#include "server/field/curl.h"
#include "server/sim/particles.h"

namespace eddy {
namespace bench {
namespace {

// 100k tracers, RK4, dt = 0.01 s, in the 4-octave field of field_bench.cc,
// emitted in the unit box and wrapped into the periodic domain [-2, 2]^3
// (the DefaultSimulationConfig set-up but for the count). Single thread:
// one StepRange over every particle, then FinishStep.
void BM_StepRk4Curl3(benchmark::State& state) {
  CurlNoiseParams fp;
  fp.seed = 0;
  fp.fbm.octaves = 4;
  fp.fbm.frequency = 1;
  const CurlNoise3<float> field(fp);

  ParticleParams pp;
  pp.count = 100'000;
  pp.integrator = Integrator::kRk4;
  pp.dt = 0.01;
  pp.domain = DomainPolicy::kPeriodic;
  ParticleSystem<float, 3> sys(pp, field);

  StepStats stats;
  for (auto _ : state) {
    sys.StepRange(field, 0, sys.size(), &stats);
    sys.FinishStep();
  }
  benchmark::DoNotOptimize(sys.StateHash());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(sys.size()));
  state.counters["velocity_samples_per_second"] =
      benchmark::Counter(static_cast<double>(stats.force_evaluations), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepRk4Curl3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace bench
}  // namespace eddy
