# eddy-view: the live viewer. gRPC and drawing only (eddy_proto, eddy_render,
# OpenGL, SDL2); it never links the numerical core.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(SDL2 REQUIRED)

eddy_add_library(eddy_view
  SOURCES
    options.cc
    frame.cc
    session_link.cc
    camera.cc
    trails.cc
    scene_geometry.cc
    scene_renderer.cc
    offscreen_context.cc
    viewer.cc
  PUBLIC_LIBS eddy_proto eddy_render eddy_client_common glm::glm gRPC::grpc++ absl::status
              absl::statusor absl::synchronization absl::time
  PRIVATE_LIBS OpenGL::OpenGL OpenGL::EGL SDL2::SDL2 absl::strings
               absl::str_format)

add_executable(eddy-view main.cc)
target_link_libraries(eddy-view PRIVATE eddy_view eddy_warnings)
