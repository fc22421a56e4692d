// ViewOptions: everything eddy-view is told on its command line, parsed by
// ParseViewOptions (no globals, so tests can parse argument lists).
//
// Example:
//   ViewOptions options;
//   absl::Status parsed = ParseViewOptions({"--offscreen", "--frames", "8", "s-1"}, &options);

#ifndef EDDY_CLIENT_VIEW_OPTIONS_H_
#define EDDY_CLIENT_VIEW_OPTIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/common/channel_security.h"

namespace eddy::view {

struct ViewOptions {
  // host:port of eddyd. Default: $EDDY_SERVER, else localhost:50051.
  std::string server;
  std::string session;  // the session id (positional)
  int width = 1280;     // picture size in pixels, [16, 8192]
  int height = 720;
  // Particles asked of the server; 0 = fitted to the picture
  // (width * height / 20, capped at 200k).
  int64_t max_particles = 0;
  double rate = 60;                      // snapshots per second asked for, (0, 1000]
  std::string encoding = "quantized16";  // or "float32"
  bool trails = true;                    // start with trails on (key t toggles)
  int trail_length = 8;                  // positions kept per particle, [2, 64]
  double point_size = 0;                 // pixels; 0 = from the picture height
  bool offscreen = false;                // render to PNG files with no display
  int frames = 0;                        // offscreen: frames to write (>= 1)
  // Offscreen: seconds to wait for a new snapshot before a frame is drawn
  // anyway (showing the connection state).
  double frame_timeout = 3;
  std::string out = ".";  // PNG folder: offscreen frames and screenshots
  double quit_after = 0;  // windowed: quit after this many seconds; 0 = never
  bool help = false;
  // --tls-ca, --tls-cert, --tls-key, --tls-server-name, --token-file as
  // given (client/common/channel_security.h: the environment fills the rest).
  client::SecurityFlags security_flags;
  // What the channel is made with: LoadChannelSecurity(security_flags), done
  // by main after parsing (parsing reads no files). Plaintext by default.
  client::ChannelSecurity security;
};

// Parses `args` (argv without the program name) into *options. Accepts
// `--name value`, `--name=value`, and `--trails`/`--no-trails`.
// INVALID_ARGUMENT names the flag and value at fault, or a missing session.
absl::Status ParseViewOptions(const std::vector<std::string>& args, ViewOptions* options);

// The --help text: usage, flags with defaults, keys and mouse.
std::string ViewHelp();

// The particle cap for a picture: options.max_particles if set, else
// width * height / 20 capped at 200k.
int64_t ParticleBudget(const ViewOptions& options);

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_OPTIONS_H_
