#include "server/service/session.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/util/status.h"

namespace eddy::service {

Session::Session(std::string id, const SimulationConfig& config, const RunSettings& run,
                 std::shared_ptr<ServiceStats> stats)
    : id_(std::move(id)),
      stats_(std::move(stats)),
      hub_(std::make_shared<StreamHub>(id_, stats_)),
      sim_(Simulation::Create(config)),
      particles_(static_cast<int64_t>(sim_->size())),
      run_(run),
      next_due_(absl::Now()),
      rate_window_start_(absl::Now()) {}

void Session::RunBetweenSteps(const std::function<void()>& fn) {
  absl::MutexLock lock(&mu_);
  if (!busy_) {
    fn();
    return;
  }
  bool done = false;
  between_steps_.push_back([&fn, &done] {
    fn();
    done = true;
  });
  mu_.Await(absl::Condition(&done));
}

void Session::Describe(v1::Session* out) {
  RunBetweenSteps([&]() ABSL_NO_THREAD_SAFETY_ANALYSIS {
    out->set_id(id_);
    ToProto(sim_->config(), run_, out->mutable_config());
    out->set_run_state(run_.run_state);
    out->set_target_rate(run_.target_rate);
    out->set_step(sim_->step());
    out->set_time(sim_->time());
    out->set_state_hash(sim_->StateHash());
    out->set_density_cv(sim_->DensityCv(&density_counts_));
    // The last full one-second window, or the window under way when none
    // has completed yet (a young session); 0 when no step came for 2 s.
    const absl::Duration open = absl::Now() - rate_window_start_;
    double rate = measured_rate_;
    if (rate == 0 && open > absl::Milliseconds(200)) {
      rate = rate_window_steps_ / absl::ToDoubleSeconds(open);
    }
    out->set_measured_rate(open > absl::Seconds(2) ? 0.0 : rate);
    out->set_snapshots_published(published_);
    out->set_publish_backoff(publish_backoff_.load(std::memory_order_relaxed));
    out->set_viewers(hub_->size());
    out->set_respawned(respawned_);
    out->set_newton_failures(newton_failures_);
    v1::CheckpointStatus* c = out->mutable_checkpoint();
    c->set_enabled(checkpoint_.enabled);
    c->set_last_step(checkpoint_.last_step);
    c->set_last_time(checkpoint_.last_time);
    c->set_last_unix_seconds(checkpoint_.last_written == absl::InfinitePast()
                                 ? 0
                                 : absl::ToUnixMicros(checkpoint_.last_written) * 1e-6);
    c->set_last_bytes(checkpoint_.last_bytes);
    c->set_last_capture_seconds(absl::ToDoubleSeconds(checkpoint_.last_capture));
    c->set_last_write_seconds(absl::ToDoubleSeconds(checkpoint_.last_write));
    c->set_written(checkpoint_.written);
    c->set_failures(checkpoint_.failures);
    c->set_last_error(checkpoint_.last_error);
  });
}

absl::Status Session::Restore(const store::SessionCheckpoint& checkpoint) {
  absl::MutexLock lock(&mu_);
  EDDY_RETURN_IF_ERROR(sim_->RestoreState(checkpoint.state));
  respawned_ = checkpoint.respawned;
  newton_failures_ = checkpoint.newton_failures;
  published_ = checkpoint.snapshots_published;
  step_ = sim_->step();
  particles_.store(static_cast<int64_t>(sim_->size()), std::memory_order_relaxed);
  return absl::OkStatus();
}

bool Session::Capture(std::optional<uint64_t> unless_version, store::SessionCheckpoint* out,
                      uint64_t* version, absl::Duration* held) {
  bool captured = false;
  RunBetweenSteps([&]() ABSL_NO_THREAD_SAFETY_ANALYSIS {
    if (unless_version.has_value() && *unless_version == version_) return;
    const absl::Time start = absl::Now();
    out->id = id_;
    v1::SessionConfig config;
    ToProto(sim_->config(), run_, &config);
    out->config = config.SerializeAsString();
    out->respawned = respawned_;
    out->newton_failures = newton_failures_;
    out->snapshots_published = published_;
    sim_->SaveState(&out->state);
    *version = version_;
    captured = true;
    if (held != nullptr) *held = absl::Now() - start;
  });
  return captured;
}

uint64_t Session::version() const {
  absl::MutexLock lock(&mu_);
  return version_;
}

void Session::SetCheckpointStatus(const CheckpointStatus& status) {
  absl::MutexLock lock(&mu_);
  checkpoint_ = status;
}

absl::Status Session::Apply(const SessionUpdate& u) {
  absl::Status result;
  RunBetweenSteps([&]() ABSL_NO_THREAD_SAFETY_ANALYSIS {
    if (closed_) {
      result = close_status_;
      return;
    }
    if (u.field.has_value() && u.field->dimension != sim_->dimension()) {
      result = absl::FailedPreconditionError(
          absl::StrCat("field.dimension = ", u.field->dimension, " differs from the session's ",
                       sim_->dimension(), "; a session keeps its dimension"));
      return;
    }
    ++version_;
    if (u.field.has_value()) sim_->SetField(*u.field);
    if (u.dt.has_value()) sim_->SetDt(*u.dt);
    if (u.target_rate.has_value()) run_.target_rate = *u.target_rate;
    if (u.run_state.has_value()) {
      if (*u.run_state == v1::RUN_STATE_RUNNING && run_.run_state != v1::RUN_STATE_RUNNING) {
        next_due_ = absl::Now();
      }
      const bool pausing =
          *u.run_state == v1::RUN_STATE_PAUSED && run_.run_state != v1::RUN_STATE_PAUSED;
      run_.run_state = *u.run_state;
      // Between steps (not busy): viewers get the state the session stops at,
      // which the rate limit may have held back.
      if (pausing && sync_pending_ == 0) MaybePublish(/*force=*/true);
    }
  });
  return result;
}

absl::StatusOr<Session::StepTicket> Session::RequestSteps(int64_t steps) {
  absl::MutexLock lock(&mu_);
  if (closed_) return close_status_;
  // Steps already requested are taken first; ours come after them.
  sync_pending_ += steps;
  auto ticket = std::make_shared<StepRequest>();
  ticket->steps = steps;
  ticket->target = step_ + sync_pending_;
  step_requests_.push_back(ticket);
  return ticket;
}

absl::Status Session::WaitForStep(const StepTicket& ticket, absl::Time deadline,
                                  const std::function<bool()>& cancelled) {
  absl::MutexLock lock(&mu_);
  auto reached = [this, &ticket]()
                     ABSL_NO_THREAD_SAFETY_ANALYSIS { return step_ >= ticket->target || closed_; };
  auto forget = [this, &ticket]() ABSL_NO_THREAD_SAFETY_ANALYSIS { step_requests_.remove(ticket); };
  while (true) {
    const absl::Time poll = std::min(deadline, absl::Now() + absl::Milliseconds(20));
    if (mu_.AwaitWithDeadline(absl::Condition(&reached), poll)) break;
    const bool expired = absl::Now() >= deadline;
    if (expired || (cancelled && cancelled())) {
      // Withdraw what is left of this request; the requests queued after it
      // now complete that many steps sooner.
      const int64_t left =
          std::max<int64_t>(0, std::min({ticket->steps, ticket->target - step_, sync_pending_}));
      sync_pending_ -= left;
      bool after = false;
      for (const StepTicket& other : step_requests_) {
        if (after) other->target -= left;
        if (other == ticket) after = true;
      }
      forget();
      if (!expired) return absl::CancelledError("cancelled by the client");
      return absl::DeadlineExceededError(
          absl::StrCat("deadline expired at step ", step_, " with ", left,
                       " of the requested steps not taken; the steps taken stay taken"));
    }
  }
  forget();
  if (step_ >= ticket->target) return absl::OkStatus();
  return close_status_;
}

void Session::Close(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    if (!closed_) {
      closed_ = true;
      close_status_ = status;
    }
  }
  hub_->CloseAll(status);
}

SessionGauges Session::Gauges() const {
  SessionGauges g;
  g.particles = particles_.load(std::memory_order_relaxed);
  g.publish_backoff = publish_backoff_.load(std::memory_order_relaxed);
  g.viewers = hub_->size();
  absl::MutexLock lock(&mu_);
  g.run_state = run_.run_state;
  if (run_.run_state == v1::RUN_STATE_RUNNING) {
    // next_due_ is when the next paced step is due; each interval past it
    // is a step behind.
    g.steps_behind = std::max(0.0, absl::ToDoubleSeconds(absl::Now() - next_due_) * run_.target_rate);
  }
  g.durable = checkpoint_.enabled;
  g.unsaved = checkpoint_.enabled && checkpoint_.version != version_;
  g.last_checkpoint = checkpoint_.last_written;
  return g;
}

bool Session::TryBeginStep(absl::Time now, absl::Time* next_due) {
  absl::MutexLock lock(&mu_);
  *next_due = absl::InfiniteFuture();
  if (busy_ || closed_) return false;
  const bool running = run_.run_state == v1::RUN_STATE_RUNNING;
  const bool runnable = sync_pending_ > 0 || run_.run_state == v1::RUN_STATE_AS_FAST_AS_POSSIBLE ||
                        (running && now >= next_due_);
  if (!runnable) {
    if (running) *next_due = next_due_;
    return false;
  }
  if (running && sync_pending_ == 0) {
    // One paced step consumed; if far behind (e.g. after a pause or an
    // overloaded machine) restart the pace instead of bursting to catch up.
    next_due_ += absl::Seconds(1.0 / run_.target_rate);
    if (next_due_ < now - absl::Milliseconds(250)) next_due_ = now;
  }
  busy_ = true;
  return true;
}

void Session::EndStep(const StepStats& stats) {
  ServiceStats::Add(stats_->steps, 1);
  ServiceStats::Add(stats_->particle_steps, sim_->size());
  sim_->FinishStep();
  particles_.store(static_cast<int64_t>(sim_->size()), std::memory_order_relaxed);
  respawned_ += stats.respawned;
  newton_failures_ += stats.newton_failures;
  bool idle_after;
  int every;
  bool behind;
  {
    absl::MutexLock lock(&mu_);
    // More than a step behind its pace: the next step was due already.
    behind = run_.run_state == v1::RUN_STATE_RUNNING &&
             absl::Now() - next_due_ > absl::Seconds(1.0 / run_.target_rate);
    // The step counter and the pending count change together, so a request
    // arriving now computes its target from a consistent pair.
    step_ = sim_->step();
    ++version_;
    if (sync_pending_ > 0) --sync_pending_;
    idle_after = run_.run_state == v1::RUN_STATE_PAUSED && sync_pending_ == 0;
    every = run_.snapshot_every;
  }
  // Streams never stall the simulation: publications cost CPU (the copy,
  // the encoding, every viewer's write), so a session that falls behind
  // its pace publishes less often and returns to its viewers' rate as it
  // keeps up again. On a 2-core machine with 1000 streams of 10k-particle
  // snapshots this kept 16 sessions at 60.2 steps/s instead of 24.9 (the
  // streams got 4.8 frames/s instead of 10; eddy_load, README).
  const int backoff = publish_backoff_.load(std::memory_order_relaxed);
  publish_backoff_.store(behind ? std::min(kMaxPublishBackoff, backoff * 2) : std::max(1, backoff / 2),
                         std::memory_order_relaxed);
  if (idle_after || sim_->step() % every == 0) MaybePublish(/*force=*/idle_after);

  absl::MutexLock lock(&mu_);
  const absl::Time now = absl::Now();
  ++rate_window_steps_;
  const absl::Duration window = now - rate_window_start_;
  if (window >= absl::Seconds(1)) {
    measured_rate_ = rate_window_steps_ / absl::ToDoubleSeconds(window);
    rate_window_start_ = now;
    rate_window_steps_ = 0;
  }
  busy_ = false;
  std::vector<std::function<void()>> queued;
  queued.swap(between_steps_);
  for (const auto& fn : queued) fn();
}

void Session::MaybePublish(bool force) {
  const StreamHub::Demand demand = hub_->CurrentDemand(sim_->size());
  if (demand.viewers == 0) return;
  const int64_t step = sim_->step();
  if (step == last_published_step_) return;
  const absl::Time now = absl::Now();
  if (!force && now < next_publish_) return;

  auto frame = std::make_shared<Frame>();
  frame->session_id = id_;
  frame->sequence = ++published_;
  ServiceStats::Add(stats_->snapshots_published, 1);
  frame->step = step;
  frame->time = sim_->time();
  frame->dimension = sim_->dimension();
  frame->total_particles = sim_->size();
  frame->density_cv = sim_->DensityCv(&density_counts_);
  const ParticleParams& p = sim_->config().particles;
  frame->bounds_min = p.domain_min;
  frame->bounds_max = p.domain_max;
  if (frame->dimension == 2) frame->bounds_min[2] = frame->bounds_max[2] = 0;
  // The one copy out of the simulation, into pooled buffers (recycled from
  // earlier publications) that float32 bodies send as they are; a
  // published frame keeps only its encodings.
  frame->positions.resize(3 * sim_->size());
  sim_->WritePositions(1, sim_->size(), frame->positions.data());
  if (demand.velocities) {
    frame->velocities.resize(3 * sim_->size());
    sim_->WriteVelocities(1, sim_->size(), frame->velocities.data());
  }
  for (const EncodingKey& key : demand.keys) EncodeBody(key, frame.get());
  frame->positions.clear();
  frame->velocities.clear();
  last_published_step_ = step;
  // The next one is due an interval after this one was due, not after it
  // happened. Steps come on their own grid (every 16.7 ms at 60 steps/s),
  // so measuring from the previous publication made a 30 Hz viewer wait a
  // third step whenever the second came a little early: ~23 Hz delivered,
  // not 30 (eddy_load). A session behind its schedule (slow steps, a pause)
  // restarts it from now instead of publishing a burst to catch up.
  const absl::Duration interval =
      absl::Seconds(publish_backoff_.load(std::memory_order_relaxed) / demand.max_rate_hz);
  next_publish_ = std::max(next_publish_ + interval, now);
  hub_->Publish(frame);
}

}  // namespace eddy::service
