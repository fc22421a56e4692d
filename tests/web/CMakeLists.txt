# eddy-web without a browser: the frame format, the latest-wins queue and
# JSON (pure); HttpApi's routes; WatchHub and the WebSocket against a real
# eddyd (tests/support/eddyd_process.h) with Beast's WebSocket client.
# browser_test.py drives the real page in headless Chromium (Selenium).
find_package(Boost 1.74 REQUIRED)

eddy_add_library(eddy_web_test_support
  SOURCES web_test_support.cc
  PUBLIC_LIBS eddy_web eddy_test_support eddy_proto gRPC::grpc++
  PRIVATE_LIBS Boost::headers absl::strings)

eddy_add_test(web_frame_format_test SOURCES frame_format_test.cc LIBS eddy_web)
eddy_add_test(web_http_api_test TSAN SOURCES http_api_test.cc LIBS eddy_web_test_support)
eddy_add_test(web_gateway_test TSAN SOURCES gateway_test.cc LIBS eddy_web_test_support)
foreach(t web_http_api_test web_gateway_test)
  add_dependencies(${t} eddyd)
  target_compile_definitions(${t} PRIVATE EDDYD_PATH="$<TARGET_FILE:eddyd>")
endforeach()

# The page in headless Chromium (tests/web/browser_test.py): the session
# list and its create form, particles drawn
# and moving, the pause/step buttons acting on eddyd, a stalled WebSocket
# peer not slowing the browser, showing an eddyd outage and streaming again
# by itself when eddyd is back, the screenshot button. Debian's python3 for
# its selenium module; skipped (77) without selenium or chromium. Serial:
# a browser on SwiftShader uses whole cores, and the stalled-peer case
# compares two rates measured in one run.
set(eddy_browser_cases
  SessionListAndCreateForm index
  PageShowsMovingParticles page
  PauseAndStepButtonsActOnTheSession pause
  StalledPeerDoesNotSlowTheBrowser stalled
  ReconnectsWhenEddydComesBack reconnect
  ScreenshotButtonDownloadsAPng screenshot)
while(eddy_browser_cases)
  list(POP_FRONT eddy_browser_cases name case)
  add_test(NAME WebBrowser.${name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
                   --eddyd $<TARGET_FILE:eddyd> --eddy $<TARGET_FILE:eddy>
                   --eddy-web $<TARGET_FILE:eddy-web> ${case})
  set_tests_properties(WebBrowser.${name} PROPERTIES
                       SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE LABELS tsan)
endwhile()
