// eddy-view: a live viewer of one eddy session.
//
//   eddy-view [--server HOST:PORT] [--tls-ca FILE] [--token-file FILE] SESSION
//   eddy-view --offscreen --frames N --out DIR SESSION
//
// Draws the session's particles from WatchSession with OpenGL, in an SDL2
// window or (--offscreen) into PNG files through EGL with no display. See
// --help for flags, keys and the mouse.

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "client/view/options.h"
#include "client/view/viewer.h"

int main(int argc, char** argv) {
  eddy::view::ViewOptions options;
  const absl::Status parsed =
      eddy::view::ParseViewOptions(std::vector<std::string>(argv + 1, argv + argc), &options);
  if (!parsed.ok()) {
    std::fprintf(stderr, "eddy-view: %s\n", std::string(parsed.message()).c_str());
    return 2;
  }
  if (options.help) {
    std::fputs(eddy::view::ViewHelp().c_str(), stdout);
    return 0;
  }
  absl::StatusOr<eddy::client::ChannelSecurity> security =
      eddy::client::LoadChannelSecurity(options.security_flags);
  if (!security.ok()) {
    std::fprintf(stderr, "eddy-view: %s\n", std::string(security.status().message()).c_str());
    return absl::IsInvalidArgument(security.status()) ? 2 : 1;
  }
  options.security = std::move(*security);
  return options.offscreen ? eddy::view::RunOffscreen(options) : eddy::view::RunWindowed(options);
}
