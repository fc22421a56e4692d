# eddy-web: the browser gateway (HTTP and WebSocket via Boost.Beast,
# header-only; gRPC client of eddyd). The page's files in assets/ are
# compiled in, so the binary serves them with nothing beside it.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

set(eddy_web_assets
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/viewer.html
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/viewer.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/style.css)
set(eddy_web_assets_cc ${CMAKE_CURRENT_BINARY_DIR}/embedded_assets.cc)
add_custom_command(
  OUTPUT ${eddy_web_assets_cc}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${eddy_web_assets_cc} "-DINPUTS=${eddy_web_assets}"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedAssets.cmake
  DEPENDS ${eddy_web_assets} ${PROJECT_SOURCE_DIR}/cmake/EmbedAssets.cmake
  COMMENT "Embedding eddy-web's page (client/web/assets)"
  VERBATIM)

# The gateway as a library, so tests run its pieces in-process.
eddy_add_library(eddy_web
  SOURCES
    frame_format.cc
    json.cc
    eddyd_channels.cc
    watch_hub.cc
    http_api.cc
    gateway_server.cc
    ${eddy_web_assets_cc}
  PUBLIC_LIBS eddy_proto eddy_client_common gRPC::grpc++ protobuf::libprotobuf
              absl::status absl::statusor absl::strings absl::synchronization absl::time
  PRIVATE_LIBS Boost::headers Threads::Threads absl::str_format)

add_executable(eddy-web main.cc)
target_link_libraries(eddy-web PRIVATE eddy_web eddy_cli eddy_warnings)
