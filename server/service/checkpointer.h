// Checkpointer: keeps the sessions of one replica on disk (eddyd
// --state_dir) so that a restarted eddyd continues them bit-identically.
//
// A session is checkpointed when it is created (before CreateSession
// returns, so a session once created is never lost whole), every
// `interval` while it changes (a background thread, one pass per interval,
// skipping unchanged sessions), soon after it is paused or a StepSession
// ends with the interval passed, and at shutdown (WriteAll). Each write
// copies the session's state between two steps (Session::Capture: the only
// moment stepping waits) and encodes, writes and fsyncs the copy on the
// checkpointer's thread. A failed write is logged and counted on the
// session (Session.checkpoint); the previous checkpoint stays.
//
// Thread-safe.

#ifndef EDDY_SERVER_SERVICE_CHECKPOINTER_H_
#define EDDY_SERVER_SERVICE_CHECKPOINTER_H_

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/service/service_stats.h"
#include "server/service/session.h"
#include "server/store/checkpoint.h"

namespace eddy::service {

class Checkpointer {
 public:
  // Opens (creates) the state directory and takes its lock; the error
  // names the path and why (FAILED_PRECONDITION: held by another eddyd).
  // `stats` counts the writes and failures.
  static absl::StatusOr<std::unique_ptr<Checkpointer>> Open(
      const std::string& dir, absl::Duration interval,
      std::shared_ptr<ServiceStats> stats = std::make_shared<ServiceStats>());
  ~Checkpointer();  // Stop()

  const std::string& dir() const { return dir_->path(); }
  absl::Duration interval() const { return interval_; }

  // Reads the checkpoints in the directory one by one and calls `restore`
  // with each. A file that cannot be read, or that `restore` refuses, is
  // logged with its name and reason and moved to quarantine/ — except for
  // RESOURCE_EXHAUSTED (over --max_sessions or --max_particles): such a
  // sound file stays in place for a later start. Returns how many were
  // restored.
  int RestoreEach(const std::function<absl::Status(const store::SessionCheckpoint&)>& restore);

  // Starts the periodic thread.
  void Start();

  // Tracks a session; `restored_from` is the checkpoint it was just
  // restored from (current on disk), or null for a new session.
  void Add(std::shared_ptr<Session> session, const store::SessionCheckpoint* restored_from);
  // Writes the session's checkpoint now, on the calling thread.
  void WriteNow(const std::string& id);
  // Asks the thread to write it soon (pause); RequestIfDue only if its last
  // write is older than the interval (after StepSession).
  void Request(const std::string& id);
  void RequestIfDue(const std::string& id);
  // Stops tracking the session and deletes its checkpoint; waits for a
  // write of it under way, so no checkpoint of it reappears.
  void Remove(const std::string& id);

  // Stops the thread (a write under way finishes). Idempotent.
  void Stop();
  // Writes every tracked session that changed since its last checkpoint,
  // on the calling thread (graceful shutdown, after the scheduler stopped).
  void WriteAll();

 private:
  struct Entry {
    explicit Entry(std::shared_ptr<Session> s) : session(std::move(s)) {}
    const std::shared_ptr<Session> session;
    absl::Mutex write_mu;  // one write (or removal) of this session at a time
    bool removed ABSL_GUARDED_BY(write_mu) = false;
    std::optional<uint64_t> written_version ABSL_GUARDED_BY(write_mu);
    CheckpointStatus status ABSL_GUARDED_BY(write_mu);
  };

  Checkpointer(std::unique_ptr<store::CheckpointDir> dir, absl::Duration interval,
               std::shared_ptr<ServiceStats> stats)
      : dir_(std::move(dir)), interval_(interval), stats_(std::move(stats)) {}

  std::shared_ptr<Entry> Find(const std::string& id) ABSL_LOCKS_EXCLUDED(mu_);
  // Writes the entry's session if it changed since its last checkpoint.
  void Write(Entry* entry) ABSL_LOCKS_EXCLUDED(mu_);
  void Loop();

  const std::unique_ptr<store::CheckpointDir> dir_;
  const absl::Duration interval_;
  const std::shared_ptr<ServiceStats> stats_;

  absl::Mutex mu_;
  std::map<std::string, std::shared_ptr<Entry>> entries_ ABSL_GUARDED_BY(mu_);
  std::vector<std::string> requested_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_CHECKPOINTER_H_
