# Helpers that make eddy's own targets. Included from the top CMakeLists.txt
# after the eddy_warnings and eddy_numerics interface targets.

# eddy_add_library(NAME [NUMERICS]
#                  [SOURCES src...] [PUBLIC_LIBS lib...] [PRIVATE_LIBS lib...])
#   One library of eddy's code: its sources, the repository root as its public
#   include directory (headers are included as "server/field/noise.h"), and
#   eddy's warnings for its own files only. Link rule: a dependency is in
#   PUBLIC_LIBS when one of the library's headers includes its headers, in
#   PRIVATE_LIBS when only its sources do.
#   NUMERICS adds the engine's floating-point rules (eddy_numerics) publicly:
#   the core's templates and inline functions are compiled in every target
#   that includes its headers, and must follow the same rules there.
#   Without SOURCES the library is header-only (INTERFACE): PUBLIC_LIBS become
#   its interface, and it has no PRIVATE_LIBS and no warnings of its own.
function(eddy_add_library name)
  cmake_parse_arguments(ARG "NUMERICS" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "eddy_add_library(${name}): unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  set(public_libs ${ARG_PUBLIC_LIBS})
  if(ARG_NUMERICS)
    list(APPEND public_libs eddy_numerics)
  endif()
  if(NOT ARG_SOURCES)
    if(ARG_PRIVATE_LIBS)
      message(FATAL_ERROR "eddy_add_library(${name}): a header-only library has no PRIVATE_LIBS")
    endif()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${public_libs})
    return()
  endif()
  add_library(${name})
  target_sources(${name} PRIVATE ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${public_libs} PRIVATE ${ARG_PRIVATE_LIBS} eddy_warnings)
endfunction()

# eddy_add_test(NAME [TSAN] SOURCES src... LIBS lib...) makes one GoogleTest
# binary and registers each of its tests with CTest.
#   TSAN marks a concurrency-heavy test (threads, streams, eddyd processes):
#   its tests get the CTest label "tsan" and the binary joins the tsan_tests
#   target, which scripts/test-tsan.sh builds and runs under ThreadSanitizer.
function(eddy_add_test name)
  cmake_parse_arguments(ARG "TSAN" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main eddy_warnings)
  set(labels "")
  if(ARG_TSAN)
    set(labels LABELS tsan)
    set_property(GLOBAL APPEND PROPERTY eddy_tsan_tests ${name})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ${labels})
endfunction()
