// Checkpoint cost of a 2M-particle session (eddyd's default --max_particles):
//
//   BM_CheckpointCapture   Session::Capture: the copy made between two steps,
//                          the only time a checkpoint holds up stepping.
//   BM_CheckpointWrite     CheckpointDir::Write of that copy: encode, XXH3,
//                          write, fsync, rename, fsync of the directory (on
//                          the checkpointer's thread, off the simulation's).
//   BM_CheckpointRead      CheckpointDir::Read: what a restart reads back.
//
// Arguments: particles, and 1 for inertial double (the largest state per
// particle: positions, velocities, ages in 8 bytes each).
//   ./build/bench/eddy_checkpoint_bench [--benchmark_min_time=2]
//   EDDY_BENCH_DIR=/mnt/disk ./build/bench/eddy_checkpoint_bench   # another disk

#include <cstdlib>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "benchmark/benchmark.h"
#include "server/service/convert_sessions.h"
#include "server/service/session.h"
#include "server/store/checkpoint.h"

namespace eddy::service {
namespace {

std::unique_ptr<Session> MakeSession(int64_t particles, bool inertial_double) {
  v1::SessionConfig proto;
  proto.set_particle_count(particles);
  proto.set_run_state(v1::RUN_STATE_PAUSED);
  if (inertial_double) {
    proto.set_dynamics(v1::DYNAMICS_INERTIAL);
    proto.set_integrator(v1::INTEGRATOR_SYMPLECTIC_EULER);
    proto.set_precision(v1::PRECISION_DOUBLE);
  }
  ServerLimits limits;
  limits.max_particles = particles;
  RunSettings run;
  absl::StatusOr<SimulationConfig> config = SimulationConfigFromProto(proto, limits, &run);
  if (!config.ok()) std::abort();
  return std::make_unique<Session>("s-000000000001", *config, run);
}

// The checkpoint of a fresh session of the benchmark's arguments.
store::SessionCheckpoint Captured(const benchmark::State& state) {
  std::unique_ptr<Session> session = MakeSession(state.range(0), state.range(1) != 0);
  store::SessionCheckpoint checkpoint;
  uint64_t version = 0;
  session->Capture(std::nullopt, &checkpoint, &version);
  return checkpoint;
}

std::string BenchDir() {
  const char* base = std::getenv("EDDY_BENCH_DIR");
  static const std::string dir = absl::StrCat(base != nullptr ? base : "/tmp",
                                              "/eddy-checkpoint-bench-", ::getpid());
  return dir;
}

void BM_CheckpointCapture(benchmark::State& state) {
  std::unique_ptr<Session> session = MakeSession(state.range(0), state.range(1) != 0);
  store::SessionCheckpoint checkpoint;
  uint64_t version = 0;
  for (auto _ : state) {
    session->Capture(std::nullopt, &checkpoint, &version);
    benchmark::DoNotOptimize(checkpoint.state.ages.data());
  }
  const int64_t bytes = static_cast<int64_t>(store::EncodeCheckpoint(checkpoint).size());
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["file_MB"] = bytes / 1e6;
}
BENCHMARK(BM_CheckpointCapture)->Args({2000000, 0})->Args({2000000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CheckpointWrite(benchmark::State& state) {
  const store::SessionCheckpoint checkpoint = Captured(state);
  absl::StatusOr<std::unique_ptr<store::CheckpointDir>> dir = store::CheckpointDir::Open(BenchDir());
  if (!dir.ok()) {
    state.SkipWithError(std::string(dir.status().message()).c_str());
    return;
  }
  int64_t bytes = 0;
  for (auto _ : state) {
    absl::StatusOr<int64_t> written = (*dir)->Write(checkpoint);
    if (!written.ok()) {
      state.SkipWithError(std::string(written.status().message()).c_str());
      return;
    }
    bytes = *written;
  }
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["file_MB"] = bytes / 1e6;
  (void)(*dir)->Remove(checkpoint.id);
}
BENCHMARK(BM_CheckpointWrite)->Args({2000000, 0})->Args({2000000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CheckpointRead(benchmark::State& state) {
  const store::SessionCheckpoint checkpoint = Captured(state);
  absl::StatusOr<std::unique_ptr<store::CheckpointDir>> dir = store::CheckpointDir::Open(BenchDir());
  if (!dir.ok() || !(*dir)->Write(checkpoint).ok()) {
    state.SkipWithError("cannot write the checkpoint to read");
    return;
  }
  const std::string name = store::CheckpointFileName(checkpoint.id);
  for (auto _ : state) {
    absl::StatusOr<store::SessionCheckpoint> read = (*dir)->Read(name);
    if (!read.ok()) {
      state.SkipWithError(std::string(read.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(read->state.ages.data());
  }
  (void)(*dir)->Remove(checkpoint.id);
}
BENCHMARK(BM_CheckpointRead)->Args({2000000, 0})->Args({2000000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace eddy::service

BENCHMARK_MAIN();
