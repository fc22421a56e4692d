# The numerical core: plain C++ on GLM and Abseil (no gRPC, no protobuf, no
# threads, no I/O). Each folder is one library (eddy_add_library, in
# cmake/EddyHelpers.cmake, says which edges are PUBLIC).

# Checked contracts, the SplitMix64 generator and status helpers (headers).
eddy_add_library(eddy_util
  PUBLIC_LIBS absl::status absl::strings)

eddy_add_library(eddy_field NUMERICS
  SOURCES
    field/permutation.cc
    field/noise.cc
    field/fbm.cc
    field/fbm_kernels.cc
    field/obstacles.cc
    field/field_params.cc
    field/simd.cc
  PUBLIC_LIBS eddy_util glm::glm absl::status absl::statusor absl::strings
  PRIVATE_LIBS PkgConfig::HWY)
# Highway targets of the SIMD kernels (simd.h): AVX-512 with VBMI (AVX3_DL,
# opt-in in Highway 1.0: its byte permutes replace the kernels' gathers),
# AVX-512, AVX2, SSE4 and the scalar fallback. SSSE3 is left out: every
# x86-64 CPU with SSSE3 but not SSE4 is older than 2008, and each target
# costs a compilation of the kernels.
set(eddy_hwy_targets HWY_DISABLED_TARGETS=HWY_SSSE3 HWY_WANT_AVX3_DL)
target_compile_definitions(eddy_field PRIVATE ${eddy_hwy_targets})

eddy_add_library(eddy_integrate NUMERICS
  PUBLIC_LIBS eddy_util absl::status absl::statusor absl::strings)

eddy_add_library(eddy_sim NUMERICS
  SOURCES
    sim/density.cc
    sim/emitters.cc
    sim/particles.cc
    sim/simulation.cc
  PUBLIC_LIBS eddy_field eddy_integrate eddy_util glm::glm absl::status absl::strings)

eddy_add_library(eddy_analysis NUMERICS
  SOURCES
    analysis/order_fit.cc
    analysis/study.cc
    analysis/diagnostics.cc
    analysis/field_study.cc
    analysis/lic.cc
    analysis/lic_kernels.cc
    analysis/sampling.cc
  PUBLIC_LIBS eddy_field eddy_integrate absl::status absl::statusor absl::strings
  PRIVATE_LIBS eddy_util glm::glm absl::str_format absl::synchronization absl::time
    PkgConfig::HWY)
# The LIC kernels are compiled for the field kernels' targets (simd.h).
target_compile_definitions(eddy_analysis PRIVATE ${eddy_hwy_targets})

# Checkpoints: the session file format and its atomic I/O (POSIX files;
# no protobuf: a session's config is an opaque blob here).
eddy_add_library(eddy_store
  SOURCES
    store/checkpoint.cc
  PUBLIC_LIBS eddy_sim absl::status absl::statusor absl::strings
  PRIVATE_LIBS PkgConfig::XXHASH absl::str_format)

# The service layer: the only code that knows protobuf and gRPC.
eddy_add_library(eddy_service
  SOURCES
    service/auth.cc
    service/call_tracker.cc
    service/grpc_status.cc
    service/call_watch.cc
    service/convert_types.cc
    service/convert_sessions.cc
    service/convert_fields.cc
    service/convert_studies.cc
    service/parse_errors.cc
    service/read_file.cc
    service/request_checks.cc
    service/log.cc
    service/metrics.cc
    service/dispatcher.cc
    service/snapshot.cc
    service/stream_hub.cc
    service/session.cc
    service/checkpointer.cc
    service/scheduler.cc
    service/session_manager.cc
    service/sessions_service.cc
    service/server.cc
    service/fields_service.cc
    service/studies_service.cc
    service/tls.cc
  PUBLIC_LIBS eddy_proto eddy_store eddy_sim eddy_analysis eddy_field eddy_integrate eddy_util gRPC::grpc++
              protobuf::libprotobuf absl::core_headers absl::status absl::statusor absl::strings
              absl::str_format absl::synchronization absl::time
  PRIVATE_LIBS gRPC::grpc++_reflection glm::glm absl::int128 OpenSSL::Crypto
               prometheus-cpp::pull prometheus-cpp::core)
# eddy_build_info{version} (metrics.cc, via server.cc).
target_compile_definitions(eddy_service PRIVATE EDDY_VERSION="${PROJECT_VERSION}")

add_executable(eddyd main.cc)
target_link_libraries(eddyd PRIVATE eddy_service eddy_field absl::flags absl::flags_config
                      absl::flags_parse absl::flags_usage absl::strings absl::time eddy_warnings)
