#include "client/view/session_link.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/common/channel_security.h"
#include "client/common/routing.h"
#include "client/common/snapshot_assembler.h"
#include "client/common/status_name.h"

namespace eddy::view {
namespace {

constexpr int64_t kMessageBytes = 4 << 20;

constexpr absl::Duration kControlDeadline = absl::Seconds(3);

void Log(const std::string& text) {
  std::fprintf(stderr, "eddy-view: %s\n", text.c_str());
  std::fflush(stderr);
}

std::string Describe(const grpc::Status& status) {
  return absl::StrCat(client::StatusCodeName(static_cast<int>(status.error_code())), ": ",
                      status.error_message());
}

void SetDeadline(grpc::ClientContext* context, absl::Duration d) {
  context->set_deadline(std::chrono::system_clock::now() + absl::ToChronoMilliseconds(d));
}

}  // namespace

const char* LinkStateName(LinkState state) {
  switch (state) {
    case LinkState::kConnecting:
      return "connecting";
    case LinkState::kStreaming:
      return "streaming";
    case LinkState::kDisconnected:
      return "disconnected";
    case LinkState::kNotFound:
      return "not found";
  }
  return "?";
}

SessionLink::SessionLink(Options options) : options_(std::move(options)) {
  grpc::ChannelArguments args;
  // Left at gRPC's default 4 MiB receive limit: snapshots come in chunks
  // of kMessageBytes.
  // gRPC's own reconnect backoff would otherwise grow to 120 s and hold our
  // attempts back; keep it in step with ours.
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS,
              static_cast<int>(absl::ToInt64Milliseconds(options_.initial_backoff)));
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS,
              static_cast<int>(absl::ToInt64Milliseconds(options_.initial_backoff)));
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS,
              static_cast<int>(absl::ToInt64Milliseconds(options_.max_backoff)));
  // The session's owning replica (ids "REPLICA/s-..." name it).
  channel_ = client::MakeChannel(client::SessionTarget(options_.server, options_.session),
                                 options_.security, args);
  stub_ = v1::Sessions::NewStub(channel_);
  stream_thread_ = std::thread([this] { StreamLoop(); });
  control_thread_ = std::thread([this] { ControlLoop(); });
}

SessionLink::~SessionLink() { Stop(); }

void SessionLink::Stop() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
    if (stream_context_ != nullptr) stream_context_->TryCancel();
  }
  if (stream_thread_.joinable()) stream_thread_.join();
  if (control_thread_.joinable()) control_thread_.join();
}

std::shared_ptr<const Frame> SessionLink::Latest() const {
  absl::MutexLock lock(&mu_);
  return latest_;
}

LinkStatus SessionLink::Status() const {
  absl::MutexLock lock(&mu_);
  LinkStatus s = status_;
  const absl::Time now = absl::Now();
  s.received_fps =
      static_cast<double>(std::count_if(receive_times_.begin(), receive_times_.end(),
                                        [&](absl::Time t) { return now - t <= absl::Seconds(1); }));
  return s;
}

uint64_t SessionLink::WaitForFrame(uint64_t after, absl::Duration timeout) const {
  absl::MutexLock lock(&mu_);
  auto ready = [&]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
    return status_.frames_received > after || status_.state == LinkState::kNotFound || stopping_;
  };
  mu_.AwaitWithTimeout(absl::Condition(&ready), timeout);
  return status_.frames_received;
}

void SessionLink::StreamLoop() {
  absl::Duration backoff = options_.initial_backoff;
  v1::WatchSessionRequest request;
  request.set_id(options_.session);
  request.set_max_rate_hz(options_.max_rate_hz);
  if (options_.max_particles > 0) request.set_max_particles(options_.max_particles);
  request.set_encoding(options_.quantized ? v1::ENCODING_QUANTIZED16 : v1::ENCODING_FLOAT32);
  request.set_include_speed(true);
  // Chunks of at most 4 MiB, which every gRPC client and proxy accepts by
  // default, joined again below.
  request.set_max_message_bytes(kMessageBytes);

  Log(absl::StrCat("connecting to ", options_.server, " for session ", options_.session));
  while (true) {
    grpc::ClientContext context;
    {
      absl::MutexLock lock(&mu_);
      if (stopping_) return;
      stream_context_ = &context;
      status_.state = LinkState::kConnecting;
    }
    std::unique_ptr<grpc::ClientReader<v1::Snapshot>> reader =
        stub_->WatchSession(&context, request);
    v1::Snapshot snapshot;
    client::SnapshotAssembler assembler;
    bool streaming = false;
    while (reader->Read(&snapshot)) {
      absl::StatusOr<bool> whole = assembler.Add(std::move(snapshot));
      if (!whole.ok()) {
        Log(std::string(whole.status().message()));
        continue;
      }
      if (!*whole) continue;
      absl::StatusOr<Frame> frame = DecodeSnapshot(assembler.snapshot());
      if (!frame.ok()) {
        Log(std::string(frame.status().message()));
        continue;
      }
      auto shared = std::make_shared<const Frame>(*std::move(frame));
      absl::MutexLock lock(&mu_);
      if (!streaming) {
        streaming = true;
        backoff = options_.initial_backoff;
        status_.failed_attempts = 0;
        status_.state = LinkState::kStreaming;
        status_.error.clear();
        Log(absl::StrCat("connected to ", options_.server, ": session ", options_.session, ", ",
                         shared->count(), " of ", shared->total_particles, " particles"));
      }
      latest_ = std::move(shared);
      ++status_.frames_received;
      status_.dropped += assembler.snapshot().skipped();
      const absl::Time now = absl::Now();
      receive_times_.push_back(now);
      while (!receive_times_.empty() && now - receive_times_.front() > absl::Seconds(1)) {
        receive_times_.pop_front();
      }
    }
    const grpc::Status finished = reader->Finish();

    absl::MutexLock lock(&mu_);
    stream_context_ = nullptr;
    if (stopping_) return;
    const bool not_found = finished.error_code() == grpc::StatusCode::NOT_FOUND;
    const absl::Duration wait = not_found ? options_.max_backoff : backoff;
    status_.state = not_found ? LinkState::kNotFound : LinkState::kDisconnected;
    status_.error = finished.ok() ? "stream ended" : Describe(finished);
    status_.retry_at = absl::Now() + wait;
    status_.retry_wait = wait;
    ++status_.failed_attempts;
    receive_times_.clear();
    Log(absl::StrFormat("%s (%s); reconnecting in %.2fs",
                        not_found ? "session not found" : "disconnected", status_.error,
                        absl::ToDoubleSeconds(wait)));
    backoff = std::min(backoff * 2, options_.max_backoff);
    auto stop = [this]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stopping_; };
    mu_.AwaitWithDeadline(absl::Condition(&stop), status_.retry_at);
    if (stopping_) return;
  }
}

void SessionLink::ControlLoop() {
  absl::Time next_refresh = absl::Now();
  while (true) {
    std::function<void()> command;
    {
      absl::MutexLock lock(&mu_);
      auto wake = [this]()
                      ABSL_SHARED_LOCKS_REQUIRED(mu_) { return stopping_ || !commands_.empty(); };
      mu_.AwaitWithDeadline(absl::Condition(&wake), next_refresh);
      if (stopping_) return;
      if (!commands_.empty()) {
        command = std::move(commands_.front());
        commands_.pop_front();
      }
    }
    if (command) {
      command();
    } else {
      RefreshSession();
      next_refresh = absl::Now() + options_.session_refresh;
    }
  }
}

bool SessionLink::RefreshSession() {
  v1::GetSessionRequest request;
  request.set_id(options_.session);
  v1::Session session;
  grpc::ClientContext context;
  SetDeadline(&context, kControlDeadline);
  const grpc::Status status = stub_->GetSession(&context, request, &session);
  if (!status.ok()) return false;
  absl::MutexLock lock(&mu_);
  status_.session = std::move(session);
  return true;
}

void SessionLink::Notice(const std::string& text) {
  Log(text);
  absl::MutexLock lock(&mu_);
  status_.notice = text;
  status_.notice_time = absl::Now();
}

void SessionLink::RunUpdate(const v1::UpdateSessionRequest& request, const std::string& what) {
  v1::Session session;
  grpc::ClientContext context;
  SetDeadline(&context, kControlDeadline);
  const grpc::Status status = stub_->UpdateSession(&context, request, &session);
  if (!status.ok()) {
    Notice(absl::StrCat(what, " failed: ", Describe(status)));
    return;
  }
  {
    absl::MutexLock lock(&mu_);
    status_.session = session;
  }
  Notice(what);
}

void SessionLink::TogglePause() {
  absl::MutexLock lock(&mu_);
  commands_.push_back([this] {
    if (!RefreshSession()) {
      Notice("pause/resume failed: the session is unreachable");
      return;
    }
    v1::UpdateSessionRequest request;
    request.set_id(options_.session);
    std::string what;
    {
      absl::MutexLock lock(&mu_);
      const v1::RunState current = status_.session->run_state();
      if (current == v1::RUN_STATE_PAUSED) {
        request.set_run_state(resume_state_);
        what = resume_state_ == v1::RUN_STATE_AS_FAST_AS_POSSIBLE ? "resumed (as fast as possible)"
                                                                  : "resumed";
      } else {
        resume_state_ = current;
        request.set_run_state(v1::RUN_STATE_PAUSED);
        what = "paused";
      }
    }
    RunUpdate(request, what);
  });
}

void SessionLink::StepOnce() {
  absl::MutexLock lock(&mu_);
  commands_.push_back([this] {
    v1::StepSessionRequest request;
    request.set_id(options_.session);
    request.set_steps(1);
    v1::Session session;
    grpc::ClientContext context;
    SetDeadline(&context, kControlDeadline);
    const grpc::Status status = stub_->StepSession(&context, request, &session);
    if (!status.ok()) {
      Notice(absl::StrCat("step failed: ", Describe(status)));
      return;
    }
    const int64_t step = session.step();
    {
      absl::MutexLock lock(&mu_);
      status_.session = std::move(session);
    }
    Notice(absl::StrCat("stepped to ", step));
  });
}

void SessionLink::ScaleTargetRate(double factor) {
  absl::MutexLock lock(&mu_);
  commands_.push_back([this, factor] {
    if (!RefreshSession()) {
      Notice("rate change failed: the session is unreachable");
      return;
    }
    double rate;
    {
      absl::MutexLock lock(&mu_);
      rate = status_.session->target_rate() > 0 ? status_.session->target_rate() : 60;
    }
    rate = std::clamp(rate * factor, 1e-3, 1e6);
    v1::UpdateSessionRequest request;
    request.set_id(options_.session);
    request.set_target_rate(rate);
    RunUpdate(request, absl::StrFormat("target rate %.3g steps/s", rate));
  });
}

}  // namespace eddy::view
