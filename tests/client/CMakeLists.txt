# Client tests: drawing and flag parsing on their own; every command
# in-process against an in-process EddyServer on loopback (tests may link
# the server; the client libraries may not); and one end-to-end test of the
# real eddyd and eddy binaries.
eddy_add_test(render_test SOURCES render_test.cc LIBS eddy_render)
eddy_add_test(flags_test SOURCES flags_test.cc LIBS eddy_cli)
eddy_add_test(cli_test TSAN SOURCES cli_test.cc LIBS eddy_cli eddy_render eddy_service)

eddy_add_test(cli_end_to_end_test TSAN SOURCES end_to_end_test.cc LIBS eddy_test_support)
add_dependencies(cli_end_to_end_test eddy eddyd)
target_compile_definitions(cli_end_to_end_test PRIVATE
  EDDYD_PATH="$<TARGET_FILE:eddyd>" EDDY_PATH="$<TARGET_FILE:eddy>")
eddy_add_test(routing_test SOURCES routing_test.cc LIBS eddy_client_common)
eddy_add_test(samples_test SOURCES samples_test.cc LIBS eddy_cli eddy_render)
eddy_add_test(output_test SOURCES output_test.cc LIBS eddy_cli eddy_render)
# The clients' channel security (flags, environment, files) and channels
# with TLS, mTLS and tokens to an in-process eddyd.
eddy_add_test(channel_security_test TSAN SOURCES channel_security_test.cc
              LIBS eddy_client_common eddy_service eddy_test_support)
# Joining chunked snapshots, message by message, good and broken streams.
eddy_add_test(snapshot_assembler_test SOURCES snapshot_assembler_test.cc LIBS eddy_client_common)
# The file writers (npy, npz/zip, VTK XML, PLY) at the byte level.
eddy_add_test(files_test SOURCES files_test.cc LIBS eddy_files ZLIB::ZLIB)
# eddy watch's --out table and its .pvd/.npz writers, without a server.
eddy_add_test(snapshot_files_test SOURCES snapshot_files_test.cc LIBS eddy_cli)
