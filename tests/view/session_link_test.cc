// SessionLink against an in-process eddyd on loopback: frames arrive and
// decode, key actions reach the session, NOT_FOUND is its own state, and a
// server that goes away is retried with backoff.

#include "client/view/session_link.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "tests/support/test_pki.h"
#include "tests/view/test_support.h"

namespace eddy::view {
namespace {

using std::chrono::seconds;
using testing::TestServer;

SessionLink::Options LinkTo(const std::string& address, const std::string& id) {
  SessionLink::Options o;
  o.server = address;
  o.session = id;
  o.max_particles = 500;
  o.session_refresh = absl::Milliseconds(200);
  return o;
}

TEST(SessionLink, ReceivesDecodedSnapshotsWithinTheParticleCap) {
  TestServer server;
  const v1::Session s = server.CreateRunning(2000);
  SessionLink link(LinkTo(server.address(), s.id()));
  ASSERT_GE(link.WaitForFrame(2, absl::Seconds(20)), 3u);
  std::shared_ptr<const Frame> f = link.Latest();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->session_id, s.id());
  EXPECT_LE(f->count(), 500u);
  EXPECT_GT(f->count(), 0u);
  EXPECT_EQ(f->total_particles, 2000u);
  EXPECT_EQ(f->speed.size(), f->count());  // include_speed
  // 2000 tracers starting in the central eighth of the box: well above the
  // Poisson level sqrt(4096 / 2000) = 1.43 (0 if the field were lost).
  EXPECT_GT(f->density_cv, 1.43) << "Snapshot.density_cv decoded";
  EXPECT_EQ(link.Status().state, LinkState::kStreaming);
  for (size_t i = 0; i < f->positions.size(); ++i) {
    EXPECT_GE(f->positions[i], f->bounds_min[i % 3] - 1e-4);
    EXPECT_LE(f->positions[i], f->bounds_max[i % 3] + 1e-4);
  }
}

TEST(SessionLink, TogglePauseAndRateReachTheSession) {
  TestServer server;
  const v1::Session s = server.CreateRunning(500, 50);
  SessionLink link(LinkTo(server.address(), s.id()));
  link.TogglePause();
  ASSERT_TRUE(testing::Child::WaitFor(
      [&] { return server.Get(s.id()).run_state() == v1::RUN_STATE_PAUSED; },
      std::chrono::seconds(10)));
  const int64_t paused_at = server.Get(s.id()).step();
  link.StepOnce();
  ASSERT_TRUE(testing::Child::WaitFor([&] { return server.Get(s.id()).step() == paused_at + 1; },
                                      std::chrono::seconds(10)));
  link.ScaleTargetRate(1.5);
  ASSERT_TRUE(testing::Child::WaitFor(
      [&] { return std::abs(server.Get(s.id()).target_rate() - 75) < 1e-9; },
      std::chrono::seconds(10)));
  link.TogglePause();
  ASSERT_TRUE(testing::Child::WaitFor(
      [&] { return server.Get(s.id()).run_state() == v1::RUN_STATE_RUNNING; },
      std::chrono::seconds(10)));
}

// The viewer's channel carries TLS and the token: a viewer token streams and
// its pause is refused; without a token the stream is UNAUTHENTICATED.
TEST(SessionLink, StreamsOverTlsWithAViewerToken) {
  const eddy::testing::TestPki pki = eddy::testing::MakeTestPki();
  ASSERT_FALSE(pki.dir.empty());
  const std::string tokens = pki.dir + "/tokens";
  eddy::testing::WriteFile(tokens,
                           "op-0123456789abcdef-operator operator\n"
                           "view-0123456789abcdef-viewer viewer class\n");
  service::EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  options.tls = {pki.server, pki.server_key, ""};
  options.auth_tokens = tokens;
  auto server = service::EddyServer::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string address = absl::StrCat("127.0.0.1:", (*server)->port());
  client::ChannelSecurity security;
  security.tls = true;
  security.root_certs = eddy::testing::ReadFile(pki.ca);
  security.token = "op-0123456789abcdef-operator";
  auto stub = v1::Sessions::NewStub(client::MakeChannel(address, security, {}));
  v1::CreateSessionRequest create;
  create.mutable_config()->set_particle_count(200);
  v1::Session session;
  grpc::ClientContext context;
  ASSERT_TRUE(stub->CreateSession(&context, create, &session).ok());

  SessionLink::Options o = LinkTo(address, session.id());
  o.security = security;
  o.security.token = "view-0123456789abcdef-viewer";
  {
    SessionLink link(o);
    ASSERT_GE(link.WaitForFrame(1, absl::Seconds(20)), 2u);
    link.TogglePause();
    ASSERT_TRUE(testing::Child::WaitFor(
        [&] { return link.Status().notice.find("PERMISSION_DENIED") != std::string::npos; },
        std::chrono::seconds(10)))
        << link.Status().notice;
  }
  o.security.token.clear();
  SessionLink anonymous(o);
  ASSERT_TRUE(testing::Child::WaitFor(
      [&] { return anonymous.Status().error.find("UNAUTHENTICATED") != std::string::npos; },
      std::chrono::seconds(10)))
      << anonymous.Status().error;
  EXPECT_EQ(anonymous.Latest(), nullptr);
  (*server)->Shutdown(absl::Seconds(1));
}

TEST(SessionLink, UnknownSessionIsNotFound) {
  TestServer server;
  SessionLink link(LinkTo(server.address(), "s-000000000000"));
  ASSERT_TRUE(testing::Child::WaitFor([&] { return link.Status().state == LinkState::kNotFound; },
                                      std::chrono::seconds(10)));
  EXPECT_EQ(link.Latest(), nullptr);
}

TEST(SessionLink, ServerGoneIsRetriedWithBackoff) {
  TestServer server;
  const v1::Session s = server.CreateRunning(500);
  SessionLink link(LinkTo(server.address(), s.id()));
  ASSERT_GE(link.WaitForFrame(0, absl::Seconds(20)), 1u);
  const absl::Time shut = absl::Now();
  server.Shutdown();
  ASSERT_TRUE(testing::Child::WaitFor(
      [&] { return link.Status().state == LinkState::kDisconnected; }, std::chrono::seconds(10)));
  // The waits double from 0.25 s up to 5 s. Under load the first
  // disconnect may be over (its retry failed too) before we look, so the
  // check goes by the attempt seen, not by its being the first.
  auto wait_after = [](int failed_attempts) {
    return std::min(absl::Milliseconds(250) * (1 << std::min(failed_attempts - 1, 5)),
                    absl::Seconds(5));
  };
  const LinkStatus first = link.Status();
  const absl::Time seen = absl::Now();
  ASSERT_GE(first.failed_attempts, 1);
  EXPECT_EQ(first.retry_wait, wait_after(first.failed_attempts)) << first.failed_attempts;
  EXPECT_LE(first.retry_at - seen, first.retry_wait);  // set before we looked
  EXPECT_GE(first.retry_at, shut + first.retry_wait);
  ASSERT_TRUE(testing::Child::WaitFor(
      [&] { return link.Status().failed_attempts > first.failed_attempts; },
      std::chrono::seconds(10)));
  const LinkStatus second = link.Status();
  EXPECT_EQ(second.retry_wait, wait_after(second.failed_attempts)) << second.failed_attempts;
  // The next attempt starts at first.retry_at and fails after it.
  EXPECT_GE(second.retry_at - first.retry_at, second.retry_wait);
  EXPECT_EQ(second.state, LinkState::kDisconnected);
  EXPECT_NE(second.error.find("UNAVAILABLE"), std::string::npos) << second.error;
  EXPECT_NE(link.Latest(), nullptr);  // the last picture stays
  const absl::Time stop_start = absl::Now();
  link.Stop();
  EXPECT_LT(absl::Now() - stop_start, absl::Seconds(4));
}

}  // namespace
}  // namespace eddy::view
