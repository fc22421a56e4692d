// Session: one hosted simulation, its run settings, counters and viewers.
//
// Threading. The Scheduler steps a session on its workers: TryBeginStep
// marks it busy, the workers run its chunks (StepRange on disjoint ranges),
// and EndStep finishes the step, publishes a snapshot if due and clears
// busy. Everything else (describe, update, delete) runs "between steps":
// immediately when the session is idle, otherwise queued and run by EndStep
// — so requests never see a half-done step, never race with the workers,
// and are never starved by a session that runs as fast as possible.

#ifndef EDDY_SERVER_SERVICE_SESSION_H_
#define EDDY_SERVER_SERVICE_SESSION_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "eddy/v1/sessions.pb.h"
#include "server/service/convert_sessions.h"
#include "server/service/service_stats.h"
#include "server/service/stream_hub.h"
#include "server/store/checkpoint.h"
#include "server/sim/simulation.h"

namespace eddy::service {

class Scheduler;

// A validated UpdateSession request.
struct SessionUpdate {
  std::optional<v1::RunState> run_state;
  std::optional<double> target_rate;
  std::optional<double> dt;
  std::optional<FieldParams> field;
};

// Where a session's checkpoint stands (Session.checkpoint in the proto).
struct CheckpointStatus {
  bool enabled = false;
  int64_t last_step = -1;
  double last_time = 0;
  absl::Time last_written = absl::InfinitePast();
  int64_t last_bytes = 0;
  absl::Duration last_capture;
  absl::Duration last_write;
  int64_t written = 0;
  int64_t failures = 0;
  std::string last_error;
  // The state the last checkpoint holds (Session::version()); none before
  // the first.
  std::optional<uint64_t> version;
};

// What a metrics scrape reads of a session (SessionManager::Gauges), without
// waiting for a step under way.
struct SessionGauges {
  v1::RunState run_state = v1::RUN_STATE_UNSPECIFIED;
  int64_t particles = 0;
  // RUNNING only: how many steps it is behind its target_rate's schedule.
  double steps_behind = 0;
  int viewers = 0;
  int publish_backoff = 1;
  bool durable = false;
  // Durable and changed since its last checkpoint: since when it is not
  // saved (the last checkpoint's time).
  bool unsaved = false;
  absl::Time last_checkpoint = absl::InfinitePast();
};

// The most a session behind its pace stretches its publication interval.
inline constexpr int kMaxPublishBackoff = 8;

class Session {
 public:
  // `stats` (the replica's, or the session's own) counts its steps and
  // what its viewers get.
  Session(std::string id, const SimulationConfig& config, const RunSettings& run,
          std::shared_ptr<ServiceStats> stats = std::make_shared<ServiceStats>());

  const std::string& id() const { return id_; }
  const std::shared_ptr<StreamHub>& hub() const { return hub_; }

  // Fills `out` (between steps), except `owner` (the replica's).
  void Describe(v1::Session* out);
  // Reads the gauges at once (never waits for a step).
  SessionGauges Gauges() const;

  // Continues from a checkpoint of a session with this id and config:
  // its particle state, step, time and counters. Call before the session
  // is scheduled. INVALID_ARGUMENT (changing nothing) if the state does not
  // fit the config.
  absl::Status Restore(const store::SessionCheckpoint& checkpoint);

  // Copies what a checkpoint holds, between steps (the copy is the only
  // time the checkpoint holds up stepping). Returns false, copying nothing,
  // if nothing changed since the copy that returned `unless_version`.
  // *version identifies the state copied; *held (if set) is how long the
  // copy held up stepping (not counting the wait for a step under way).
  bool Capture(std::optional<uint64_t> unless_version, store::SessionCheckpoint* out,
               uint64_t* version, absl::Duration* held = nullptr);
  void SetCheckpointStatus(const CheckpointStatus& status);
  // Identifies the current state (Capture's *version).
  uint64_t version() const;

  // Applies a validated update between steps. FAILED_PRECONDITION if a new
  // field's dimension differs; NOT_FOUND once deleted.
  absl::Status Apply(const SessionUpdate& update);

  // An outstanding StepSession: it is done when the session reaches
  // `target`. Requests queue in order; withdrawing one moves the targets of
  // those queued after it forward.
  struct StepRequest {
    int64_t steps = 0;
    int64_t target = 0;  // guarded by the session's mu_
  };
  using StepTicket = std::shared_ptr<StepRequest>;

  // Asks for `steps` more steps now, after those already requested.
  // NOT_FOUND once deleted; UNAVAILABLE while draining.
  absl::StatusOr<StepTicket> RequestSteps(int64_t steps);
  // Waits until the ticket's steps are taken. DEADLINE_EXCEEDED at
  // `deadline` or CANCELLED when `cancelled()` turns true (polled): the
  // steps not taken yet are withdrawn (the steps taken stay taken).
  // NOT_FOUND if deleted meanwhile, UNAVAILABLE on shutdown.
  absl::Status WaitForStep(const StepTicket& ticket, absl::Time deadline,
                           const std::function<bool()>& cancelled);

  // Marks the session gone: waiters wake, streams end with `status`.
  void Close(const absl::Status& status);

 private:
  friend class Scheduler;

  // --- Scheduler interface ---
  // Under the scheduler's mutex. True (and busy) if the session should step
  // now; otherwise *next_due is when it will want to (InfiniteFuture: not
  // until something changes).
  bool TryBeginStep(absl::Time now, absl::Time* next_due);
  // The simulation; valid for StepRange calls while busy.
  Simulation* sim() { return sim_.get(); }
  // After the last chunk of a step; clears busy and runs queued requests.
  void EndStep(const StepStats& stats);

  void RunBetweenSteps(const std::function<void()>& fn);
  void MaybePublish(bool force);

  const std::string id_;
  const std::shared_ptr<ServiceStats> stats_;
  const std::shared_ptr<StreamHub> hub_;
  std::unique_ptr<Simulation> sim_;

  // Owned by the stepping thread while busy_; otherwise read under mu_.
  int64_t respawned_ = 0;
  int64_t newton_failures_ = 0;
  uint64_t published_ = 0;
  int64_t last_published_step_ = -1;
  // Scratch of Simulation::DensityCv (Describe and MaybePublish: both on the
  // stepping thread or between steps).
  std::vector<uint32_t> density_counts_;
  // When the next publication is due at the fastest viewer's rate.
  absl::Time next_publish_ = absl::InfinitePast();
  // The publication interval's multiple, 1..kMaxPublishBackoff (see
  // Session.publish_backoff in sessions.proto). Atomic, and particles_ too,
  // for Gauges.
  std::atomic<int> publish_backoff_{1};
  std::atomic<int64_t> particles_{0};

  // Guarded by the Scheduler's mutex (see scheduler.h).
  int chunks_left_ = 0;
  StepStats chunk_stats_;

  mutable absl::Mutex mu_;
  bool busy_ ABSL_GUARDED_BY(mu_) = false;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  absl::Status close_status_ ABSL_GUARDED_BY(mu_);
  RunSettings run_ ABSL_GUARDED_BY(mu_);
  int64_t sync_pending_ ABSL_GUARDED_BY(mu_) = 0;
  std::list<StepTicket> step_requests_ ABSL_GUARDED_BY(mu_);  // in request order
  int64_t step_ ABSL_GUARDED_BY(mu_) = 0;
  absl::Time next_due_ ABSL_GUARDED_BY(mu_);
  absl::Time rate_window_start_ ABSL_GUARDED_BY(mu_);
  int64_t rate_window_steps_ ABSL_GUARDED_BY(mu_) = 0;
  double measured_rate_ ABSL_GUARDED_BY(mu_) = 0;
  std::vector<std::function<void()>> between_steps_ ABSL_GUARDED_BY(mu_);
  // Changes with every step and every applied update (what a checkpoint
  // needs to know to skip an unchanged session).
  uint64_t version_ ABSL_GUARDED_BY(mu_) = 0;
  CheckpointStatus checkpoint_ ABSL_GUARDED_BY(mu_);
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SESSION_H_
