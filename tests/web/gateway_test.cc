// The gateway against a real eddyd: WatchHub's one call per option set,
// and the WebSocket as a browser sees it (Beast's client), including a
// browser that stops reading.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "client/web/frame_format.h"
#include "client/web/watch_hub.h"
#include "gtest/gtest.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/wait_for.h"
#include "tests/web/web_test_support.h"

namespace eddy::web {
namespace {

using eddy::testing::EddydProcess;
using eddy::testing::WaitFor;
using testing::CreateSession;
using testing::Gateway;
using testing::GetSession;
using testing::WsClient;

int Viewers(const std::string& eddyd, const std::string& id) {
  std::optional<v1::Session> s = GetSession(eddyd, id);
  return s ? s->viewers() : -1;
}

// Counts what a subscriber receives; callbacks come from the hub's threads.
struct Counter {
  std::atomic<int> frames{0};
  std::atomic<int> ends{0};
  absl::Mutex mu;
  absl::Status end_status ABSL_GUARDED_BY(mu);
  WatchHub::Subscriber Subscriber() {
    return {[this](std::shared_ptr<const SharedFrame>) { ++frames; },
            [this](const absl::Status& s) {
              absl::MutexLock lock(&mu);
              end_status = s;
              ++ends;
            }};
  }
};

TEST(WebWatchHub, OneUpstreamCallPerOptionSetClosedWithTheLastSubscriber) {
  EddydProcess eddyd(EDDYD_PATH, {"--threads=1"});
  ASSERT_FALSE(eddyd.address().empty());
  const std::string id = CreateSession(eddyd.address(), 500).id();
  EddydChannels channels(eddyd.address(), client::ChannelSecurity());
  WatchHub hub(&channels);

  Counter a, b, c, d;
  const WatchOptions quantized{id, 30, 0, true};
  const WatchOptions floats{id, 30, 0, false};
  auto sa = hub.Subscribe(quantized, a.Subscriber());
  auto sb = hub.Subscribe(quantized, b.Subscriber());
  auto sc = hub.Subscribe(quantized, c.Subscriber());
  auto sd = hub.Subscribe(floats, d.Subscriber());
  EXPECT_EQ(hub.upstreams(), 2);
  ASSERT_TRUE(
      WaitFor([&] { return a.frames >= 3 && b.frames >= 3 && c.frames >= 3 && d.frames >= 3; }));
  // eddyd sees two viewers, not four.
  ASSERT_TRUE(WaitFor([&] { return Viewers(eddyd.address(), id) == 2; }));

  sa.reset();
  sb.reset();
  EXPECT_EQ(hub.upstreams(), 2);  // c still watches the quantized stream
  const int before = c.frames;
  ASSERT_TRUE(WaitFor([&] { return c.frames > before + 2; }));
  sc.reset();
  EXPECT_EQ(hub.upstreams(), 1);
  sd.reset();
  EXPECT_EQ(hub.upstreams(), 0);
  ASSERT_TRUE(WaitFor([&] { return Viewers(eddyd.address(), id) == 0; }));
  EXPECT_EQ(a.ends + b.ends + c.ends + d.ends, 0);  // leaving is not an end

  // A new subscriber after the last one left opens a new call.
  Counter e;
  auto se = hub.Subscribe(quantized, e.Subscriber());
  EXPECT_EQ(hub.upstreams(), 1);
  ASSERT_TRUE(WaitFor([&] { return e.frames >= 2; }));
}

TEST(WebWatchHub, UnknownSessionEndsEverySubscriberWithNotFound) {
  EddydProcess eddyd(EDDYD_PATH, {"--threads=1"});
  ASSERT_FALSE(eddyd.address().empty());
  EddydChannels channels(eddyd.address(), client::ChannelSecurity());
  WatchHub hub(&channels);
  Counter a, b;
  auto sa = hub.Subscribe({"s-000000000000", 30, 0, true}, a.Subscriber());
  auto sb = hub.Subscribe({"s-000000000000", 30, 0, true}, b.Subscriber());
  ASSERT_TRUE(WaitFor([&] { return a.ends == 1 && b.ends == 1; }));
  absl::Status ended;
  {
    absl::MutexLock lock(&a.mu);
    ended = a.end_status;
  }
  EXPECT_EQ(ended.code(), absl::StatusCode::kNotFound) << ended;
  EXPECT_EQ(a.frames, 0);
  EXPECT_EQ(hub.upstreams(), 0);
}

class WebGateway : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(eddyd_.address().empty());
    gateway_ = std::make_unique<Gateway>(eddyd_.address());
    ASSERT_FALSE(gateway_->address().empty());
  }
  void TearDown() override { gateway_.reset(); }

  EddydProcess eddyd_{EDDYD_PATH, {"--threads=1"}};
  std::unique_ptr<Gateway> gateway_;
};

TEST_F(WebGateway, StreamsBinaryFramesInTheDocumentedLayout) {
  const std::string id = CreateSession(eddyd_.address(), 2000).id();
  WsClient ws(gateway_->port(), "/ws?id=" + id + "&encoding=float32&max_particles=100&rate=50");
  ASSERT_TRUE(ws.ok()) << ws.error();
  uint64_t previous = 0;
  for (int i = 0; i < 5; ++i) {
    std::optional<WsClient::Message> m = ws.Read();
    ASSERT_TRUE(m.has_value()) << ws.error();
    ASSERT_TRUE(m->binary);
    absl::StatusOr<FrameHeader> h = DecodeFrameHeader(m->data);
    ASSERT_TRUE(h.ok()) << h.status();
    EXPECT_EQ(h->particle_count, 100u);
    EXPECT_EQ(h->total_particles, 2000u);
    EXPECT_EQ(h->stride, 20u);
    EXPECT_EQ(h->encoding, 1);
    EXPECT_EQ(h->positions_bytes, 1200u);
    EXPECT_TRUE(h->has_speed);
    EXPECT_EQ(m->data.size(), kFrameHeaderBytes + 1200 + 400);
    EXPECT_GT(h->sequence, previous);
    previous = h->sequence;
  }
}

// 100k float32 particles with speeds are 1.6 MB: the gateway's upstream
// asks for 1 MiB chunks and joins them, so a browser still gets one frame.
TEST_F(WebGateway, JoinsChunkedSnapshotsIntoWholeFrames) {
  const std::string id = CreateSession(eddyd_.address(), 100000, 20).id();
  WsClient ws(gateway_->port(), "/ws?id=" + id + "&encoding=float32&rate=10");
  ASSERT_TRUE(ws.ok()) << ws.error();
  for (int i = 0; i < 2; ++i) {
    std::optional<WsClient::Message> m = ws.Read();
    ASSERT_TRUE(m.has_value()) << ws.error();
    absl::StatusOr<FrameHeader> h = DecodeFrameHeader(m->data);
    ASSERT_TRUE(h.ok()) << h.status();
    EXPECT_EQ(h->particle_count, 100000u);
    EXPECT_EQ(h->positions_bytes, 1200000u);
    EXPECT_EQ(m->data.size(), kFrameHeaderBytes + 1200000 + 400000);
  }
}

TEST_F(WebGateway, BrowsersWithTheSameOptionsShareOneWatchSession) {
  const std::string id = CreateSession(eddyd_.address(), 500).id();
  std::vector<std::unique_ptr<WsClient>> browsers;
  for (int i = 0; i < 3; ++i) {
    browsers.push_back(std::make_unique<WsClient>(gateway_->port(), "/ws?id=" + id));
    ASSERT_TRUE(browsers.back()->ok()) << browsers.back()->error();
  }
  for (auto& b : browsers) ASSERT_TRUE(b->Read().has_value()) << b->error();
  EXPECT_EQ(gateway_->hub().upstreams(), 1);
  EXPECT_EQ(gateway_->counters().browsers.load(), 3);
  ASSERT_TRUE(WaitFor([&] { return Viewers(eddyd_.address(), id) == 1; }));
  browsers.clear();
  ASSERT_TRUE(WaitFor([&] { return gateway_->hub().upstreams() == 0; }));
  ASSERT_TRUE(WaitFor([&] { return Viewers(eddyd_.address(), id) == 0; }));
  ASSERT_TRUE(WaitFor([&] { return gateway_->counters().browsers.load() == 0; }));
}

TEST_F(WebGateway, UnknownSessionGetsAJsonErrorThenTheSocketCloses) {
  WsClient ws(gateway_->port(), "/ws?id=s-000000000000");
  ASSERT_TRUE(ws.ok()) << ws.error();
  std::optional<WsClient::Message> m = ws.Read();
  ASSERT_TRUE(m.has_value()) << ws.error();
  EXPECT_FALSE(m->binary);
  EXPECT_NE(m->data.find("\"code\":\"NOT_FOUND\""), std::string::npos) << m->data;
  EXPECT_NE(m->data.find("s-000000000000"), std::string::npos) << m->data;
  EXPECT_FALSE(ws.Read().has_value());  // closed
}

TEST_F(WebGateway, BadWebSocketParametersAre400BeforeTheUpgrade) {
  struct Case {
    const char* target;
    int status;
    const char* code;
  } cases[] = {
      {"/ws?id=s-1&rate=0", 400, "INVALID_ARGUMENT"},
      {"/ws?id=s-1&encoding=jpeg", 400, "INVALID_ARGUMENT"},
      {"/ws", 400, "INVALID_ARGUMENT"},
      {"/elsewhere?id=s-1", 404, "NOT_FOUND"},
  };
  for (const Case& c : cases) {
    testing::HttpResult r = testing::HttpRequest(gateway_->port(), "GET", c.target, "", true);
    EXPECT_EQ(r.status, c.status) << c.target << " " << r.error;
    EXPECT_EQ(r.content_type, "application/json");
    EXPECT_NE(r.body.find(c.code), std::string::npos) << r.body;
  }
  WsClient declined(gateway_->port(), "/ws?id=s-1&rate=0");
  EXPECT_FALSE(declined.ok());
}

// The routes over a real socket, with Beast parsing both ends.
TEST_F(WebGateway, AnswersHttpWithJsonErrorsAndKeepsServing) {
  testing::HttpResult missing = testing::HttpRequest(gateway_->port(), "GET", "/no/such/page");
  EXPECT_EQ(missing.status, 404) << missing.error;
  EXPECT_EQ(missing.body, "{\"error\":\"no such page: /no/such/page\",\"code\":\"NOT_FOUND\"}");
  testing::HttpResult bad =
      testing::HttpRequest(gateway_->port(), "POST", "/api/session/step", "id=s-1&steps=-1");
  EXPECT_EQ(bad.status, 400) << bad.body;
  testing::HttpResult unknown =
      testing::HttpRequest(gateway_->port(), "GET", "/api/session?id=s-000000000000");
  EXPECT_EQ(unknown.status, 404);
  EXPECT_NE(unknown.body.find("\"code\":\"NOT_FOUND\""), std::string::npos) << unknown.body;
  const std::string id = CreateSession(eddyd_.address(), 100).id();
  testing::HttpResult paused = testing::HttpRequest(
      gateway_->port(), "POST", "/api/session/update?id=" + id + "&run_state=paused");
  EXPECT_EQ(paused.status, 200) << paused.body;
  EXPECT_EQ(GetSession(eddyd_.address(), id)->run_state(), v1::RUN_STATE_PAUSED);
  testing::HttpResult page = testing::HttpRequest(gateway_->port(), "GET", "/sessions/" + id);
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.content_type, "text/html; charset=utf-8");
}

// Whatever arrives on the socket, the gateway answers or closes and keeps
// serving.
TEST_F(WebGateway, MalformedRequestsGet400AndTheGatewayKeepsServing) {
  const std::string garbage = testing::RawExchange(gateway_->port(), "NOT HTTP AT ALL\r\n\r\n");
  EXPECT_EQ(garbage.rfind("HTTP/1.1 400", 0), 0u) << garbage;
  EXPECT_NE(garbage.find("\"code\":\"INVALID_ARGUMENT\""), std::string::npos) << garbage;
  const std::string huge_body = testing::RawExchange(
      gateway_->port(),
      "POST /api/sessions HTTP/1.1\r\nHost: x\r\nContent-Length: 100000000\r\n\r\n" +
          std::string(70000, 'a'));
  EXPECT_EQ(huge_body.rfind("HTTP/1.1 400", 0), 0u) << huge_body.substr(0, 200);
  const std::string binary =
      testing::RawExchange(gateway_->port(), std::string("\0\xff\x01\r\n\r\n", 7));
  EXPECT_EQ(binary.rfind("HTTP/1.1 400", 0), 0u) << binary;
  const std::string bad_escape = testing::RawExchange(
      gateway_->port(), "GET /api/session?id=%G0 HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(bad_escape.rfind("HTTP/1.1 400", 0), 0u) << bad_escape;
  // A WebSocket frame sent without a handshake is just bad HTTP.
  const std::string ws_frame =
      testing::RawExchange(gateway_->port(), "\x81\x85\x37\xfa\x21\x3d\x7f\x9f\x4d\x51\x58");
  EXPECT_TRUE(ws_frame.empty() || ws_frame.rfind("HTTP/1.1 400", 0) == 0) << ws_frame;
  testing::HttpResult health = testing::HttpRequest(gateway_->port(), "GET", "/healthz");
  EXPECT_EQ(health.status, 200) << health.error;
  EXPECT_EQ(health.body, "ok\n");
}

// A browser that stops reading fills its socket and then only skips: the
// other browser on the same upstream stream gets frames as fast as it did
// alone. Compared against an in-run control, not an absolute rate.
TEST_F(WebGateway, StalledBrowserDoesNotSlowAnother) {
  const std::string id = CreateSession(eddyd_.address(), 20000, 200).id();
  // float32, 20000 particles: ~320 kB a frame, so the stalled socket's
  // buffers fill within a few dozen frames.
  const std::string target = "/ws?id=" + id + "&encoding=float32&rate=40";
  constexpr int kFrames = 40;
  auto measure = [&](WsClient& ws) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < kFrames; ++i) {
      if (!ws.Read().has_value()) return 0.0;
    }
    return kFrames /
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };

  WsClient control(gateway_->port(), target);
  ASSERT_TRUE(control.ok()) << control.error();
  ASSERT_TRUE(control.Read().has_value());
  const double alone = measure(control);
  ASSERT_GT(alone, 0) << control.error();

  WsClient stalled(gateway_->port(), target);  // never reads
  ASSERT_TRUE(stalled.ok()) << stalled.error();
  // The stalled browser's writes back up, so it starts skipping.
  ASSERT_TRUE(WaitFor([&] {
    control.Read();
    return gateway_->counters().frames_skipped.load() > 0;
  }));
  const double beside_stalled = measure(control);
  std::printf("frames/s alone %.1f, beside a stalled browser %.1f (skipped %llu)\n", alone,
              beside_stalled,
              static_cast<unsigned long long>(gateway_->counters().frames_skipped.load()));
  EXPECT_GT(beside_stalled, 0.6 * alone);
  EXPECT_EQ(gateway_->hub().upstreams(), 1);
}

}  // namespace
}  // namespace eddy::web
