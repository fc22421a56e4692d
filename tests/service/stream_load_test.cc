// Many WatchSession streams against the real eddyd (issue 12, "Streams at
// scale"): a bounded version of bench/load_bench.cc (eddy_load) that checks
// correctness only. Every stream receives, in strictly increasing sequence,
// until the client cancels it; health answers SERVING every time; the
// sessions keep stepping while they are watched.
//
// Timing (health latency, step rate against target, frame rates) is left
// to the benchmark: on a loaded 2-core machine, under a sanitizer, none of
// it has a bound that could not fail without a defect. What is asserted here
// fails only when a stream, the order of its frames or a health answer is
// wrong.

#include "tests/support/stream_load.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/wait_for.h"

namespace eddy {
namespace {

constexpr int kSessions = 4;
constexpr int kViewersPerSession = 50;
constexpr int kChannels = 8;
constexpr auto kStreamingTime = std::chrono::seconds(5);

TEST(SequenceTracker, CountsARepeatAndADecreaseAsViolations) {
  load::SequenceTracker t;
  EXPECT_TRUE(t.Observe(3));
  EXPECT_TRUE(t.Observe(4));
  EXPECT_TRUE(t.Observe(9));   // a gap is skipped frames, not a violation
  EXPECT_FALSE(t.Observe(9));  // a repeat
  EXPECT_FALSE(t.Observe(2));  // a decrease
  EXPECT_TRUE(t.Observe(10));
  EXPECT_EQ(t.violations(), 2u);
  EXPECT_EQ(t.first(), 3u);
  EXPECT_EQ(t.last(), 10u);
}

TEST(Quantile, NearestRank) {
  EXPECT_EQ(load::Quantile({}, 0.5), 0);
  EXPECT_EQ(load::Quantile({5, 1, 3, 2, 4}, 0.5), 3);
  EXPECT_EQ(load::Quantile({5, 1, 3, 2, 4}, 1.0), 5);
  EXPECT_EQ(load::Quantile({5, 1, 3, 2, 4}, 0.0), 1);
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(load::Quantile(hundred, 0.99), 99);
}

TEST(StreamLoad, TwoHundredStreamsReceiveInOrderUntilCancelledAndHealthAnswers) {
  testing::EddydProcess eddyd(EDDYD_PATH, {"--threads=2"});
  ASSERT_FALSE(eddyd.address().empty()) << eddyd.log();

  auto channels = load::MakeChannels(eddyd.address(), kChannels);
  auto stub = v1::Sessions::NewStub(channels[0]);
  std::vector<std::string> ids;
  for (int i = 0; i < kSessions; ++i) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + testing::kWaitDeadline);
    v1::CreateSessionRequest request;
    request.mutable_config()->set_particle_count(256);
    request.mutable_config()->set_target_rate(60);
    v1::Session session;
    const grpc::Status status = stub->CreateSession(&context, request, &session);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ids.push_back(session.id());
  }

  load::HealthProber health(eddyd.address(), std::chrono::milliseconds(20), testing::kWaitDeadline);
  v1::WatchSessionRequest watch;
  watch.set_max_rate_hz(30);
  load::StreamFleet fleet(channels);
  fleet.Open(ids, std::vector<int>(kSessions, kViewersPerSession), watch);
  ASSERT_EQ(fleet.size(), kSessions * kViewersPerSession);

  // Every stream delivers its first frame however slow the machine is.
  ASSERT_TRUE(fleet.WaitAllReceiving(testing::kWaitDeadline))
      << fleet.Counters().receiving << " of " << fleet.size() << " streams receiving, "
      << fleet.Counters().done << " ended\n"
      << eddyd.log();
  std::this_thread::sleep_for(kStreamingTime);
  // The streams are still open: none ended while we watched.
  EXPECT_EQ(fleet.Counters().done, 0);

  fleet.CancelAll();
  ASSERT_TRUE(fleet.WaitAllDone(testing::kWaitDeadline));
  health.Stop();

  const std::vector<load::StreamResult> results = fleet.Results();
  const load::FleetTotals totals = load::Summarize(results);
  EXPECT_EQ(totals.ok, totals.streams);
  EXPECT_EQ(totals.without_frames, 0);
  EXPECT_EQ(totals.with_order_violations, 0);
  EXPECT_EQ(totals.malformed, 0);
  EXPECT_EQ(totals.ended_by_server, 0) << totals.first_server_end;
  // The sessions stepped while they were watched: some stream of each saw
  // its step advance (the simulation does not wait for viewers). No rate is
  // asserted: that is the benchmark's.
  for (const std::string& id : ids) {
    int64_t first = -1, last = -1;
    for (const load::StreamResult& r : results) {
      if (r.session_id != id) continue;
      if (first < 0 || r.first_step < first) first = r.first_step;
      last = std::max(last, r.last_step);
    }
    EXPECT_GT(last, first) << id;
  }

  const load::HealthProber::Stats probes = health.stats();
  EXPECT_GT(probes.calls, 0);
  EXPECT_EQ(probes.failures, 0) << probes.first_failure;
}

}  // namespace
}  // namespace eddy
