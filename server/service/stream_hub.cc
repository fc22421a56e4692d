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

void WatchReactor::Start(int max_viewers, std::shared_ptr<ViewerBudget> budget) {
  const absl::Status added = hub_->Add(this, max_viewers, budget.get());
  if (added.ok()) budget_ = std::move(budget);
  if (!added.ok()) {
    {
      absl::MutexLock lock(&mu_);
      finished_ = true;
    }
    Finish(ToGrpcStatus(added));
    return;
  }
  LogEvent("viewer joined session %s (max %.0f Hz, stride %d)", hub_->session_id(),
           options_.max_rate_hz, options_.stride);
}

bool WatchReactor::Offer(const std::shared_ptr<const Frame>& frame) {
  Action action;
  {
    absl::MutexLock lock(&mu_);
    if (finished_ || close_requested_) return false;
    pending_ = frame;  // latest wins; a replaced frame shows up in `skipped`
    // Not on the publishing (simulation) thread: the hub's dispatch runs on
    // a dispatcher thread and starts the write there, so the kernel's send
    // of a large snapshot is never charged to the simulation.
    action = NextActionLocked(/*defer_write=*/true);
  }
  if (action == Action::kDispatch) return true;
  Perform(action);
  return false;
}

WatchReactor::Action WatchReactor::ClaimDispatch() {
  absl::MutexLock lock(&mu_);
  return NextActionLocked();
}

void WatchReactor::Close(const grpc::Status& status) {
  Action action;
  {
    absl::MutexLock lock(&mu_);
    if (finished_ || close_requested_) return;
    close_requested_ = true;
    close_status_ = status;
    pending_ = nullptr;
    action = NextActionLocked();
  }
  Perform(action);
}

WatchReactor::Action WatchReactor::NextActionLocked(bool defer_write) {
  if (writing_ || finished_ || done_) return Action::kNone;
  if (close_requested_) {
    finished_ = true;
    return Action::kFinish;
  }
  if (in_flight_ != nullptr) {
    // The next chunk of the snapshot under way: at once, whatever the rate
    // (the rate counts snapshots), and before any newer snapshot.
    buffer_ = ViewerMessage(*in_flight_, in_flight_key_, next_chunk_++, in_flight_skipped_);
    buffer_bytes_ = buffer_.Length();
    writing_ = true;
    return Action::kWrite;
  }
  if (pending_ == nullptr) return Action::kNone;
  const absl::Time now = absl::Now();
  const absl::Time allowed = next_write_;
  if (now < allowed) {  // above this viewer's rate
    if (alarm_armed_) return Action::kNone;
    alarm_armed_ = true;
    alarm_time_ = std::max(now, allowed);
    alarm_ = std::make_unique<grpc::Alarm>();  // never Set() an alarm twice
    return Action::kArm;
  }
  // A viewer alarm armed earlier will send it; otherwise the hub's dispatch.
  if (defer_write) return alarm_armed_ ? Action::kNone : Action::kDispatch;
  const EncodingKey key = EncodingKey::For(options_, pending_->total_particles);
  if (pending_->bodies.count(key) == 0) {
    // Published before this viewer joined: wait for the next frame.
    pending_ = nullptr;
    return Action::kNone;
  }
  const uint64_t skipped = last_sequence_ == 0 ? 0 : pending_->sequence - last_sequence_ - 1;
  skipped_total_ += skipped;
  ServiceStats::Add(hub_->stats().snapshots_skipped, skipped);
  last_sequence_ = pending_->sequence;
  buffer_ = ViewerMessage(*pending_, key, 0, skipped);
  buffer_bytes_ = buffer_.Length();
  in_flight_ = std::move(pending_);
  pending_ = nullptr;
  in_flight_key_ = key;
  in_flight_skipped_ = skipped;
  next_chunk_ = 1;
  writing_ = true;
  // The viewer's rate as a schedule, not an interval after the last write:
  // a write that starts a little late (alarm or network jitter) does not
  // push the next one back, so a 30 Hz viewer of a 30 Hz session gets
  // every snapshot. After a longer delay the schedule restarts, never
  // allowing two writes closer than half an interval.
  next_write_ = next_write_ == absl::InfinitePast()
                    ? now + min_interval_
                    : std::max(next_write_ + min_interval_, now + min_interval_ / 2);
  ++sent_;
  return Action::kWrite;
}

void WatchReactor::Perform(Action action) {
  switch (action) {
    case Action::kNone:
    case Action::kDispatch:
      return;
    case Action::kWrite:
      StartWrite(&buffer_);
      return;
    case Action::kFinish: {
      grpc::Status status;
      {
        absl::MutexLock lock(&mu_);
        status = close_status_;
      }
      Finish(status);
      return;
    }
    case Action::kArm: {
      // Until it fires no one else replaces or cancels-and-frees this alarm:
      // re-arming needs alarm_armed_ false, which only its callback sets.
      absl::Time when;
      grpc::Alarm* alarm;
      {
        absl::MutexLock lock(&mu_);
        when = alarm_time_;
        alarm = alarm_.get();
      }
      alarm->Set(absl::ToChronoTime(when), [this](bool /*fired*/) { OnAlarm(); });
      return;
    }
  }
}

void WatchReactor::OnAlarm() {
  mu_.Lock();
  alarm_armed_ = false;
  if (done_) {
    // OnDone ran while the alarm was armed; whoever finishes last deletes.
    const bool delete_now = !cancelling_alarm_;
    mu_.Unlock();
    if (delete_now) delete this;
    return;
  }
  const Action action = NextActionLocked();
  mu_.Unlock();
  Perform(action);
}

void WatchReactor::OnWriteDone(bool ok) {
  Action action;
  {
    absl::MutexLock lock(&mu_);
    writing_ = false;
    ServiceStats& stats = hub_->stats();
    if (ok) {
      ServiceStats::Add(stats.messages_sent, 1);
      ServiceStats::Add(stats.bytes_sent, buffer_bytes_);
    }
    if (in_flight_ != nullptr && next_chunk_ == in_flight_->bodies.at(in_flight_key_).size()) {
      in_flight_ = nullptr;  // its last chunk is out
      if (ok) ServiceStats::Add(stats.snapshots_sent, 1);
    }
    if (!ok && !close_requested_) {  // the stream broke (client gone, call cancelled)
      close_requested_ = true;
      close_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "the stream was cancelled");
    }
    action = NextActionLocked();
  }
  Perform(action);
}

void WatchReactor::OnCancel() {
  Action action;
  {
    absl::MutexLock lock(&mu_);
    if (!close_requested_) {
      close_requested_ = true;
      close_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "cancelled by the client");
    }
    pending_ = nullptr;
    action = NextActionLocked();
  }
  Perform(action);
}

void WatchReactor::OnDone() {
  hub_->Remove(this);
  if (budget_ != nullptr) budget_->Give();
  bool armed;
  grpc::Alarm* alarm;
  {
    absl::MutexLock lock(&mu_);
    done_ = true;
    LogEvent("viewer left session %s: %d snapshots sent, %d skipped", hub_->session_id(), sent_,
             skipped_total_);
    armed = alarm_armed_;
    cancelling_alarm_ = armed;
    alarm = alarm_.get();  // with done_ set, its callback arms no other
  }
  if (!armed) {
    delete this;
    return;
  }
  alarm->Cancel();  // its callback runs (now or soon) with fired = false
  bool alarm_finished;
  {
    absl::MutexLock lock(&mu_);
    cancelling_alarm_ = false;
    alarm_finished = !alarm_armed_;
  }
  if (alarm_finished) delete this;
}

absl::Status StreamHub::Add(WatchReactor* viewer, int max_viewers, ViewerBudget* budget) {
  absl::MutexLock lock(&mu_);
  if (closed_) return close_status_;
  if (static_cast<int>(viewers_.size()) >= max_viewers) {
    ServiceStats::Add(stats_->streams_refused, 1);
    return absl::ResourceExhaustedError(absl::StrCat("session ", session_id_, " already has ",
                                                     viewers_.size(),
                                                     " viewers, the limit (eddyd --max_viewers)"));
  }
  if (budget != nullptr && !budget->TryTake()) {
    ServiceStats::Add(stats_->streams_refused, 1);
    return absl::ResourceExhaustedError(
        absl::StrCat("this eddyd already serves ", budget->limit(),
                     " viewers over all sessions, the limit (eddyd --max_total_viewers)"));
  }
  viewers_.insert(viewer);
  ServiceStats::Add(stats_->streams_opened, 1);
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
  bool dispatch = false;
  for (WatchReactor* v : viewers_) dispatch = v->Offer(frame) || dispatch;
  if (!dispatch || dispatch_armed_) return;
  dispatch_armed_ = true;
  // The task owns a reference to the hub until it has run, and drops it
  // then, so the hub never keeps itself alive.
  Dispatcher::Default().Post([self = shared_from_this()]() mutable {
    std::shared_ptr<StreamHub> hub = std::move(self);
    hub->Dispatch();
  });
}

void StreamHub::Dispatch() {
  std::vector<std::pair<WatchReactor*, WatchReactor::Action>> claimed;
  {
    absl::MutexLock lock(&mu_);
    dispatch_armed_ = false;
    // Viewers leave under mu_ (Remove) before they are deleted, so each
    // one is alive here; what it claims keeps it alive after.
    for (WatchReactor* v : viewers_) {
      const WatchReactor::Action action = v->ClaimDispatch();
      if (action != WatchReactor::Action::kNone) claimed.emplace_back(v, action);
    }
  }
  for (const auto& [viewer, action] : claimed) viewer->Perform(action);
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
