# The Python client's protobuf and gRPC modules, generated from proto/ into
# the package (client/python/eddy/v1/, not checked in) by the package's own
# generator, so that PYTHONPATH=client/python works after the build.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
find_program(EDDY_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
set(eddy_python_stubs)
foreach(m types fields sessions studies)
  list(APPEND eddy_python_stubs ${CMAKE_CURRENT_SOURCE_DIR}/eddy/v1/${m}_pb2.py
       ${CMAKE_CURRENT_SOURCE_DIR}/eddy/v1/${m}_pb2_grpc.py)
endforeach()
file(GLOB eddy_protos ${PROJECT_SOURCE_DIR}/proto/eddy/v1/*.proto)
add_custom_command(
  OUTPUT ${eddy_python_stubs}
  COMMAND ${CMAKE_COMMAND} -E env EDDY_PROTOC=$<TARGET_FILE:protobuf::protoc>
          EDDY_GRPC_PYTHON_PLUGIN=${EDDY_GRPC_PYTHON_PLUGIN}
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/eddy/_codegen.py
          --out ${CMAKE_CURRENT_SOURCE_DIR} --proto ${PROJECT_SOURCE_DIR}/proto
  DEPENDS ${eddy_protos} ${CMAKE_CURRENT_SOURCE_DIR}/eddy/_codegen.py
  COMMENT "Generating the Python client's gRPC stubs (client/python/eddy/v1)")
add_custom_target(eddy_python_stubs ALL DEPENDS ${eddy_python_stubs})
