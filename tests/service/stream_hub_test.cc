// StreamHub and WatchReactor on their own: a test service streams the
// frames each test publishes by hand, so the viewer contract of
// stream_hub.h — latest wins, at most one frame in flight and one pending,
// `skipped` counts, the viewer's rate, leaving, closing, the viewer limit —
// is pinned without sessions or the scheduler.

#include "server/service/stream_hub.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/support/proto_buffer_reader.h"
#include "gtest/gtest.h"
#include "client/common/snapshot_assembler.h"
#include "server/service/snapshot.h"
#include "tests/support/wait_for.h"

namespace eddy::service {
namespace {

using eddy::testing::WaitFor;

constexpr char kSessionId[] = "s-000000000001";

// WatchSession streams from one hub; every other method is unimplemented.
class HubService final
    : public v1::Sessions::WithRawCallbackMethod_WatchSession<v1::Sessions::Service> {
 public:
  HubService(std::shared_ptr<StreamHub> hub, int max_viewers)
      : hub_(std::move(hub)), max_viewers_(max_viewers) {}

  grpc::ServerWriteReactor<grpc::ByteBuffer>* WatchSession(
      grpc::CallbackServerContext*, const grpc::ByteBuffer* request) override {
    grpc::ByteBuffer copy(*request);
    grpc::ProtoBufferReader reader(&copy);
    v1::WatchSessionRequest parsed;
    EXPECT_TRUE(parsed.ParseFromZeroCopyStream(&reader));
    const absl::StatusOr<ViewerOptions> options = ViewerOptionsFromProto(parsed, 64 << 20);
    EXPECT_TRUE(options.ok()) << options.status();
    auto* reactor = new WatchReactor(hub_, options.value_or(ViewerOptions()));
    reactor->Start(max_viewers_);
    return reactor;
  }

 private:
  const std::shared_ptr<StreamHub> hub_;
  const int max_viewers_;
};

class HubServer {
 public:
  explicit HubServer(int max_viewers = 8)
      : hub_(std::make_shared<StreamHub>(kSessionId)), service_(hub_, max_viewers) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port_);
    builder.SetMaxSendMessageSize(64 << 20);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
  }
  ~HubServer() {
    hub_->CloseAll(absl::UnavailableError("the test is over"));
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(10));
  }

  StreamHub& hub() { return *hub_; }

  // A stub on its own channel (its own HTTP/2 connection), so one stalled
  // stream's flow control cannot hold back another viewer.
  std::unique_ptr<v1::Sessions::Stub> NewStub(int max_receive_bytes = 64 << 20) {
    grpc::ChannelArguments args;
    args.SetInt("grpc.use_local_subchannel_pool", 1);
    args.SetString("test-connection", absl::StrCat(next_connection_++));
    args.SetMaxReceiveMessageSize(max_receive_bytes);
    return v1::Sessions::NewStub(grpc::CreateCustomChannel(
        absl::StrCat("127.0.0.1:", port_), grpc::InsecureChannelCredentials(), args));
  }

 private:
  const std::shared_ptr<StreamHub> hub_;
  HubService service_;
  int port_ = 0;
  int next_connection_ = 0;
  std::unique_ptr<grpc::Server> server_;
};

// One viewer: its own connection, context and stream.
struct Viewer {
  Viewer(HubServer& server, const v1::WatchSessionRequest& request,
         int max_receive_bytes = 64 << 20)
      : stub(server.NewStub(max_receive_bytes)) {
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    stream = stub->WatchSession(&context, request);
  }
  // Reads until a snapshot of `sequence` (or later) arrives; returns every
  // snapshot read, or fewer if the stream ended first.
  std::vector<v1::Snapshot> ReadThrough(uint64_t sequence) {
    std::vector<v1::Snapshot> read;
    v1::Snapshot s;
    while ((read.empty() || read.back().sequence() < sequence) && stream->Read(&s)) {
      read.push_back(s);
    }
    return read;
  }

  std::unique_ptr<v1::Sessions::Stub> stub;
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReader<v1::Snapshot>> stream;
};

v1::WatchSessionRequest Request(double max_rate_hz) {
  v1::WatchSessionRequest r;
  r.set_id(kSessionId);
  r.set_max_rate_hz(max_rate_hz);
  return r;
}

// Publishes frame `sequence` (step 10 * sequence) of `particles` particles,
// particle i at (i, sequence, 0), encoded for the hub's current viewers as
// a session does. Returns a weak reference to the frame.
std::weak_ptr<const Frame> Publish(StreamHub& hub, uint64_t sequence, size_t particles = 1000) {
  const StreamHub::Demand demand = hub.CurrentDemand(particles);
  auto frame = std::make_shared<Frame>();
  frame->session_id = kSessionId;
  frame->sequence = sequence;
  frame->step = 10 * static_cast<int64_t>(sequence);
  frame->time = 0.1 * static_cast<double>(sequence);
  frame->total_particles = particles;
  frame->bounds_min = {-2, -2, -2};
  frame->bounds_max = {2, 2, 2};
  frame->positions.resize(3 * particles);
  for (size_t i = 0; i < particles; ++i) {
    frame->positions[3 * i] = static_cast<float>(i);
    frame->positions[3 * i + 1] = static_cast<float>(sequence);
    frame->positions[3 * i + 2] = 0.0f;
  }
  if (demand.velocities) frame->velocities.assign(3 * particles, 0.5f);
  for (const EncodingKey& key : demand.keys) EncodeBody(key, frame.get());
  frame->positions.clear();
  frame->velocities.clear();
  hub.Publish(frame);
  return frame;
}

void WaitForViewers(StreamHub& hub, int n) {
  ASSERT_TRUE(WaitFor([&] { return hub.size() == n; })) << hub.size() << " viewers, not " << n;
}

float PositionY(const v1::Snapshot& s, size_t i) {
  float y;
  std::memcpy(&y, s.positions().data() + 12 * i + 4, 4);
  return y;
}

TEST(StreamHub, AViewerThatKeepsUpReceivesEveryFrameInOrder) {
  HubServer server;
  Viewer viewer(server, Request(1000));
  WaitForViewers(server.hub(), 1);
  for (uint64_t seq = 1; seq <= 5; ++seq) {
    Publish(server.hub(), seq);
    const std::vector<v1::Snapshot> read = viewer.ReadThrough(seq);
    ASSERT_EQ(read.size(), 1u);
    const v1::Snapshot& s = read[0];
    EXPECT_EQ(s.sequence(), seq);
    EXPECT_EQ(s.skipped(), 0u);
    EXPECT_EQ(s.step(), 10 * static_cast<int64_t>(seq));
    EXPECT_EQ(s.session_id(), kSessionId);
    EXPECT_EQ(s.particle_count(), 1000u);
    EXPECT_EQ(PositionY(s, 999), static_cast<float>(seq));  // this frame's state
  }
}

TEST(StreamHub, FramesHeldBackByTheViewersRateAreReplacedByTheLatest) {
  HubServer server;
  Viewer viewer(server, Request(0.5));  // one frame per 2 s
  WaitForViewers(server.hub(), 1);
  Publish(server.hub(), 1);
  ASSERT_EQ(viewer.ReadThrough(1).size(), 1u);
  // Within the viewer's 2 s interval: each replaces the one pending before.
  for (uint64_t seq = 2; seq <= 5; ++seq) Publish(server.hub(), seq);
  // When allowed, the latest goes out (the last state always arrives), and
  // the three it replaced count as skipped.
  const std::vector<v1::Snapshot> read = viewer.ReadThrough(5);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_EQ(read[0].sequence(), 5u);
  EXPECT_EQ(read[0].skipped(), 3u);
  EXPECT_EQ(PositionY(read[0], 0), 5.0f);
}

TEST(StreamHub, AStalledViewerHoldsAtMostOneFrameInFlightAndOnePending) {
  HubServer server;
  Viewer viewer(server, Request(1000));  // reads nothing until all are published
  WaitForViewers(server.hub(), 1);
  // 1.2 MB frames: 60 of them would not fit in any transport buffer.
  constexpr uint64_t kFrames = 60;
  std::vector<std::weak_ptr<const Frame>> published;
  size_t most_alive = 0;
  for (uint64_t seq = 1; seq <= kFrames; ++seq) {
    published.push_back(Publish(server.hub(), seq, 100000));
    const size_t alive = std::count_if(published.begin(), published.end(),
                                       [](const auto& f) { return !f.expired(); });
    most_alive = std::max(most_alive, alive);
  }
  EXPECT_LE(most_alive, 2u);

  // Reading again, the viewer gets what was under way and then the latest;
  // from its first frame on, every frame is either received or counted as
  // skipped. (Frames before its first count for no one: a newer one may
  // have replaced frame 1 before its write started.)
  const std::vector<v1::Snapshot> read = viewer.ReadThrough(kFrames);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(read.back().sequence(), kFrames);
  uint64_t skipped = 0;
  for (size_t i = 0; i < read.size(); ++i) {
    if (i > 0) {
      ASSERT_GT(read[i].sequence(), read[i - 1].sequence());
      EXPECT_EQ(read[i].skipped(), read[i].sequence() - read[i - 1].sequence() - 1) << i;
    } else {
      EXPECT_EQ(read[i].skipped(), 0u);
    }
    skipped += read[i].skipped();
  }
  EXPECT_EQ(read.size() + skipped, kFrames - read.front().sequence() + 1);
  // Of the 1.2 MB frames it could have had, the stalled viewer got the one
  // in flight, what the transport buffers took and the pending one; a
  // queue would have delivered every one from its first on. (When that
  // first write starts depends on how soon the dispatcher thread runs, so
  // not a fixed share of kFrames is skipped: frames before it count for
  // no one.)
  EXPECT_LE(read.size(), 16u) << "first " << read.front().sequence() << ", " << skipped
                              << " skipped: the frames were queued";
}

TEST(StreamHub, ASnapshotOverTheViewersCapComesInChunksThatNeverInterleave) {
  HubServer server;
  v1::WatchSessionRequest request = Request(1000);
  request.set_max_message_bytes(65536);
  request.set_include_velocities(true);
  request.set_include_speed(true);
  // The client's receive limit is the cap: a larger message would fail the
  // stream with RESOURCE_EXHAUSTED.
  Viewer viewer(server, request, /*max_receive_bytes=*/65536);
  WaitForViewers(server.hub(), 1);
  // 28 bytes a particle: 10,000 particles are 280 kB, five chunks.
  constexpr size_t kParticles = 10000;
  constexpr uint64_t kFrames = 4;
  for (uint64_t seq = 1; seq <= kFrames; ++seq) Publish(server.hub(), seq, kParticles);

  client::SnapshotAssembler assembler;
  std::vector<uint64_t> whole;  // sequences of the snapshots completed
  v1::Snapshot m;
  uint64_t previous_sequence = 0;
  while ((whole.empty() || whole.back() < kFrames) && viewer.stream->Read(&m)) {
    EXPECT_LE(m.ByteSizeLong(), 65536u);
    EXPECT_GE(m.sequence(), previous_sequence);
    previous_sequence = m.sequence();
    const uint64_t sequence = m.sequence();
    const absl::StatusOr<bool> done = assembler.Add(std::move(m));
    ASSERT_TRUE(done.ok()) << done.status();
    if (!*done) continue;
    const v1::Snapshot& s = assembler.snapshot();
    whole.push_back(sequence);
    EXPECT_GE(assembler.chunks(), 5);
    ASSERT_EQ(s.particle_count(), kParticles);
    ASSERT_EQ(s.positions().size(), 12 * kParticles);
    EXPECT_EQ(s.velocities().size(), 12 * kParticles);
    EXPECT_EQ(s.speed().size(), 4 * kParticles);
    for (size_t i = 0; i < kParticles; i += 997) {
      float x;
      std::memcpy(&x, s.positions().data() + 12 * i, 4);
      EXPECT_EQ(x, static_cast<float>(i));
      EXPECT_EQ(PositionY(s, i), static_cast<float>(sequence));
    }
  }
  ASSERT_FALSE(whole.empty());
  EXPECT_EQ(whole.back(), kFrames);  // the latest arrives whole
}

TEST(StreamHub, EachViewerGetsItsOwnEncodingAndDemandIsTheirUnion) {
  HubServer server;
  v1::WatchSessionRequest coarse = Request(5);
  coarse.set_stride(4);
  coarse.set_encoding(v1::ENCODING_QUANTIZED16);
  coarse.set_include_velocities(true);
  v1::WatchSessionRequest full = Request(20);
  Viewer a(server, coarse), b(server, full);
  WaitForViewers(server.hub(), 2);
  const StreamHub::Demand demand = server.hub().CurrentDemand(1000);
  EXPECT_EQ(demand.viewers, 2);
  EXPECT_EQ(demand.keys.size(), 2u);
  EXPECT_TRUE(demand.velocities);
  EXPECT_EQ(demand.max_rate_hz, 20);

  Publish(server.hub(), 1);
  const std::vector<v1::Snapshot> ra = a.ReadThrough(1), rb = b.ReadThrough(1);
  ASSERT_EQ(ra.size(), 1u);
  ASSERT_EQ(rb.size(), 1u);
  EXPECT_EQ(ra[0].particle_count(), 250u);
  EXPECT_EQ(ra[0].encoding(), v1::ENCODING_QUANTIZED16);
  EXPECT_EQ(ra[0].velocities().size(), 2u * 3 * 250);
  EXPECT_EQ(rb[0].particle_count(), 1000u);
  EXPECT_EQ(rb[0].encoding(), v1::ENCODING_FLOAT32);
  EXPECT_TRUE(rb[0].velocities().empty());
}

TEST(StreamHub, AViewerThatLeavesIsRemovedAndTheOthersKeepReceiving) {
  HubServer server;
  auto leaving = std::make_unique<Viewer>(server, Request(1000));
  Viewer staying(server, Request(1000));
  WaitForViewers(server.hub(), 2);
  Publish(server.hub(), 1);
  ASSERT_EQ(leaving->ReadThrough(1).size(), 1u);
  leaving->context.TryCancel();
  EXPECT_EQ(leaving->stream->Finish().error_code(), grpc::StatusCode::CANCELLED);
  leaving.reset();
  WaitForViewers(server.hub(), 1);
  EXPECT_EQ(server.hub().CurrentDemand(1000).viewers, 1);
  Publish(server.hub(), 2);
  const std::vector<v1::Snapshot> read = staying.ReadThrough(2);
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(read.back().sequence(), 2u);
}

TEST(StreamHub, CloseAllEndsEveryStreamWithItsStatusAndRefusesNewViewers) {
  HubServer server;
  Viewer a(server, Request(1000)), b(server, Request(1000));
  WaitForViewers(server.hub(), 2);
  server.hub().CloseAll(absl::NotFoundError("session s-000000000001 was deleted"));
  for (Viewer* v : {&a, &b}) {
    v->ReadThrough(1);  // to the end of the stream
    const grpc::Status status = v->stream->Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_NE(status.error_message().find("was deleted"), std::string::npos)
        << status.error_message();
  }
  WaitForViewers(server.hub(), 0);
  Viewer late(server, Request(1000));
  EXPECT_TRUE(late.ReadThrough(1).empty());
  EXPECT_EQ(late.stream->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(server.hub().size(), 0);
}

TEST(StreamHub, AViewerOverTheLimitIsRefusedNamingTheFlag) {
  HubServer server(/*max_viewers=*/1);
  Viewer first(server, Request(1000));
  WaitForViewers(server.hub(), 1);
  Viewer second(server, Request(1000));
  EXPECT_TRUE(second.ReadThrough(1).empty());
  const grpc::Status refused = second.stream->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.error_message().find("--max_viewers"), std::string::npos)
      << refused.error_message();
  Publish(server.hub(), 1);  // the first is unaffected
  EXPECT_EQ(first.ReadThrough(1).size(), 1u);
}

}  // namespace
}  // namespace eddy::service
