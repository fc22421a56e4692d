# libFuzzer targets (EDDY_BUILD_FUZZERS=ON, clang): fuzz_<name>, each fed
# from its seed corpus in tests/fuzz/corpus/<name>/. Build them all with the
# `fuzzers` target; scripts/test-fuzz.sh builds and runs each for a bounded
# time. Every eddy target of a fuzz build is compiled with
# -fsanitize=fuzzer-no-link (the top CMakeLists.txt); only these link the
# fuzzer's main.
add_custom_target(fuzzers)

# eddy_add_fuzzer(NAME SOURCES src... LIBS lib... [DEFINES def...])
function(eddy_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(fuzz_${name} ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS} eddy_warnings)
  target_compile_definitions(fuzz_${name} PRIVATE ${ARG_DEFINES})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers fuzz_${name})
endfunction()

# Requests: parse, validation and conversion, then the core call.
eddy_add_fuzzer(create_session SOURCES fuzz_create_session.cc LIBS eddy_service)
eddy_add_fuzzer(update_session SOURCES fuzz_update_session.cc LIBS eddy_service)
eddy_add_fuzzer(sample_noise SOURCES fuzz_fields.cc LIBS eddy_service DEFINES FUZZ_FIELDS_RPC=1)
eddy_add_fuzzer(sample_velocity SOURCES fuzz_fields.cc LIBS eddy_service DEFINES FUZZ_FIELDS_RPC=2)
eddy_add_fuzzer(render_lic SOURCES fuzz_fields.cc LIBS eddy_service DEFINES FUZZ_FIELDS_RPC=3)
eddy_add_fuzzer(run_convergence SOURCES fuzz_run_convergence.cc LIBS eddy_service)
# Snapshots: the server's encoder and the clients' decoder, and recordings.
eddy_add_fuzzer(watch_session SOURCES fuzz_watch_session.cc LIBS eddy_service eddy_cli)
eddy_add_fuzzer(snapshot_decode SOURCES fuzz_snapshot_decode.cc LIBS eddy_cli)
eddy_add_fuzzer(recording SOURCES fuzz_recording.cc LIBS eddy_cli)
# Durable sessions: the checkpoint reader eddyd runs on its state directory.
eddy_add_fuzzer(checkpoint SOURCES fuzz_checkpoint.cc LIBS eddy_store PkgConfig::XXHASH)
