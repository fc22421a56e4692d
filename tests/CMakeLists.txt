# Each test binary is made by eddy_add_test (cmake/EddyHelpers.cmake).

# Child processes, temp directories and condition waits for tests that run
# eddy's real binaries; test certificates made with openssl.
eddy_add_library(eddy_test_support
  SOURCES
    support/child_process.cc
    support/eddyd_process.cc
    support/test_pki.cc
  PRIVATE_LIBS absl::strings GTest::gtest)

# Many WatchSession streams (callback client API), a health prober and
# /proc readings of a server process: the load benchmark (bench/load_bench.cc)
# and its bounded test share it. No GoogleTest, so the benchmark links it too.
eddy_add_library(eddy_stream_load
  SOURCES support/stream_load.cc
  PUBLIC_LIBS eddy_proto gRPC::grpc++ absl::synchronization
  PRIVATE_LIBS absl::strings)

add_subdirectory(util)
add_subdirectory(field)
add_subdirectory(integrate)
add_subdirectory(sim)
add_subdirectory(store)
add_subdirectory(analysis)
add_subdirectory(service)
add_subdirectory(client)
if(EDDY_BUILD_WEB)
  add_subdirectory(web)
endif()
if(EDDY_BUILD_VIEWER)
  add_subdirectory(view)
endif()
if(EDDY_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# What scripts/test-tsan.sh builds: every TSAN test, the binaries they start,
# and (in a ThreadSanitizer build) the canary that proves reports in eddy's
# code are caught.
get_property(eddy_tsan_tests GLOBAL PROPERTY eddy_tsan_tests)
add_custom_target(tsan_tests)
add_dependencies(tsan_tests ${eddy_tsan_tests} eddyd eddy)
if(EDDY_BUILD_WEB)
  add_dependencies(tsan_tests eddy-web)
endif()
if(EDDY_SANITIZE STREQUAL "thread")
  add_executable(tsan_canary sanitizers/tsan_canary.cc)
  target_link_libraries(tsan_canary PRIVATE eddy_warnings)
  add_dependencies(tsan_tests tsan_canary)
endif()
