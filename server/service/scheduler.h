// Scheduler: the simulation worker pool, separate from gRPC's threads.
//
// Workers take chunk tasks first (the pieces of a step already under way),
// then pick the next session that wants a step, round-robin over sessions
// (fair in steps), and split that step into chunks of at least
// kMinChunkParticles so that a large session uses every worker. A session
// is never stepped twice at once. Chunking does not change results (see
// ParticleSystem::StepRange), so a session's state is the same whatever
// the worker count. Idle workers sleep until the earliest paced step is due
// or Wake() is called.

#ifndef EDDY_SERVER_SERVICE_SCHEDULER_H_
#define EDDY_SERVER_SERVICE_SCHEDULER_H_

#include <cstddef>
#include <deque>
#include <memory>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "server/service/service_stats.h"
#include "server/service/session.h"

namespace eddy::service {

class Scheduler {
 public:
  static constexpr size_t kMinChunkParticles = 8192;

  // Starts `workers` threads (>= 1); `stats` counts steps and busy time.
  explicit Scheduler(int workers,
                     std::shared_ptr<ServiceStats> stats = std::make_shared<ServiceStats>());
  ~Scheduler();  // Stop()

  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  int workers() const { return workers_; }

  void Add(std::shared_ptr<Session> session);
  // The session is dropped once its current step (if any) completes.
  void Remove(const Session* session);
  // A session's wishes changed (run state, requested steps): re-check now.
  void Wake();
  // Stops and joins the workers; a step under way is finished (all its
  // chunks), no new one starts. Idempotent.
  void Stop();

 private:
  struct Chunk {
    std::shared_ptr<Session> session;
    size_t begin, end;
  };

  void WorkerLoop();

  const int workers_;
  const std::shared_ptr<ServiceStats> stats_;
  absl::Mutex mu_;
  absl::CondVar cv_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::shared_ptr<Session>> sessions_ ABSL_GUARDED_BY(mu_);
  size_t cursor_ ABSL_GUARDED_BY(mu_) = 0;
  std::deque<Chunk> chunks_ ABSL_GUARDED_BY(mu_);
  std::vector<std::thread> threads_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SCHEDULER_H_
