# eddy-web: the browser gateway (gRPC client of eddyd).

# The gateway as a library, so tests run its pieces in-process.
eddy_add_library(eddy_web
  SOURCES
    frame_format.cc
    json.cc
  PUBLIC_LIBS eddy_proto eddy_client_common protobuf::libprotobuf
              absl::status absl::statusor absl::strings
  PRIVATE_LIBS absl::str_format)
