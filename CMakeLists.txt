cmake_minimum_required(VERSION 3.25)
project(eddy VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the engine is numerical code and tests check observed
# orders, which do not depend on the build type, but the binaries and the
# benchmarks should run optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(EDDY_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EDDY_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(EDDY_BUILD_VIEWER "Build eddy-view (needs SDL2, OpenGL and EGL)" ON)
option(EDDY_BUILD_WEB "Build eddy-web, the browser gateway (needs Boost.Beast: libboost-dev)" ON)
option(EDDY_BUILD_PYTHON "Generate the Python client's gRPC stubs and run its pytest suite" ON)
option(EDDY_WERROR "Treat warnings in eddy's own code as errors (on in CI)" OFF)
option(EDDY_BUILD_FUZZERS "Build the libFuzzer targets fuzz_* (needs clang; see tests/fuzz)" OFF)
# Sanitizers for every target this project compiles (its own code and the
# generated protobuf code; the Debian libraries are prebuilt, so third-party
# code is never instrumented): "address;undefined" or "thread". UBSan aborts
# on the first report. tests/sanitizers/ holds the suppressions and says why.
set(EDDY_SANITIZE "" CACHE STRING "Sanitizers: empty, address;undefined, or thread")
# Checked contracts (server/util/check.h): on in Debug builds and in the test
# suite's build (scripts/test.sh); off in plain Release builds, so benchmarks
# measure the code that ships.
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  set(eddy_dcheck_default ON)
else()
  set(eddy_dcheck_default OFF)
endif()
option(EDDY_DCHECK "Enable EDDY_DCHECK contract checks" ${eddy_dcheck_default})
if(EDDY_DCHECK)
  add_compile_definitions(EDDY_DCHECK_IS_ON=1)
else()
  add_compile_definitions(EDDY_DCHECK_IS_ON=0)
endif()

if(EDDY_SANITIZE)
  if(NOT EDDY_SANITIZE STREQUAL "address;undefined" AND NOT EDDY_SANITIZE STREQUAL "thread")
    message(FATAL_ERROR "EDDY_SANITIZE must be empty, address;undefined or thread, not ${EDDY_SANITIZE}")
  endif()
  string(REPLACE ";" "," eddy_sanitizers "${EDDY_SANITIZE}")
  # GCC 12's maybe-uninitialized analysis reports false positives inside
  # libstdc++ (std::regex, std::function) once code is instrumented.
  add_compile_options(-fsanitize=${eddy_sanitizers} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  add_link_options(-fsanitize=${eddy_sanitizers})
  # GCC warns that TSan does not model std::atomic_thread_fence, which
  # Boost.Asio's handler invocation uses (eddy-web); its hand-offs also go
  # through mutexes TSan does see.
  if(EDDY_SANITIZE STREQUAL "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-tsan)
  endif()
endif()

if(EDDY_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EDDY_BUILD_FUZZERS needs clang (libFuzzer): CXX=clang++-14, CC=clang-14")
  endif()
  # Coverage instrumentation for libFuzzer in every eddy target; the fuzz
  # executables link the fuzzer itself (tests/fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(absl REQUIRED)
find_package(glm REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
# libcrypto: eddyd validates its TLS files and compares token digests with
# the OpenSSL that Debian's gRPC links (libssl-dev).
find_package(OpenSSL REQUIRED)
# eddyd --metrics_listen: the Prometheus client library and its HTTP exposer.
find_package(prometheus-cpp CONFIG REQUIRED)
# Highway (libhwy-dev) ships pkg-config files, not a CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
# xxHash (XXH3): checksums of session checkpoints (server/store/).
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

# Warnings for eddy's own code (never for third-party headers).
add_library(eddy_warnings INTERFACE)
target_compile_options(eddy_warnings INTERFACE -Wall -Wextra)
if(EDDY_WERROR)
  target_compile_options(eddy_warnings INTERFACE -Werror)
endif()

# Numerics rules for the engine: no contraction of a*b+c into an FMA (results
# must not depend on what the compiler fused) and never -ffast-math, so that
# runs are bit-reproducible on one build whatever the thread count.
add_library(eddy_numerics INTERFACE)
target_compile_options(eddy_numerics INTERFACE -ffp-contract=off -fno-fast-math)

# eddy_add_library and eddy_add_test.
include(cmake/EddyHelpers.cmake)

add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)

if(EDDY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(EDDY_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

if(EDDY_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
