# eddy-web: the browser gateway (gRPC client of eddyd).
find_package(Threads REQUIRED)

# The gateway as a library, so tests run its pieces in-process.
eddy_add_library(eddy_web
  SOURCES
    frame_format.cc
    json.cc
    eddyd_channels.cc
    watch_hub.cc
  PUBLIC_LIBS eddy_proto eddy_client_common gRPC::grpc++ protobuf::libprotobuf
              absl::status absl::statusor absl::strings absl::synchronization absl::time
  PRIVATE_LIBS Threads::Threads absl::str_format)
