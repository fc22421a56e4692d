#include "client/web/gateway_server.h"

#include <array>
#include <chrono>
#include <optional>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "boost/asio/dispatch.hpp"
#include "boost/asio/ip/tcp.hpp"
#include "boost/asio/post.hpp"
#include "boost/asio/strand.hpp"
#include "boost/asio/thread_pool.hpp"
#include "boost/beast/core.hpp"
#include "boost/beast/http.hpp"
#include "boost/beast/websocket.hpp"
#include "client/web/json.h"
#include "client/web/latest_wins_queue.h"

namespace eddy::web {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr auto kRequestTimeout = std::chrono::seconds(30);
constexpr size_t kMaxRequestBody = 64 * 1024;

struct Shared {
  HttpApi* api;
  WatchHub* hub;
  GatewayCounters* counters;
  net::thread_pool* api_pool;
};

// One browser's WebSocket: frames from its WatchHub subscription go through
// a LatestWinsQueue, so the socket has at most one write in flight and one
// frame pending. Everything runs on the connection's strand.
class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(tcp::socket&& socket, const Shared& shared, WatchOptions options)
      : ws_(std::move(socket)), shared_(shared), options_(std::move(options)) {}

  ~WebSocketSession() {
    if (counted_) --shared_.counters->browsers;
  }

  void Run(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& response) { response.set(http::field::server, "eddy-web"); }));
    ws_.async_accept(request,
                     beast::bind_front_handler(&WebSocketSession::OnAccept, shared_from_this()));
  }

 private:
  using Frame = std::shared_ptr<const SharedFrame>;

  void OnAccept(beast::error_code ec) {
    if (ec) return;
    counted_ = true;
    ++shared_.counters->browsers;
    // The hub calls these on its stream thread under its lock: they only
    // post to this strand, with a weak reference, so that the session is
    // never destroyed (and never unsubscribes) inside the hub's lock.
    auto executor = ws_.get_executor();
    std::weak_ptr<WebSocketSession> weak = weak_from_this();
    WatchHub::Subscriber subscriber;
    subscriber.on_frame = [executor, weak](Frame frame) {
      net::post(executor, [weak, frame = std::move(frame)]() mutable {
        if (auto self = weak.lock()) self->OnFrame(std::move(frame));
      });
    };
    subscriber.on_end = [executor, weak](const absl::Status& status) {
      net::post(executor, [weak, status] {
        if (auto self = weak.lock()) self->OnUpstreamEnd(status);
      });
    };
    subscription_ = shared_.hub->Subscribe(options_, std::move(subscriber));
    DoRead();
  }

  // Browsers send nothing we act on (controls go through HTTP), but reading
  // answers pings and notices a close or a dead peer.
  void DoRead() {
    ws_.async_read(read_buffer_,
                   beast::bind_front_handler(&WebSocketSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec) {
      closing_ = true;
      subscription_.reset();
      return;
    }
    read_buffer_.consume(read_buffer_.size());
    DoRead();
  }

  void OnFrame(Frame frame) {
    if (closing_) return;
    // Counted here rather than when the next write starts: a browser that
    // has stopped reading never starts one.
    if (queue_.has_pending()) {
      ++shared_.counters->frames_skipped;
      // The replaced frame's own skipped count (eddyd's, for the gateway's
      // stream) is carried over, so that the browser's sum stays exact.
      carried_skips_ += queue_.pending()->header.skipped;
    }
    if (std::optional<Frame> now = queue_.Push(std::move(frame))) StartWrite(std::move(*now));
  }

  void StartWrite(Frame frame) {
    FrameHeader header = frame->header;
    header.skipped += queue_.TakeSkipped() + std::exchange(carried_skips_, 0);
    header_bytes_ = EncodeFrameHeader(header);
    in_flight_ = std::move(frame);
    ws_.binary(true);
    const std::array<net::const_buffer, 2> buffers = {
        net::buffer(header_bytes_), net::buffer(in_flight_->body.data(), in_flight_->body.size())};
    ws_.async_write(buffers,
                    beast::bind_front_handler(&WebSocketSession::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, size_t) {
    in_flight_.reset();
    if (ec) {
      closing_ = true;
      subscription_.reset();
      return;
    }
    ++shared_.counters->frames_sent;
    if (!end_text_.empty()) {
      SendEnd();
      return;
    }
    if (std::optional<Frame> next = queue_.WriteDone()) StartWrite(std::move(*next));
  }

  // The upstream call ended: tell the page why (a JSON text message, the
  // same body as an HTTP error) and close; the page reconnects with backoff.
  void OnUpstreamEnd(const absl::Status& status) {
    subscription_.reset();
    if (closing_) return;
    closing_ = true;
    end_text_ = ErrorJson(status);
    if (!queue_.in_flight()) SendEnd();
  }

  void SendEnd() {
    ws_.text(true);
    ws_.async_write(
        net::buffer(end_text_), [self = shared_from_this()](beast::error_code ec, size_t) {
          if (ec) return;
          self->ws_.async_close(websocket::close_reason(websocket::close_code::try_again_later),
                                [self](beast::error_code) {});
        });
  }

  websocket::stream<beast::tcp_stream> ws_;
  const Shared shared_;
  const WatchOptions options_;
  std::unique_ptr<WatchHub::Subscription> subscription_;
  LatestWinsQueue<Frame> queue_;
  std::array<char, kFrameHeaderBytes> header_bytes_{};
  Frame in_flight_;  // keeps the body alive while it is written
  beast::flat_buffer read_buffer_;
  std::string end_text_;
  uint64_t carried_skips_ = 0;  // upstream skips of frames replaced while pending
  bool closing_ = false;
  bool counted_ = false;
};

// One HTTP connection: requests in turn (keep-alive); a WebSocket upgrade
// of /ws hands the socket to a WebSocketSession.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, const Shared& shared)
      : stream_(std::move(socket)), shared_(shared) {}

  void Run() {
    net::dispatch(stream_.get_executor(),
                  beast::bind_front_handler(&HttpSession::DoRead, shared_from_this()));
  }

 private:
  void DoRead() {
    parser_.emplace();
    parser_->body_limit(kMaxRequestBody);
    stream_.expires_after(kRequestTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, size_t) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec) {
      // A request Beast could not parse (or too large) gets a 400 when the
      // connection still works; timeouts and resets just close.
      if (ec.category() == http::make_error_code(http::error::bad_target).category()) {
        Write(ErrorReply(
                  absl::InvalidArgumentError(absl::StrCat("bad HTTP request: ", ec.message()))),
              11, false);
      }
      return;
    }
    http::request<http::string_body> request = parser_->release();
    if (websocket::is_upgrade(request)) {
      Upgrade(std::move(request));
      return;
    }
    const unsigned version = request.version();
    const bool keep_alive = request.keep_alive();
    // eddyd calls block: run them on the API pool, write on this strand.
    net::post(*shared_.api_pool, [self = shared_from_this(), request = std::move(request), version,
                                  keep_alive] {
      HttpReply reply = self->shared_.api->Handle(std::string(request.method_string()),
                                                  std::string(request.target()), request.body());
      net::post(self->stream_.get_executor(),
                [self, reply = std::move(reply), version, keep_alive]() mutable {
                  self->Write(std::move(reply), version, keep_alive);
                });
    });
  }

  void Upgrade(http::request<http::string_body> request) {
    std::string path;
    Params params;
    absl::Status split = SplitTarget(std::string(request.target()), &path, &params);
    if (split.ok() && path != "/ws") {
      split = absl::NotFoundError(absl::StrCat("no WebSocket at ", path, " (use /ws?id=...)"));
    }
    absl::StatusOr<WatchOptions> options =
        split.ok() ? ParseWatchOptions(params) : absl::StatusOr<WatchOptions>(split);
    if (!options.ok()) {
      Write(ErrorReply(options.status()), request.version(), false);
      return;
    }
    stream_.expires_never();  // the WebSocket has its own timeouts
    std::make_shared<WebSocketSession>(stream_.release_socket(), shared_, *std::move(options))
        ->Run(std::move(request));
  }

  void Write(HttpReply reply, unsigned version, bool keep_alive) {
    auto response = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(reply.status), version);
    response->set(http::field::server, "eddy-web");
    response->set(http::field::content_type, reply.content_type);
    response->set(http::field::cache_control, "no-store");
    response->keep_alive(keep_alive);
    response->body() = std::move(reply.body);
    response->prepare_payload();
    http::async_write(
        stream_, *response,
        [self = shared_from_this(), response, keep_alive](beast::error_code ec, size_t) {
          if (ec) return;
          if (!keep_alive) {
            self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
            return;
          }
          self->DoRead();
        });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  const Shared shared_;
};

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(net::io_context& io, const Shared& shared) : io_(io), acceptor_(io), shared_(shared) {}

  absl::StatusOr<std::string> Open(const std::string& listen) {
    const size_t colon = listen.rfind(':');
    int port = 0;
    if (colon == std::string::npos || !absl::SimpleAtoi(listen.substr(colon + 1), &port) ||
        port < 0 || port > 65535) {
      return absl::InvalidArgumentError(
          absl::StrCat("--listen=", listen, ": want HOST:PORT with PORT in [0, 65535]"));
    }
    std::string host = listen.substr(0, colon);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
      host = host.substr(1, host.size() - 2);
    }
    beast::error_code ec;
    tcp::resolver resolver(io_);
    auto results = resolver.resolve(host.empty() ? "0.0.0.0" : host, std::to_string(port),
                                    tcp::resolver::passive, ec);
    if (ec || results.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--listen=", listen, ": cannot resolve ", host, ": ", ec.message()));
    }
    const tcp::endpoint endpoint = results.begin()->endpoint();
    acceptor_.open(endpoint.protocol(), ec);
    if (!ec) acceptor_.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) acceptor_.bind(endpoint, ec);
    if (!ec) acceptor_.listen(net::socket_base::max_listen_connections, ec);
    if (ec) {
      return absl::UnavailableError(absl::StrCat("cannot listen on ", listen, ": ", ec.message()));
    }
    const tcp::endpoint bound = acceptor_.local_endpoint();
    const std::string address = bound.address().to_string();
    return absl::StrCat(bound.address().is_v6() ? "[" + address + "]" : address, ":", bound.port());
  }

  void DoAccept() {
    acceptor_.async_accept(net::make_strand(io_),
                           beast::bind_front_handler(&Listener::OnAccept, shared_from_this()));
  }

  void Close() {
    net::post(acceptor_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      self->acceptor_.close(ec);
    });
  }

 private:
  void OnAccept(beast::error_code ec, tcp::socket socket) {
    if (!ec) std::make_shared<HttpSession>(std::move(socket), shared_)->Run();
    if (acceptor_.is_open()) DoAccept();
  }

  net::io_context& io_;
  tcp::acceptor acceptor_;
  const Shared shared_;
};

}  // namespace

struct GatewayServer::Impl {
  Options options;
  Shared shared;
  net::io_context io;
  net::thread_pool api_pool;
  std::shared_ptr<Listener> listener;
  std::vector<std::thread> threads;
  bool stopped = false;

  Impl(Options o, int api_threads) : options(std::move(o)), api_pool(api_threads) {}
};

GatewayServer::GatewayServer(Options options, HttpApi* api, WatchHub* hub,
                             GatewayCounters* counters) {
  const int api_threads = std::max(1, options.api_threads);
  impl_ = std::make_unique<Impl>(std::move(options), api_threads);
  impl_->shared = Shared{api, hub, counters, &impl_->api_pool};
}

GatewayServer::~GatewayServer() { Stop(); }

absl::StatusOr<std::string> GatewayServer::Start() {
  impl_->listener = std::make_shared<Listener>(impl_->io, impl_->shared);
  absl::StatusOr<std::string> address = impl_->listener->Open(impl_->options.listen);
  if (!address.ok()) return address.status();
  impl_->listener->DoAccept();
  for (int i = 0; i < std::max(1, impl_->options.io_threads); ++i) {
    impl_->threads.emplace_back([this] { impl_->io.run(); });
  }
  return address;
}

void GatewayServer::Stop() {
  if (impl_->stopped) return;
  impl_->stopped = true;
  if (impl_->listener != nullptr) impl_->listener->Close();
  impl_->api_pool.join();
  impl_->io.stop();
  for (std::thread& t : impl_->threads) t.join();
  impl_->threads.clear();
  // The connections die with the io_context's queued handlers (in ~Impl),
  // unsubscribing from the hub, which is why the hub outlives the server.
}

std::string StatsJson(const GatewayCounters& counters, const WatchHub& hub) {
  return absl::StrCat(
      "{\"browsers\":", counters.browsers.load(), ",\"frames_sent\":", counters.frames_sent.load(),
      ",\"frames_skipped\":", counters.frames_skipped.load(), ",\"upstreams\":", hub.upstreams(),
      ",\"snapshots_received\":", hub.snapshots_received(), "}");
}

}  // namespace eddy::web
