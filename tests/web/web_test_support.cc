#include "tests/web/web_test_support.h"

#include <sys/socket.h>
#include <sys/time.h>

#include "absl/strings/numbers.h"
#include "boost/asio/connect.hpp"
#include "boost/asio/ip/tcp.hpp"
#include "boost/beast/core.hpp"
#include "boost/beast/http.hpp"
#include "boost/beast/websocket.hpp"
#include "grpcpp/grpcpp.h"

namespace eddy::web::testing {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

std::unique_ptr<v1::Sessions::Stub> Stub(const std::string& address) {
  return v1::Sessions::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

void SetDeadline(grpc::ClientContext* context) {
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
}

}  // namespace

Gateway::Gateway(const std::string& eddyd_address)
    : channels_(eddyd_address, client::ChannelSecurity()) {
  hub_ = std::make_unique<WatchHub>(&channels_);
  api_ = std::make_unique<HttpApi>(&channels_, [this] { return StatsJson(counters_, *hub_); });
  server_ = std::make_unique<GatewayServer>(GatewayServer::Options{"127.0.0.1:0", 2, 2}, api_.get(),
                                            hub_.get(), &counters_);
  absl::StatusOr<std::string> address = server_->Start();
  if (address.ok()) address_ = *address;
}

Gateway::~Gateway() {
  server_.reset();  // before the hub: connections unsubscribe
  api_.reset();
  hub_.reset();
}

int Gateway::port() const {
  int port = 0;
  if (!absl::SimpleAtoi(address_.substr(address_.rfind(':') + 1), &port)) return 0;
  return port;
}

v1::Session CreateSession(const std::string& eddyd, int64_t particles, double target_rate) {
  v1::CreateSessionRequest request;
  request.mutable_config()->set_particle_count(particles);
  request.mutable_config()->set_target_rate(target_rate);
  v1::Session session;
  grpc::ClientContext context;
  SetDeadline(&context);
  const grpc::Status status = Stub(eddyd)->CreateSession(&context, request, &session);
  if (!status.ok()) session.set_id("create failed: " + status.error_message());
  return session;
}

std::optional<v1::Session> GetSession(const std::string& eddyd, const std::string& id) {
  v1::GetSessionRequest request;
  request.set_id(id);
  v1::Session session;
  grpc::ClientContext context;
  SetDeadline(&context);
  if (!Stub(eddyd)->GetSession(&context, request, &session).ok()) return std::nullopt;
  return session;
}

HttpResult HttpRequest(int port, const std::string& method, const std::string& target,
                       const std::string& body, bool websocket_upgrade) {
  HttpResult result;
  net::io_context io;
  beast::tcp_stream stream(io);
  beast::error_code ec;
  stream.socket().connect(
      tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)), ec);
  if (ec) {
    result.error = "connect: " + ec.message();
    return result;
  }
  timeval tv{20, 0};
  setsockopt(stream.socket().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  http::request<http::string_body> request(http::string_to_verb(method), target, 11);
  request.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (websocket_upgrade) {
    request.set(http::field::connection, "Upgrade");
    request.set(http::field::upgrade, "websocket");
    request.set(http::field::sec_websocket_version, "13");
    request.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  }
  if (!body.empty()) {
    request.set(http::field::content_type, "application/x-www-form-urlencoded");
    request.body() = body;
  }
  request.prepare_payload();
  http::write(stream, request, ec);
  if (ec) {
    result.error = "write: " + ec.message();
    return result;
  }
  beast::flat_buffer buffer;
  http::response<http::string_body> response;
  http::read(stream, buffer, response, ec);
  if (ec) {
    result.error = "read: " + ec.message();
    return result;
  }
  result.status = static_cast<int>(response.result_int());
  result.content_type = std::string(response[http::field::content_type]);
  result.body = response.body();
  return result;
}

std::string RawExchange(int port, const std::string& bytes) {
  net::io_context io;
  tcp::socket socket(io);
  beast::error_code ec;
  socket.connect(
      tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)), ec);
  if (ec) return "connect: " + ec.message();
  timeval tv{10, 0};
  setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  net::write(socket, net::buffer(bytes), ec);
  std::string received;
  char buffer[4096];
  for (int i = 0; i < 10000; ++i) {  // bounded: 40 MB at most
    const size_t n = socket.read_some(net::buffer(buffer), ec);
    received.append(buffer, n);
    if (ec) break;
  }
  return received;
}

struct WsClient::Impl {
  net::io_context io;
  websocket::stream<tcp::socket> ws{io};
  beast::flat_buffer buffer;
};

WsClient::WsClient(int port, const std::string& target, std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>()) {
  beast::error_code ec;
  impl_->ws.next_layer().connect(
      tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)), ec);
  if (ec) {
    error_ = "connect: " + ec.message();
    return;
  }
  // Synchronous reads have no timeout of their own: the socket's does it.
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((timeout.count() % 1000) * 1000);
  setsockopt(impl_->ws.next_layer().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  websocket::response_type response;
  impl_->ws.handshake(response, "127.0.0.1:" + std::to_string(port), target, ec);
  http_status_ = static_cast<int>(response.result_int());
  http_body_ = response.body();
  if (ec) {
    error_ = "handshake: " + ec.message();
    return;
  }
  ok_ = true;
}

WsClient::~WsClient() {
  beast::error_code ec;
  impl_->ws.next_layer().close(ec);
}

std::optional<WsClient::Message> WsClient::Read() {
  if (!ok_) return std::nullopt;
  beast::error_code ec;
  impl_->buffer.clear();
  impl_->ws.read(impl_->buffer, ec);
  if (ec) {
    error_ = "read: " + ec.message();
    return std::nullopt;
  }
  Message m;
  m.binary = impl_->ws.got_binary();
  m.data = beast::buffers_to_string(impl_->buffer.data());
  return m;
}

}  // namespace eddy::web::testing
