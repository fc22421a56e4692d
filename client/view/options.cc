#include "client/view/options.h"

#include <cstdlib>
#include <functional>
#include <map>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace eddy::view {
namespace {

absl::Status Bad(const std::string& flag, const std::string& value, const std::string& allowed) {
  return absl::InvalidArgumentError(absl::StrCat("--", flag, "=", value, " is invalid: ", allowed));
}

}  // namespace

absl::Status ParseViewOptions(const std::vector<std::string>& args, ViewOptions* options) {
  ViewOptions& o = *options;
  if (const char* env = std::getenv("EDDY_SERVER"); env != nullptr && *env != '\0') {
    o.server = env;
  } else {
    o.server = "localhost:50051";
  }

  using Setter = std::function<absl::Status(const std::string& name, const std::string& value)>;
  auto int_in = [](int* target, int lo, int hi) -> Setter {
    return [=](const std::string& name, const std::string& v) {
      int x = 0;
      if (!absl::SimpleAtoi(v, &x) || x < lo || x > hi) {
        return Bad(name, v, absl::StrCat("want an integer in [", lo, ", ", hi, "]"));
      }
      *target = x;
      return absl::OkStatus();
    };
  };
  auto double_in = [](double* target, double lo, double hi, bool open_lo) -> Setter {
    return [=](const std::string& name, const std::string& v) {
      double x = 0;
      if (!absl::SimpleAtod(v, &x) || !(open_lo ? x > lo : x >= lo) || x > hi) {
        return Bad(name, v,
                   absl::StrCat("want a number in ", open_lo ? "(" : "[", lo, ", ", hi, "]"));
      }
      *target = x;
      return absl::OkStatus();
    };
  };
  auto text = [](std::string* target) -> Setter {
    return [=](const std::string& name, const std::string& v) {
      if (v.empty()) return Bad(name, v, "want a non-empty value");
      *target = v;
      return absl::OkStatus();
    };
  };
  const std::map<std::string, Setter> valued = {
      {"server",
       [&](const std::string&, const std::string& v) {
         o.server = v;
         return absl::OkStatus();
       }},
      {"width", int_in(&o.width, 16, 8192)},
      {"height", int_in(&o.height, 16, 8192)},
      {"max-particles",
       [&](const std::string& name, const std::string& v) {
         int64_t x = 0;
         if (!absl::SimpleAtoi(v, &x) || x < 0 || x > 1000000000) {
           return Bad(name, v, "want an integer in [0, 1e9] (0 = fitted to the picture)");
         }
         o.max_particles = x;
         return absl::OkStatus();
       }},
      {"rate", double_in(&o.rate, 0, 1000, true)},
      {"encoding",
       [&](const std::string& name, const std::string& v) {
         if (v != "quantized16" && v != "float32")
           return Bad(name, v, "want quantized16 or float32");
         o.encoding = v;
         return absl::OkStatus();
       }},
      {"trail-length", int_in(&o.trail_length, 2, 64)},
      {"point-size", double_in(&o.point_size, 0, 64, false)},
      {"frames", int_in(&o.frames, 1, 1000000)},
      {"frame-timeout", double_in(&o.frame_timeout, 0, 3600, true)},
      {"out",
       [&](const std::string&, const std::string& v) {
         o.out = v;
         return absl::OkStatus();
       }},
      {"quit-after", double_in(&o.quit_after, 0, 1e7, false)},
      {"tls-ca", text(&o.security_flags.tls_ca)},
      {"tls-cert", text(&o.security_flags.tls_cert)},
      {"tls-key", text(&o.security_flags.tls_key)},
      {"tls-server-name", text(&o.security_flags.tls_server_name)},
      {"token-file", text(&o.security_flags.token_file)},
  };
  const std::map<std::string, bool*> booleans = {
      {"offscreen", &o.offscreen}, {"trails", &o.trails}, {"help", &o.help}};

  std::vector<std::string> positional;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "-h" || arg == "--help") {
      o.help = true;
      continue;
    }
    if (!absl::StartsWith(arg, "--") || arg == "--") {
      if (arg != "--") positional.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::string value;
    bool has_value = false;
    if (size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    if (auto b = booleans.find(name); b != booleans.end()) {
      if (!has_value || value == "true") {
        *b->second = true;
      } else if (value == "false") {
        *b->second = false;
      } else {
        return Bad(name, value, "want true or false");
      }
      continue;
    }
    if (absl::StartsWith(name, "no-") && booleans.count(name.substr(3)) && !has_value) {
      *booleans.at(name.substr(3)) = false;
      continue;
    }
    auto setter = valued.find(name);
    if (setter == valued.end()) {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name, " (see --help)"));
    }
    if (!has_value) {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(absl::StrCat("--", name, " needs a value"));
      }
      value = args[++i];
    }
    if (absl::Status s = setter->second(name, value); !s.ok()) return s;
  }
  if (o.help) return absl::OkStatus();
  if (positional.size() != 1) {
    return absl::InvalidArgumentError(
        positional.empty() ? "missing the SESSION id (see --help)"
                           : absl::StrCat("expected one SESSION id, got ", positional.size()));
  }
  o.session = positional[0];
  if (o.offscreen && o.frames < 1) {
    return absl::InvalidArgumentError("--offscreen needs --frames N (N >= 1)");
  }
  return absl::OkStatus();
}

int64_t ParticleBudget(const ViewOptions& options) {
  if (options.max_particles > 0) return options.max_particles;
  const int64_t fitted = static_cast<int64_t>(options.width) * options.height / 20;
  return fitted < 200000 ? fitted : 200000;
}

std::string ViewHelp() {
  return R"(eddy-view: watch an eddy session's particles live.

Usage: eddy-view [flags] SESSION
       eddy-view --offscreen --frames N --out DIR [flags] SESSION

Flags:
  --server HOST:PORT     eddyd address (default: $EDDY_SERVER, else localhost:50051)
  --width N, --height N  picture size in pixels (default: 1280 x 720)
  --max-particles N      particles asked of the server; 0 = fitted to the picture,
                         width*height/20 capped at 200000 (default: 0)
  --rate HZ              snapshots per second asked for (default: 60)
  --encoding E           quantized16 (half the bytes) or float32 (default: quantized16)
  --[no-]trails          start with trails on or off (default: on)
  --trail-length K       positions kept per particle for trails, 2..64 (default: 8)
  --point-size PX        particle size in pixels; 0 = from the height (default: 0)
  --offscreen            no window: render to DIR/frame_0000.png, ... (EGL, no display)
  --frames N             offscreen: frames to write, one per new snapshot
  --frame-timeout S      offscreen: seconds to wait for a new snapshot before a frame
                         is drawn anyway (default: 3)
  --out DIR              folder for offscreen frames and screenshots (default: .)
  --quit-after S         windowed: quit after S seconds; 0 = never (default: 0)
  --tls-ca FILE          use TLS, trusting the CA certificates in FILE (PEM)
                         (default: $EDDY_TLS_CA, else plaintext)
  --tls-cert FILE        client certificate for mTLS, with --tls-key (default: $EDDY_TLS_CERT)
  --tls-key FILE         its private key (default: $EDDY_TLS_KEY)
  --tls-server-name NAME name to check in the server's certificate instead of the
                         --server host (default: $EDDY_TLS_SERVER_NAME)
  --token-file FILE      send the bearer token in FILE on every call (default:
                         $EDDY_TOKEN, the token itself, else $EDDY_TOKEN_FILE)
  -h, --help             this text

Keys (window):
  space    pause / resume the session (UpdateSession run_state)
  .        run one step (StepSession 1)
  + / -    target rate x 1.5 / / 1.5 (UpdateSession target_rate)
  r        reset the camera to the session bounds
  t        trails on / off
  s        save a screenshot PNG into --out (the path is printed)
  q, Esc   quit

Mouse: left-drag orbits (3D) or pans (2D); right-drag or shift+left-drag pans;
wheel zooms.
)";
}

}  // namespace eddy::view
