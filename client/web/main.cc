// eddy-web: the browser gateway. Serves the session list and a WebGL2
// viewer over HTTP, streams snapshots to browsers over WebSocket (binary
// frames, frame_format.h), and turns the page's controls into eddyd calls.
//
//   eddy-web --listen=0.0.0.0:8080 --server=eddyd:50051 [--tls-ca FILE] ...
//
// Logs "eddy-web listening on HOST:PORT" once bound (tests read the port
// when --listen asks for port 0). SIGTERM/SIGINT stop it; exit 0.

#include <signal.h>

#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/cli/flags.h"
#include "client/common/channel_security.h"
#include "client/web/eddyd_channels.h"
#include "client/web/gateway_server.h"
#include "client/web/http_api.h"
#include "client/web/watch_hub.h"

namespace {

int Fail(const absl::Status& status, int code) {
  std::fprintf(stderr, "eddy-web: %s\n", std::string(status.message()).c_str());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  std::string listen = "0.0.0.0:8080";
  std::string server = "localhost:50051";
  int io_threads = 2;
  int api_threads = 4;
  eddy::client::SecurityFlags security_flags;
  eddy::cli::FlagSet flags("eddy-web [flags]",
                           "Browser gateway to eddyd: session list, WebGL2 viewer, controls.");
  flags.AddString("listen", &listen, "HTTP/WebSocket address HOST:PORT (port 0 = any)",
                  "HOST:PORT");
  flags.AddString("server", &server, "eddyd address (sessions are followed to their replica)",
                  "HOST:PORT");
  flags.AddInt("io-threads", &io_threads, "threads serving sockets");
  flags.AddInt("api-threads", &api_threads, "threads making the HTTP endpoints' eddyd calls");
  flags.AddString("tls-ca", &security_flags.tls_ca,
                  "use TLS to eddyd, trusting these CA certificates (default: $EDDY_TLS_CA)",
                  "FILE");
  flags.AddString("tls-cert", &security_flags.tls_cert,
                  "client certificate for mTLS, with --tls-key (default: $EDDY_TLS_CERT)", "FILE");
  flags.AddString("tls-key", &security_flags.tls_key, "its private key (default: $EDDY_TLS_KEY)",
                  "FILE");
  flags.AddString("tls-server-name", &security_flags.tls_server_name,
                  "name to check in eddyd's certificate (default: $EDDY_TLS_SERVER_NAME)", "NAME");
  flags.AddString("token-file", &security_flags.token_file,
                  "bearer token for eddyd (default: $EDDY_TOKEN, else $EDDY_TOKEN_FILE)", "FILE");
  std::vector<std::string> positional;
  if (absl::Status parsed =
          flags.Parse(std::vector<std::string>(argv + 1, argv + argc), &positional);
      !parsed.ok()) {
    return Fail(parsed, 2);
  }
  if (flags.help_requested()) {
    std::fputs(flags.Help().c_str(), stdout);
    return 0;
  }
  if (!positional.empty()) {
    return Fail(absl::InvalidArgumentError(absl::StrCat("unexpected argument ", positional[0])), 2);
  }
  if (io_threads < 1 || io_threads > 64 || api_threads < 1 || api_threads > 64) {
    return Fail(absl::InvalidArgumentError("--io-threads and --api-threads want [1, 64]"), 2);
  }
  absl::StatusOr<eddy::client::ChannelSecurity> security =
      eddy::client::LoadChannelSecurity(security_flags);
  if (!security.ok())
    return Fail(security.status(), absl::IsInvalidArgument(security.status()) ? 2 : 1);

  // Block the stop signals before any thread starts, so that only sigwait
  // below receives them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  eddy::web::EddydChannels channels(server, *std::move(security));
  eddy::web::WatchHub hub(&channels);
  eddy::web::GatewayCounters counters;
  eddy::web::HttpApi api(&channels, [&] { return eddy::web::StatsJson(counters, hub); });
  eddy::web::GatewayServer gateway({listen, io_threads, api_threads}, &api, &hub, &counters);
  absl::StatusOr<std::string> address = gateway.Start();
  if (!address.ok())
    return Fail(address.status(), absl::IsInvalidArgument(address.status()) ? 2 : 1);
  std::fprintf(stderr, "eddy-web listening on %s (eddyd %s)\n", address->c_str(), server.c_str());
  std::fflush(stderr);

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  std::fprintf(stderr, "eddy-web: signal %d, stopping\n", signal_number);
  gateway.Stop();
  return 0;
}
