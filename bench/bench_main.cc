// The main() of the benchmark binaries: Google Benchmark's, after choosing
// the SIMD target of the field kernels from $EDDY_SIMD (simd.h names:
// auto, avx512, avx2, sse4, scalar; unset or empty = auto), so one binary
// measures every target:
//   EDDY_SIMD=avx2 ./build/bench/eddy_bench --benchmark_filter=BM_CurlNoise3
// The target in use is printed in the benchmark context ("simd").

#include <cstdio>
#include <cstdlib>

#include "benchmark/benchmark.h"
#include "server/field/simd.h"

int main(int argc, char** argv) {
  const char* env = std::getenv("EDDY_SIMD");
  if (env != nullptr && *env != '\0') {
    const absl::StatusOr<eddy::SimdTarget> target = eddy::ParseSimdTarget(env);
    absl::Status status = target.status();
    if (target.ok()) status = eddy::UseSimdTarget(*target);
    if (!status.ok()) {
      std::fprintf(stderr, "EDDY_SIMD: %s\n", std::string(status.message()).c_str());
      return 2;
    }
  }
  benchmark::AddCustomContext("simd", eddy::SimdTargetName(eddy::CurrentSimdTarget()));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
