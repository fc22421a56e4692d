#include "client/web/watch_hub.h"

#include <cstdio>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "client/common/snapshot_assembler.h"
#include "client/common/status_name.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace eddy::web {
namespace {

// Upstream message size: snapshots above it come as chunks.
constexpr int64_t kChunkBytes = 1 << 20;

absl::Status FromGrpc(const grpc::Status& s) {
  return absl::Status(static_cast<absl::StatusCode>(s.error_code()), s.error_message());
}

void Log(const std::string& text) {
  std::fprintf(stderr, "eddy-web: %s\n", text.c_str());
  std::fflush(stderr);
}

}  // namespace

std::string WatchOptions::Key() const {
  return absl::StrFormat("%s|%.17g|%d|%d", session, max_rate_hz, max_particles, quantized ? 1 : 0);
}

// One WatchSession call and its subscribers. Its thread runs a synchronous
// reader (as eddy-view's SessionLink does) and holds a reference to it, so
// the Upstream lives until both the thread and the hub's map let go.
class WatchHub::Upstream : public std::enable_shared_from_this<WatchHub::Upstream> {
 public:
  Upstream(WatchHub* hub, WatchOptions options) : hub_(hub), options_(std::move(options)) {}

  void Start(std::shared_ptr<grpc::Channel> channel) {
    std::thread([self = shared_from_this(), channel = std::move(channel)] {
      self->Run(channel);
      self->hub_->ThreadFinished();
    }).detach();
  }

  // False once the call is cancelled or over: a new subscriber needs a new one.
  bool AddSubscriber(int64_t id, Subscriber subscriber) {
    absl::MutexLock lock(&mu_);
    if (closing_) return false;
    subscribers_.emplace(id, std::move(subscriber));
    return true;
  }

  // Removes a subscriber; true if it was the last one (the call is then cancelled).
  bool RemoveSubscriber(int64_t id) {
    absl::MutexLock lock(&mu_);
    subscribers_.erase(id);
    if (!subscribers_.empty() || closing_) return false;
    closing_ = true;
    if (context_ != nullptr) context_->TryCancel();
    return true;
  }

  void Cancel() {
    absl::MutexLock lock(&mu_);
    closing_ = true;
    if (context_ != nullptr) context_->TryCancel();
  }

  const WatchOptions& options() const { return options_; }

 private:
  void Run(const std::shared_ptr<grpc::Channel>& channel) {
    v1::WatchSessionRequest request;
    request.set_id(options_.session);
    request.set_max_rate_hz(options_.max_rate_hz);
    if (options_.max_particles > 0) request.set_max_particles(options_.max_particles);
    request.set_encoding(options_.quantized ? v1::ENCODING_QUANTIZED16 : v1::ENCODING_FLOAT32);
    request.set_include_speed(true);
    request.set_max_message_bytes(kChunkBytes);

    std::unique_ptr<v1::Sessions::Stub> stub = v1::Sessions::NewStub(channel);
    grpc::ClientContext context;
    {
      absl::MutexLock lock(&mu_);
      if (closing_) return;
      context_ = &context;
    }
    Log(absl::StrCat("watching ", options_.Key()));
    std::unique_ptr<grpc::ClientReader<v1::Snapshot>> reader =
        stub->WatchSession(&context, request);
    client::SnapshotAssembler assembler;
    v1::Snapshot message;
    absl::Status ended;
    while (reader->Read(&message)) {
      absl::StatusOr<bool> whole = assembler.Add(std::move(message));
      if (whole.ok() && !*whole) continue;  // a chunk; more of this snapshot follow
      absl::StatusOr<SnapshotFrame> frame = whole.ok()
                                                ? MakeSnapshotFrame(assembler.snapshot())
                                                : absl::StatusOr<SnapshotFrame>(whole.status());
      if (!frame.ok()) {
        // A broken chunk sequence or a snapshot that does not decode would
        // be so for every browser: end the call with the reason.
        ended = frame.status();
        context.TryCancel();
        break;
      }
      auto shared = std::make_shared<const SharedFrame>(*std::move(frame));
      {
        absl::MutexLock lock(&hub_->mu_);
        ++hub_->snapshots_received_;
      }
      absl::MutexLock lock(&mu_);
      for (auto& [id, subscriber] : subscribers_) subscriber.on_frame(shared);
    }
    const grpc::Status finished = reader->Finish();
    if (ended.ok()) {
      ended = finished.ok() ? absl::UnavailableError("the stream ended") : FromGrpc(finished);
    }
    Log(absl::StrCat("stream ", options_.Key(),
                     " ended: ", client::StatusCodeName(static_cast<int>(ended.code())), ": ",
                     ended.message()));
    {
      absl::MutexLock lock(&mu_);
      context_ = nullptr;
      closing_ = true;
      for (auto& [id, subscriber] : subscribers_) subscriber.on_end(ended);
      subscribers_.clear();
    }
    hub_->Forget(this);
  }

  WatchHub* const hub_;
  const WatchOptions options_;
  absl::Mutex mu_;
  bool closing_ ABSL_GUARDED_BY(mu_) = false;
  grpc::ClientContext* context_ ABSL_GUARDED_BY(mu_) = nullptr;
  std::map<int64_t, Subscriber> subscribers_ ABSL_GUARDED_BY(mu_);
};

WatchHub::Subscription::Subscription(WatchHub* hub, std::shared_ptr<Upstream> upstream, int64_t id)
    : hub_(hub), upstream_(std::move(upstream)), id_(id) {}

WatchHub::Subscription::~Subscription() { hub_->Unsubscribe(upstream_, id_); }

WatchHub::WatchHub(EddydChannels* channels) : channels_(channels) {}

WatchHub::~WatchHub() {
  std::map<std::string, std::shared_ptr<Upstream>> upstreams;
  {
    absl::MutexLock lock(&mu_);
    upstreams = upstreams_;
  }
  for (auto& [key, upstream] : upstreams) upstream->Cancel();
  absl::MutexLock lock(&mu_);
  auto done = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return live_threads_ == 0; };
  mu_.AwaitWithTimeout(absl::Condition(&done), absl::Seconds(5));
}

std::unique_ptr<WatchHub::Subscription> WatchHub::Subscribe(const WatchOptions& options,
                                                            Subscriber subscriber) {
  const std::string key = options.Key();
  std::shared_ptr<Upstream> upstream;
  bool start = false;
  int64_t id = 0;
  {
    absl::MutexLock lock(&mu_);
    id = next_id_++;
    auto it = upstreams_.find(key);
    if (it != upstreams_.end() && it->second->AddSubscriber(id, subscriber)) {
      upstream = it->second;
    } else {
      // None yet, or the one there is closing: a new call replaces it in the map.
      upstream = std::make_shared<Upstream>(this, options);
      upstream->AddSubscriber(id, std::move(subscriber));
      upstreams_[key] = upstream;
      ++live_threads_;
      start = true;
    }
  }
  if (start) upstream->Start(channels_->ForSession(options.session));
  return std::make_unique<Subscription>(this, std::move(upstream), id);
}

void WatchHub::Unsubscribe(const std::shared_ptr<Upstream>& upstream, int64_t id) {
  if (!upstream->RemoveSubscriber(id)) return;
  Forget(upstream.get());
}

void WatchHub::Forget(const Upstream* upstream) {
  absl::MutexLock lock(&mu_);
  auto it = upstreams_.find(upstream->options().Key());
  if (it != upstreams_.end() && it->second.get() == upstream) upstreams_.erase(it);
}

void WatchHub::ThreadFinished() {
  absl::MutexLock lock(&mu_);
  --live_threads_;
}

int WatchHub::upstreams() const {
  absl::MutexLock lock(&mu_);
  return static_cast<int>(upstreams_.size());
}

uint64_t WatchHub::snapshots_received() const {
  absl::MutexLock lock(&mu_);
  return snapshots_received_;
}

}  // namespace eddy::web
