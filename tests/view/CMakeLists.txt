# Viewer tests: the pure scene code, SessionLink against an in-process eddyd,
# and the real eddy-view binary (offscreen, and windowed under Xvfb).
eddy_add_library(eddy_view_test_support
  SOURCES test_support.cc
  PUBLIC_LIBS eddy_proto eddy_render eddy_service eddy_test_support
  PRIVATE_LIBS eddy_view GTest::gtest)
target_compile_definitions(eddy_view_test_support
  PRIVATE EDDY_VIEW_BINARY="$<TARGET_FILE:eddy-view>")

eddy_add_test(view_scene_test SOURCES scene_test.cc LIBS eddy_view)
eddy_add_test(view_session_link_test TSAN SOURCES session_link_test.cc
              LIBS eddy_view_test_support eddy_view)
eddy_add_test(eddy_view_test TSAN SOURCES eddy_view_test.cc
              LIBS eddy_view_test_support eddy_render)
add_dependencies(eddy_view_test eddy-view)
