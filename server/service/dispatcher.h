// Dispatcher: the threads that start viewers' writes after a publication.
//
// A simulation thread publishing a frame must not do gRPC work (a write of
// a large snapshot is a sendmsg of megabytes, done inline by whoever
// starts it), so StreamHub::Publish hands the hub to a dispatcher thread,
// which starts the writes of every viewer ready for the frame. One
// hand-off per publication, not per viewer.
//
// Why not a grpc::Alarm set to "now" (what the hub used before): its
// callback runs on gRPC's executor after a timer-list pass, and each
// arming initialises gRPC and a timer; BM_FanOutVsRaw measured that hop at
// ~2% of the fan-out's CPU, a plain condition-variable wake is less.
//
// Thread-safe. Tasks run in the order posted on one of the threads; they
// must not block for long (they start gRPC operations, which never wait).

#ifndef EDDY_SERVER_SERVICE_DISPATCHER_H_
#define EDDY_SERVER_SERVICE_DISPATCHER_H_

#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace eddy::service {

class Dispatcher {
 public:
  // The process's dispatcher: max(1, cores / 4) threads named
  // eddy-stream-N, started on first use and never stopped (tasks may be
  // posted until the process exits; a pending task holds what it needs).
  static Dispatcher& Default();

  explicit Dispatcher(int threads);
  // Runs the tasks already posted, then joins the threads.
  ~Dispatcher();
  Dispatcher(const Dispatcher&) = delete;
  Dispatcher& operator=(const Dispatcher&) = delete;

  void Post(std::function<void()> task) ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Loop() ABSL_LOCKS_EXCLUDED(mu_);

  absl::Mutex mu_;
  std::deque<std::function<void()>> tasks_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> threads_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_DISPATCHER_H_
