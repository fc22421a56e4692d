# Service tests: an in-process eddyd on a real loopback channel.
eddy_add_test(fields_service_test TSAN SOURCES fields_service_test.cc LIBS eddy_service eddy_test_support)
eddy_add_test(studies_service_test TSAN SOURCES studies_service_test.cc LIBS eddy_service eddy_test_support)
eddy_add_test(sessions_service_test TSAN SOURCES sessions_service_test.cc
              LIBS eddy_service eddy_client_common eddy_test_support)
# The snapshot encoder and the frame's pooled arrays.
eddy_add_test(snapshot_test SOURCES snapshot_test.cc LIBS eddy_service)
# The viewers of one session, with frames published by the test.
eddy_add_test(stream_hub_test TSAN SOURCES stream_hub_test.cc
              LIBS eddy_service eddy_client_common eddy_test_support)

# The real eddyd binary on SIGTERM.
eddy_add_test(shutdown_test TSAN SOURCES shutdown_test.cc LIBS eddy_proto eddy_test_support gRPC::grpc++)
add_dependencies(shutdown_test eddyd)
target_compile_definitions(shutdown_test PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")

# The real eddyd binary under each --simd target.
eddy_add_test(eddyd_simd_test SOURCES eddyd_simd_test.cc
              LIBS eddy_proto eddy_field eddy_test_support gRPC::grpc++ absl::strings)
add_dependencies(eddyd_simd_test eddyd)
target_compile_definitions(eddyd_simd_test PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")

# The service's conversions, without a server.
eddy_add_test(convert_test SOURCES convert_test.cc LIBS eddy_service)

# The whole EddyServer: rules shared by every RPC.
eddy_add_test(server_test TSAN SOURCES server_test.cc LIBS eddy_service)
# RunConvergence on a live session's field (session_id).
eddy_add_test(session_study_test TSAN SOURCES session_study_test.cc LIBS eddy_service)

# Durable sessions: in-process servers sharing a state directory.
eddy_add_test(durability_test TSAN SOURCES durability_test.cc LIBS eddy_service eddy_test_support)
# Durable sessions with the real eddyd: SIGTERM, kill -9, damaged files,
# a full disk, a second process on the same directory.
eddy_add_test(durability_process_test TSAN SOURCES durability_process_test.cc
              LIBS eddy_service eddy_store eddy_test_support)
add_dependencies(durability_process_test eddyd)
target_compile_definitions(durability_process_test PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")

# Bearer tokens and roles: the token table, every RPC with and without the
# right token, health and reflection open.
eddy_add_test(auth_test TSAN SOURCES auth_test.cc LIBS eddy_service eddy_test_support)

# TLS and mTLS with certificates made by openssl at test time; rotation.
eddy_add_test(tls_test TSAN SOURCES tls_test.cc LIBS eddy_service eddy_test_support)

# The real eddyd with TLS and tokens: SIGHUP rotation, bad files at start.
eddy_add_test(eddyd_security_test TSAN SOURCES eddyd_security_test.cc
              LIBS eddy_proto eddy_test_support gRPC::grpc++ absl::strings)
add_dependencies(eddyd_security_test eddyd)
target_compile_definitions(eddyd_security_test PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")

# Issue 12: 200 WatchSession streams against the real eddyd, each checked for
# order and for ending only when cancelled, with health probed meanwhile (a
# bounded bench/load_bench.cc; correctness only, no timing).
eddy_add_test(stream_load_test TSAN SOURCES stream_load_test.cc
              LIBS eddy_stream_load eddy_test_support gRPC::grpc++ absl::strings)
add_dependencies(stream_load_test eddyd)
target_compile_definitions(stream_load_test PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")
