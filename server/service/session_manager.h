// SessionManager: the registry of one replica's sessions, over the
// Scheduler. Every method takes a request already in core form (or a
// proto it validates via convert_sessions.h) and returns absl::Status codes as
// DESIGN.md lists them. Thread-safe.

#ifndef EDDY_SERVER_SERVICE_SESSION_MANAGER_H_
#define EDDY_SERVER_SERVICE_SESSION_MANAGER_H_

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "eddy/v1/sessions.pb.h"
#include "server/service/checkpointer.h"
#include "server/service/limits.h"
#include "server/service/scheduler.h"
#include "server/service/session.h"

namespace eddy::service {

class SessionManager {
 public:
  // `owner` is this replica's advertised address, reported in every Session.
  // A non-empty `replica` (e.g. a StatefulSet pod name) prefixes every
  // session id as "<replica>/s-<12 hex>", so a client holding only the id
  // knows which replica owns the session.
  SessionManager(const ServerLimits& limits, int workers, std::string owner,
                 std::string replica = "");
  ~SessionManager();

  const ServerLimits& limits() const { return limits_; }
  // Open WatchSession streams over all sessions (--max_total_viewers).
  const std::shared_ptr<ViewerBudget>& viewer_budget() const { return viewer_budget_; }
  // Sets the owner reported by sessions created from now on (at start-up,
  // once the port is known).
  void set_owner(const std::string& owner) ABSL_LOCKS_EXCLUDED(mu_);
  int workers() const { return scheduler_.workers(); }
  // The replica's counters of work done (service_stats.h).
  const ServiceStats& stats() const { return *stats_; }
  // Every session's gauges, read without waiting for steps (metrics).
  std::vector<SessionGauges> Gauges() ABSL_LOCKS_EXCLUDED(mu_);

  // Keeps every session in `dir` (checkpointer.h), checkpointed at least
  // every `interval` while it changes: restores the sessions found there
  // (their ids, configs, run states and states; bad files are quarantined)
  // and starts checkpointing. Call once, before serving. The error names the
  // directory and why (FAILED_PRECONDITION: another eddyd holds it).
  absl::Status EnableDurability(const std::string& dir, absl::Duration interval);

  absl::StatusOr<v1::Session> Create(const v1::SessionConfig& config);
  absl::StatusOr<v1::Session> Get(const std::string& id);
  std::vector<v1::Session> List();
  absl::StatusOr<v1::Session> Update(const v1::UpdateSessionRequest& request);
  // Runs `steps` steps; see Sessions.StepSession in sessions.proto.
  absl::StatusOr<v1::Session> Step(const std::string& id, int64_t steps, absl::Time deadline,
                                   const std::function<bool()>& cancelled);
  absl::Status Delete(const std::string& id);

  // The session, or NOT_FOUND / UNAVAILABLE (draining).
  absl::StatusOr<std::shared_ptr<Session>> Find(const std::string& id);

  // Drains: new requests get UNAVAILABLE, streams end with UNAVAILABLE, the
  // workers stop (a step under way finishes), and with durability every
  // changed session is checkpointed. Idempotent.
  void Shutdown();

 private:
  std::string NewId() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The session as Get returns it (with this replica as the owner).
  v1::Session Describe(Session& s) ABSL_LOCKS_EXCLUDED(mu_);
  absl::Status Restore(const store::SessionCheckpoint& checkpoint) ABSL_LOCKS_EXCLUDED(mu_);

  const ServerLimits limits_;
  const std::shared_ptr<ViewerBudget> viewer_budget_;
  const std::string replica_;
  const std::shared_ptr<ServiceStats> stats_;
  Scheduler scheduler_;

  absl::Mutex mu_;
  std::string owner_ ABSL_GUARDED_BY(mu_);
  bool draining_ ABSL_GUARDED_BY(mu_) = false;
  std::map<std::string, std::shared_ptr<Session>> sessions_ ABSL_GUARDED_BY(mu_);
  uint64_t id_state_ ABSL_GUARDED_BY(mu_);
  // Set by EnableDurability before serving; null without a state dir.
  std::unique_ptr<Checkpointer> checkpointer_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SESSION_MANAGER_H_
