// Test support for eddy-web: a real eddyd child process, an in-process
// gateway in front of it, direct gRPC calls to check what the gateway did,
// and a tiny synchronous WebSocket client (Beast's) with a read timeout.

#ifndef EDDY_TESTS_WEB_WEB_TEST_SUPPORT_H_
#define EDDY_TESTS_WEB_WEB_TEST_SUPPORT_H_

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "client/web/eddyd_channels.h"
#include "client/web/gateway_server.h"
#include "client/web/http_api.h"
#include "client/web/watch_hub.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "tests/support/eddyd_process.h"

namespace eddy::web::testing {

// eddyd on a free port and a gateway (HttpApi, WatchHub, GatewayServer) in
// this process in front of it, on 127.0.0.1 at a free port.
class Gateway {
 public:
  explicit Gateway(const std::string& eddyd_address);
  ~Gateway();
  const std::string& address() const { return address_; }  // "127.0.0.1:N"
  int port() const;
  HttpApi& api() { return *api_; }
  WatchHub& hub() { return *hub_; }
  GatewayCounters& counters() { return counters_; }

 private:
  EddydChannels channels_;
  std::unique_ptr<WatchHub> hub_;
  GatewayCounters counters_;
  std::unique_ptr<HttpApi> api_;
  std::unique_ptr<GatewayServer> server_;
  std::string address_;
};

// Direct calls to eddyd (not through the gateway).
v1::Session CreateSession(const std::string& eddyd, int64_t particles, double target_rate = 60);
std::optional<v1::Session> GetSession(const std::string& eddyd, const std::string& id);

// One HTTP/1.1 request over a fresh connection (Beast's client); with
// `websocket_upgrade` it carries the upgrade headers of a browser's
// handshake, to see what the gateway answers when it declines one.
struct HttpResult {
  int status = 0;  // 0 = no response (error says why)
  std::string content_type;
  std::string body;
  std::string error;
};
HttpResult HttpRequest(int port, const std::string& method, const std::string& target,
                       const std::string& body = "", bool websocket_upgrade = false);

// Sends `bytes` on a fresh connection and returns everything the server
// sends back until it closes (or 10 s pass): for requests no HTTP client
// would make.
std::string RawExchange(int port, const std::string& bytes);

// A blocking WebSocket client. Every read gives up after `timeout`.
class WsClient {
 public:
  // Connects and does the handshake for `target` (e.g. "/ws?id=..."); on
  // failure ok() is false and error() / http_status() say why.
  WsClient(int port, const std::string& target,
           std::chrono::milliseconds timeout = std::chrono::seconds(20));
  ~WsClient();
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  int http_status() const { return http_status_; }
  const std::string& http_body() const { return http_body_; }

  struct Message {
    bool binary = false;
    std::string data;
  };
  // The next message, or nothing (closed, timed out: error() says).
  std::optional<Message> Read();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool ok_ = false;
  std::string error_;
  int http_status_ = 0;
  std::string http_body_;
};

}  // namespace eddy::web::testing

#endif  // EDDY_TESTS_WEB_WEB_TEST_SUPPORT_H_
