#include "server/service/stream_hub.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "absl/time/clock.h"
#include "server/service/grpc_status.h"
#include "server/service/log.h"

namespace eddy::service {

WatchReactor::WatchReactor(std::shared_ptr<StreamHub> hub, const ViewerOptions& options)
    : hub_(std::move(hub)),
      options_(options),
      min_interval_(absl::Seconds(1.0 / options.max_rate_hz)) {}

void WatchReactor::Start(int max_viewers) {
  const absl::Status added = hub_->Add(this, max_viewers);
  absl::MutexLock lock(&mu_);
  if (!added.ok()) {
    FinishLocked(ToGrpcStatus(added));
    return;
  }
  LogEvent("viewer joined session %s (max %.0f Hz, stride %d)", hub_->session_id(),
           options_.max_rate_hz, options_.stride);
}

void WatchReactor::Offer(const std::shared_ptr<const Frame>& frame) {
  absl::MutexLock lock(&mu_);
  if (finished_ || close_requested_) return;
  pending_ = frame;  // latest wins; a replaced frame shows up in `skipped`
  MaybeWriteLocked();
}

void WatchReactor::MaybeWriteLocked() {
  if (writing_ || finished_ || pending_ == nullptr) return;
  if (close_requested_) {
    FinishLocked(close_status_);
    return;
  }
  const absl::Time now = absl::Now();
  const absl::Time allowed = last_write_ + min_interval_;
  if (now < allowed) {
    // Above this viewer's rate: keep the frame pending and send it when the
    // interval has passed (unless a newer frame replaces it first).
    if (!alarm_armed_) {
      alarm_armed_ = true;
      alarm_.Set(absl::ToChronoTime(allowed), [this](bool /*fired*/) {
        mu_.Lock();
        alarm_armed_ = false;
        if (done_) {  // OnDone ran while the alarm was armed: we delete
          mu_.Unlock();
          delete this;
          return;
        }
        MaybeWriteLocked();
        mu_.Unlock();
      });
    }
    return;
  }
  const EncodingKey key = EncodingKey::For(options_, pending_->total_particles);
  if (pending_->bodies.count(key) == 0) {
    // Published before this viewer joined: wait for the next frame.
    pending_ = nullptr;
    return;
  }
  const uint64_t skipped =
      last_sequence_ == 0 ? 0 : pending_->sequence - last_sequence_ - 1;
  skipped_total_ += skipped;
  last_sequence_ = pending_->sequence;
  buffer_ = ViewerMessage(*pending_, key, skipped);
  in_flight_ = std::move(pending_);
  pending_ = nullptr;
  writing_ = true;
  last_write_ = now;
  ++sent_;
  StartWrite(&buffer_);
}

void WatchReactor::OnWriteDone(bool ok) {
  absl::MutexLock lock(&mu_);
  writing_ = false;
  in_flight_ = nullptr;
  if (finished_) return;
  if (!ok) {  // the stream broke (client gone or call cancelled)
    FinishLocked(grpc::Status(grpc::StatusCode::CANCELLED, "write failed"));
    return;
  }
  if (close_requested_) {
    FinishLocked(close_status_);
    return;
  }
  MaybeWriteLocked();
}

void WatchReactor::Close(const grpc::Status& status) {
  absl::MutexLock lock(&mu_);
  if (finished_ || close_requested_) return;
  close_requested_ = true;
  close_status_ = status;
  pending_ = nullptr;
  if (!writing_) FinishLocked(status);
}

void WatchReactor::OnCancel() {
  absl::MutexLock lock(&mu_);
  if (finished_) return;
  close_requested_ = true;
  close_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by the client");
  pending_ = nullptr;
  if (!writing_) FinishLocked(close_status_);
}

void WatchReactor::FinishLocked(const grpc::Status& status) {
  if (finished_) return;
  finished_ = true;
  pending_ = nullptr;
  Finish(status);
}

void WatchReactor::OnDone() {
  hub_->Remove(this);
  bool wait_for_alarm;
  {
    absl::MutexLock lock(&mu_);
    done_ = true;
    LogEvent("viewer left session %s: %d snapshots sent, %d skipped", hub_->session_id(), sent_,
             skipped_total_);
    wait_for_alarm = alarm_armed_;
    if (wait_for_alarm) alarm_.Cancel();  // its callback deletes this
  }
  if (!wait_for_alarm) delete this;
}

absl::Status StreamHub::Add(WatchReactor* viewer, int max_viewers) {
  absl::MutexLock lock(&mu_);
  if (closed_) return close_status_;
  if (static_cast<int>(viewers_.size()) >= max_viewers) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "session ", session_id_, " already has ", viewers_.size(),
        " viewers, the limit (eddyd --max_viewers)"));
  }
  viewers_.insert(viewer);
  return absl::OkStatus();
}

void StreamHub::Remove(WatchReactor* viewer) {
  absl::MutexLock lock(&mu_);
  viewers_.erase(viewer);
}

StreamHub::Demand StreamHub::CurrentDemand(uint64_t total_particles) const {
  absl::MutexLock lock(&mu_);
  Demand d;
  d.viewers = static_cast<int>(viewers_.size());
  for (const WatchReactor* v : viewers_) {
    d.keys.insert(EncodingKey::For(v->options(), total_particles));
    d.velocities = d.velocities || v->options().velocities || v->options().speed;
    d.max_rate_hz = std::max(d.max_rate_hz, v->options().max_rate_hz);
  }
  return d;
}

void StreamHub::Publish(const std::shared_ptr<const Frame>& frame) {
  absl::MutexLock lock(&mu_);
  for (WatchReactor* v : viewers_) v->Offer(frame);
}

void StreamHub::CloseAll(const absl::Status& status) {
  absl::MutexLock lock(&mu_);
  closed_ = true;
  close_status_ = status;
  const grpc::Status g = ToGrpcStatus(status);
  for (WatchReactor* v : viewers_) v->Close(g);
}

int StreamHub::size() const {
  absl::MutexLock lock(&mu_);
  return static_cast<int>(viewers_.size());
}

}  // namespace eddy::service
