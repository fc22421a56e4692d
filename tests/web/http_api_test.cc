// HttpApi's routes, called directly: pages, 404/405/400 with JSON bodies,
// parameter parsing, and the eddyd calls against a real eddyd.

#include "client/web/http_api.h"

#include <string>

#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "tests/support/eddyd_process.h"
#include "tests/web/web_test_support.h"

namespace eddy::web {
namespace {

using testing::CreateSession;
using testing::GetSession;

// An HttpApi whose eddyd is a closed port: every eddyd call fails fast.
struct Unreachable {
  EddydChannels channels{"127.0.0.1:1", client::ChannelSecurity()};
  HttpApi api{&channels, [] { return std::string("{}"); }};
};

TEST(WebHttpApi, ServesTheEmbeddedPages) {
  Unreachable u;
  HttpReply index = u.api.Handle("GET", "/", "");
  EXPECT_EQ(index.status, 200);
  EXPECT_TRUE(absl::StartsWith(index.content_type, "text/html"));
  EXPECT_NE(index.body.find("eddy sessions"), std::string::npos);
  HttpReply viewer = u.api.Handle("GET", "/sessions/replica-0%2Fs-0123456789ab", "");
  EXPECT_EQ(viewer.status, 200);
  EXPECT_NE(viewer.body.find("/assets/viewer.js"), std::string::npos);
  HttpReply js = u.api.Handle("GET", "/assets/viewer.js", "");
  EXPECT_EQ(js.status, 200);
  EXPECT_TRUE(absl::StartsWith(js.content_type, "text/javascript"));
  EXPECT_NE(js.body.find("webgl2"), std::string::npos);
  EXPECT_EQ(u.api.Handle("GET", "/healthz", "").body, "ok\n");
}

TEST(WebHttpApi, UnknownPathIs404WithJsonBody) {
  Unreachable u;
  for (const char* path : {"/nope", "/assets/missing.js", "/sessions/", "/api/sessionz"}) {
    HttpReply r = u.api.Handle("GET", path, "");
    EXPECT_EQ(r.status, 404) << path;
    EXPECT_EQ(r.content_type, "application/json");
    EXPECT_NE(r.body.find("\"code\":\"NOT_FOUND\""), std::string::npos) << r.body;
  }
}

TEST(WebHttpApi, WrongMethodIs405) {
  Unreachable u;
  EXPECT_EQ(u.api.Handle("POST", "/", "").status, 405);
  EXPECT_EQ(u.api.Handle("GET", "/api/session/step?id=x", "").status, 405);
  EXPECT_EQ(u.api.Handle("DELETE", "/api/sessions", "").status, 405);
}

TEST(WebHttpApi, BadParametersAre400NamingTheParameter) {
  Unreachable u;
  struct Case {
    const char* method;
    const char* target;
    const char* body;
    const char* names;
  } cases[] = {
      {"GET", "/api/session", "", "parameter id"},
      {"POST", "/api/session/step?id=s-1&steps=0", "", "parameter steps"},
      {"POST", "/api/session/step?id=s-1&steps=abc", "", "parameter steps"},
      {"POST", "/api/session/update?id=s-1&run_state=sleepy", "", "parameter run_state"},
      {"POST", "/api/session/update?id=s-1&target_rate=inf", "", "parameter target_rate"},
      {"POST", "/api/sessions", "particles=-5", "parameter particles"},
      {"POST", "/api/sessions", "dimension=4", "parameter dimension"},
      {"POST", "/api/sessions", "obstacle=%3Cb%3E", "parameter obstacle"},
      {"GET", "/api/session?id=%zz", "", "bad %-escape"},
      {"GET", "/ws?id=s-1", "", "WebSocket"},
  };
  for (const Case& c : cases) {
    HttpReply r = u.api.Handle(c.method, c.target, c.body);
    EXPECT_EQ(r.status, 400) << c.target << " " << c.body << ": " << r.body;
    EXPECT_NE(r.body.find(c.names), std::string::npos) << r.body;
    EXPECT_NE(r.body.find("\"code\":\"INVALID_ARGUMENT\""), std::string::npos) << r.body;
  }
  // The echoed value is escaped: no raw markup reaches the page.
  HttpReply markup = u.api.Handle("POST", "/api/sessions", "obstacle=%3Cb%3E%22");
  EXPECT_EQ(markup.body.find("<b>"), std::string::npos) << markup.body;
  EXPECT_NE(markup.body.find("\\u003cb>\\\\\\\""), std::string::npos) << markup.body;
}

TEST(WebHttpApi, EddydUnreachableIs502) {
  Unreachable u;
  HttpReply r = u.api.Handle("GET", "/api/sessions", "");
  EXPECT_EQ(r.status, 502) << r.body;
  EXPECT_NE(r.body.find("\"code\":\"UNAVAILABLE\""), std::string::npos) << r.body;
}

TEST(WebHttpApi, ParsesParametersAndWatchOptions) {
  absl::StatusOr<Params> p = ParseParams("a=1&b=x+y%2Fz&c&a=2");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ((*p)["a"], "2");
  EXPECT_EQ((*p)["b"], "x y/z");
  EXPECT_EQ((*p)["c"], "");
  EXPECT_FALSE(ParseParams("a=%4").ok());

  absl::StatusOr<WatchOptions> o =
      ParseWatchOptions({{"id", "r/s-1"}, {"rate", "12.5"}, {"encoding", "float32"}});
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->session, "r/s-1");
  EXPECT_EQ(o->max_rate_hz, 12.5);
  EXPECT_FALSE(o->quantized);
  EXPECT_EQ(o->max_particles, 0);
  EXPECT_FALSE(ParseWatchOptions({{"id", "s"}, {"rate", "0"}}).ok());
  EXPECT_FALSE(ParseWatchOptions({{"id", "s"}, {"rate", "1001"}}).ok());
  EXPECT_FALSE(ParseWatchOptions({{"id", "s"}, {"max_particles", "-1"}}).ok());
  EXPECT_FALSE(ParseWatchOptions({{"id", "s"}, {"encoding", "png"}}).ok());
  EXPECT_FALSE(ParseWatchOptions({{"id", std::string(257, 'x')}}).ok());
  EXPECT_FALSE(ParseWatchOptions({}).ok());
  // Options that give the same snapshots share a key, others do not.
  WatchOptions a{"s", 30, 0, true}, b{"s", 30, 0, true}, c{"s", 30, 0, false};
  EXPECT_EQ(a.Key(), b.Key());
  EXPECT_NE(a.Key(), c.Key());
}

TEST(WebHttpApi, CallsEddydAndMapsItsErrors) {
  eddy::testing::EddydProcess eddyd(EDDYD_PATH, {"--threads=1"});
  ASSERT_FALSE(eddyd.address().empty());
  EddydChannels channels(eddyd.address(), client::ChannelSecurity());
  HttpApi api(&channels, [] { return std::string("{}"); });

  HttpReply created =
      api.Handle("POST", "/api/sessions", "particles=300&dimension=2&target_rate=50&obstacle=box");
  ASSERT_EQ(created.status, 200) << created.body;
  const size_t at = created.body.find("\"id\":\"");
  ASSERT_NE(at, std::string::npos);
  const std::string id = created.body.substr(at + 6, 14);  // "s-" + 12 hex
  std::optional<v1::Session> session = GetSession(eddyd.address(), id);
  ASSERT_TRUE(session.has_value()) << id;
  EXPECT_EQ(session->config().particle_count(), 300);
  EXPECT_EQ(session->config().field().dimension(), 2);
  EXPECT_EQ(session->config().field().terms(0).curl().obstacles().shapes(0).kind(),
            v1::SHAPE_KIND_BOX);

  HttpReply listed = api.Handle("GET", "/api/sessions", "");
  EXPECT_EQ(listed.status, 200);
  EXPECT_NE(listed.body.find(id), std::string::npos);

  HttpReply paused = api.Handle("POST", "/api/session/update?id=" + id, "run_state=paused");
  ASSERT_EQ(paused.status, 200) << paused.body;
  EXPECT_EQ(GetSession(eddyd.address(), id)->run_state(), v1::RUN_STATE_PAUSED);
  const int64_t step = GetSession(eddyd.address(), id)->step();
  HttpReply stepped = api.Handle("POST", "/api/session/step?id=" + id + "&steps=3", "");
  ASSERT_EQ(stepped.status, 200) << stepped.body;
  EXPECT_EQ(GetSession(eddyd.address(), id)->step(), step + 3);
  HttpReply rate = api.Handle("POST", "/api/session/update?id=" + id + "&target_rate=25", "");
  ASSERT_EQ(rate.status, 200) << rate.body;
  EXPECT_EQ(GetSession(eddyd.address(), id)->target_rate(), 25);

  // eddyd's own validation comes back as 400 with its message.
  HttpReply zero = api.Handle("POST", "/api/session/update?id=" + id + "&target_rate=0", "");
  EXPECT_EQ(zero.status, 400) << zero.body;
  EXPECT_NE(zero.body.find("INVALID_ARGUMENT"), std::string::npos);

  HttpReply missing = api.Handle("GET", "/api/session?id=s-000000000000", "");
  EXPECT_EQ(missing.status, 404);
  EXPECT_NE(missing.body.find("\"code\":\"NOT_FOUND\""), std::string::npos) << missing.body;
  EXPECT_NE(missing.body.find("s-000000000000"), std::string::npos) << missing.body;
}

}  // namespace
}  // namespace eddy::web
