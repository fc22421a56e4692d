# The clients: thin layers over gRPC and drawing; they never link the
# numerical core (server/*).

# Drawing without gRPC: PNG files, colour maps, rasters, a bitmap font and
# log-log plots (SVG and PNG). Shared by the CLI and the live viewer.
eddy_add_library(eddy_render
  SOURCES
    render/image.cc
    render/png.cc
    render/colormap.cc
    render/raster.cc
    render/font.cc
    render/plot.cc
  PUBLIC_LIBS absl::status absl::statusor
  PRIVATE_LIBS PNG::PNG absl::strings)

# Files other tools read — NumPy .npy/.npz (a ZIP with zlib's CRC-32), VTK
# XML .vtp/.vti/.pvd and PLY — from plain arrays, without gRPC.
eddy_add_library(eddy_files
  SOURCES
    files/atomic_file.cc
    files/npy.cc
    files/npz.cc
    files/ply.cc
    files/vtk_xml.cc
    files/zip.cc
  PUBLIC_LIBS absl::status absl::statusor
  PRIVATE_LIBS ZLIB::ZLIB absl::strings absl::str_format)

# Which replica a call goes to (session ids name their owner), status code
# names, the channels' credentials (TLS, bearer token) and the joining of
# chunked snapshots, for every client.
eddy_add_library(eddy_client_common
  SOURCES
    common/channel_security.cc
    common/routing.cc
    common/snapshot_assembler.cc
    common/status_name.cc
  PUBLIC_LIBS eddy_proto gRPC::grpc++ absl::status absl::statusor
  PRIVATE_LIBS absl::strings)

# The eddy commands as a library (RunCli), so tests run them in-process.
eddy_add_library(eddy_cli
  SOURCES
    cli/cli.cc
    cli/command.cc
    cli/output.cc
    cli/flags.cc
    cli/parse.cc
    cli/field_flags.cc
    cli/recording.cc
    cli/snapshot_files.cc
    cli/stream.cc
    cli/health_command.cc
    cli/session_commands.cc
    cli/watch_command.cc
    cli/render_command.cc
    cli/samples.cc
    cli/field_files.cc
    cli/sample_commands.cc
    cli/lic_command.cc
    cli/study_command.cc
    cli/gallery_command.cc
  PUBLIC_LIBS eddy_proto eddy_render eddy_files eddy_client_common gRPC::grpc++ protobuf::libprotobuf
              absl::status absl::statusor absl::strings
  PRIVATE_LIBS absl::str_format)

add_executable(eddy cli/main.cc)
target_link_libraries(eddy PRIVATE eddy_cli eddy_warnings)
if(EDDY_BUILD_WEB)
  add_subdirectory(web)
endif()
if(EDDY_BUILD_VIEWER)
  add_subdirectory(view)
endif()
if(EDDY_BUILD_PYTHON)
  add_subdirectory(python)
endif()
