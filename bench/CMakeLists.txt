# eddy_bench: Google Benchmark microbenchmarks of the numerical core.
#   ./build/bench/eddy_bench --benchmark_min_time=0.5
#   EDDY_SIMD=avx2 ./build/bench/eddy_bench     # one SIMD target (simd.h)
# The binary links the engine with its numerics flags (eddy_numerics:
# -ffp-contract=off, no fast-math); the GLM reference is compiled with
# -O3 -march=native, the strongest honest build of it.

add_executable(eddy_bench
  bench_main.cc
  field_bench.cc
  glm_reference_bench.cc
  lic_bench.cc
  sim_bench.cc)
# The GLM reference is built as a GLM user who cares would build it; eddy's
# own code keeps the portable baseline (no -march anywhere else) and its
# no-FMA rule; the reference may contract a*b+c as a GLM user's build would.
set_source_files_properties(glm_reference_bench.cc PROPERTIES COMPILE_OPTIONS "-O3;-march=native;-ffp-contract=fast")
target_link_libraries(eddy_bench PRIVATE
  eddy_field eddy_sim eddy_analysis benchmark::benchmark eddy_warnings)

# eddy_service_bench: the service over loopback against an in-process eddyd
# (streaming vs a raw gRPC stream, viewer fan-out CPU against a raw fan-out,
# snapshot encodings' bytes and CPU, StepSession vs the core). zlib (which
# gRPC's gzip uses; Debian zlib1g-dev comes with libgrpc-dev) sizes the
# gzip messages.
#   ./build/bench/eddy_service_bench --benchmark_min_time=1
find_package(ZLIB REQUIRED)
add_executable(eddy_service_bench service_bench.cc)
target_link_libraries(eddy_service_bench PRIVATE
  eddy_service benchmark::benchmark ZLIB::ZLIB eddy_warnings)

# eddy_checkpoint_bench: the checkpoint of a 2M-particle session (capture
# under the step lock, then write + fsync off the simulation's threads; read).
#   ./build/bench/eddy_checkpoint_bench
add_executable(eddy_checkpoint_bench checkpoint_bench.cc)
target_link_libraries(eddy_checkpoint_bench PRIVATE
  eddy_service benchmark::benchmark eddy_warnings)

# eddy_load: 1000 WatchSession streams on one real eddyd (a child process):
# stream order, health latency, RSS, CPU and step rate under load.
#   ./build/bench/eddy_load [--particles=10000] [--seconds=20]
# It reuses the tests' eddyd child process and the stream load library
# (tests/support), so it is built only with the tests.
if(TARGET eddy_test_support)
  add_executable(eddy_load load_bench.cc)
  target_link_libraries(eddy_load PRIVATE
    eddy_stream_load eddy_test_support absl::flags absl::flags_parse absl::flags_usage
    absl::str_format eddy_warnings)
  add_dependencies(eddy_load eddyd)
  target_compile_definitions(eddy_load PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")
endif()
