// GatewayServer: eddy-web's sockets — HTTP and WebSocket over Boost.Beast.
//
// Boost.Beast (header-only, Debian libboost-dev) because its WebSocket
// writes are asio-asynchronous with completion handlers: a browser's next
// frame is started from the previous write's completion, which is exactly
// eddyd's "one in flight, one pending" model (LatestWinsQueue), and a
// browser that stops reading only leaves its own write unfinished.
// (civetweb's WebSocket write blocks its thread; libwebsockets is a C event
// loop of its own.) Beast parses HTTP; eddy-web has no parser of its own.
//
// Threads: `io_threads` run asio (each connection on its own strand); HTTP
// requests that call eddyd run on `api_threads`, so a slow eddyd never
// holds the sockets; each upstream stream has its own thread (WatchHub).
// Nothing a browser does blocks another browser, the gateway or a session.
//
// Example:
//   GatewayServer server({"127.0.0.1:0"}, &api, &hub);
//   absl::StatusOr<std::string> address = server.Start();   // "127.0.0.1:41234"
//   ...
//   server.Stop();

#ifndef EDDY_CLIENT_WEB_GATEWAY_SERVER_H_
#define EDDY_CLIENT_WEB_GATEWAY_SERVER_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "client/web/http_api.h"
#include "client/web/watch_hub.h"

namespace eddy::web {

// Counters shared by every connection (the body of /api/stats adds the hub's).
struct GatewayCounters {
  std::atomic<int64_t> browsers{0};         // open WebSocket connections
  std::atomic<uint64_t> frames_sent{0};     // frames written to browsers
  std::atomic<uint64_t> frames_skipped{0};  // replaced while pending (latest wins)
};

class GatewayServer {
 public:
  struct Options {
    std::string listen = "127.0.0.1:0";  // HOST:PORT; port 0 = any free port
    int io_threads = 2;
    int api_threads = 4;
  };

  // `api`, `hub` and `counters` outlive the server.
  GatewayServer(Options options, HttpApi* api, WatchHub* hub, GatewayCounters* counters);
  ~GatewayServer();  // Stop()

  // Binds and starts serving; the bound "HOST:PORT". INVALID_ARGUMENT for
  // a bad --listen, UNAVAILABLE when it cannot be bound.
  absl::StatusOr<std::string> Start();

  // Stops accepting, closes every connection and joins the threads. Idempotent.
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The /api/stats body: browsers, frames sent and skipped, upstream calls.
std::string StatsJson(const GatewayCounters& counters, const WatchHub& hub);

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_GATEWAY_SERVER_H_
