# The wire contract: eddy/v1/*.proto compiled to C++ messages and gRPC stubs.
set(EDDY_PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/eddy/v1/types.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/eddy/v1/sessions.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/eddy/v1/fields.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/eddy/v1/studies.proto
  # The standard health service; Debian ships no C++ client stub for it.
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)

add_library(eddy_proto)
target_sources(eddy_proto PRIVATE ${EDDY_PROTO_FILES})
protobuf_generate(TARGET eddy_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET eddy_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(eddy_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(eddy_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
