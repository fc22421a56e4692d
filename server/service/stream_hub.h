// StreamHub and WatchReactor: the viewers of one session.
//
// The simulation side calls StreamHub::Publish(frame) and never waits: it
// only swaps a pointer. Each viewer (a WatchReactor, gRPC's callback API)
// keeps at most one frame in flight and one pending; a newer frame replaces
// the pending one (latest wins), and the gap in sequence numbers reaches the
// viewer as `skipped`. A frame in chunks stays in flight until its last
// chunk is written, so chunks of two snapshots never interleave. A viewer that stops reading therefore holds at most
// two frames.
//
// gRPC operations (StartWrite, Finish, Alarm::Set) are claimed under the
// reactor's lock and started after it is released (gRPC never runs a
// reaction such as OnWriteDone inline from the call that started it). The
// publisher never writes: it hands the frame to every viewer and posts the
// hub to the Dispatcher (dispatcher.h), whose thread starts the writes of
// all viewers ready for it (one thread hop per publication, not one per
// viewer). A viewer's own alarm holds back frames above its rate and sends
// the latest one when allowed, so the last state always arrives.
//
// Lock order: StreamHub::mu_ before WatchReactor::mu_.

#ifndef EDDY_SERVER_SERVICE_STREAM_HUB_H_
#define EDDY_SERVER_SERVICE_STREAM_HUB_H_

#include <atomic>
#include <memory>
#include <set>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "grpcpp/alarm.h"
#include "grpcpp/support/byte_buffer.h"
#include "grpcpp/support/server_callback.h"
#include "server/service/dispatcher.h"
#include "server/service/service_stats.h"
#include "server/service/snapshot.h"

namespace eddy::service {

class StreamHub;

// The replica-wide count of open WatchSession streams, against eddyd
// --max_total_viewers. Shared by every session's hub.
class ViewerBudget {
 public:
  explicit ViewerBudget(int limit) : limit_(limit) {}
  int limit() const { return limit_; }
  int open() const { return open_.load(std::memory_order_relaxed); }
  // Takes one stream from the budget; false when all are taken.
  bool TryTake() {
    int n = open_.load(std::memory_order_relaxed);
    while (n < limit_) {
      if (open_.compare_exchange_weak(n, n + 1, std::memory_order_relaxed)) return true;
    }
    return false;
  }
  void Give() { open_.fetch_sub(1, std::memory_order_relaxed); }

 private:
  const int limit_;
  std::atomic<int> open_{0};
};

class WatchReactor final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  WatchReactor(std::shared_ptr<StreamHub> hub, const ViewerOptions& options);

  // Registers with the hub (within max_viewers for the session and, when
  // given, the replica's budget); finishes at once with the refusal if
  // that fails.
  void Start(int max_viewers, std::shared_ptr<ViewerBudget> budget = nullptr);

  // What to do once mu_ is released. kDispatch: a write that could start
  // now, left to the hub's dispatch (nothing is claimed).
  enum class Action { kNone, kWrite, kFinish, kArm, kDispatch };

  // A new frame (from the publishing thread, under the hub's lock). Never
  // blocks on the network. True when the viewer could write it now: the
  // hub's dispatch then claims the write.
  bool Offer(const std::shared_ptr<const Frame>& frame);
  // The hub's dispatch, in two halves: under the hub's lock, claims the
  // next operation (a claimed operation keeps the reactor alive: OnDone
  // cannot run before it is performed); then, with no lock held, performs
  // it — so no network send ever runs under the hub's lock, which the
  // publisher takes.
  Action ClaimDispatch() ABSL_LOCKS_EXCLUDED(mu_);
  // Starts the claimed operation. REQUIRES: mu_ not held.
  void Perform(Action action) ABSL_LOCKS_EXCLUDED(mu_);
  // Ends the stream with `status` once the write in flight (if any) is done.
  void Close(const grpc::Status& status);

  const ViewerOptions& options() const { return options_; }

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  // Decides the next operation and claims it (sets writing_, finished_ or
  // alarm_armed_ with alarm_time_). With `defer_write`, a write that could
  // start now is kDispatch instead.
  Action NextActionLocked(bool defer_write = false) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void OnAlarm() ABSL_LOCKS_EXCLUDED(mu_);

  const std::shared_ptr<StreamHub> hub_;
  std::shared_ptr<ViewerBudget> budget_;  // the one this stream took from, given back at OnDone
  const ViewerOptions options_;
  const absl::Duration min_interval_;

  absl::Mutex mu_;
  std::shared_ptr<const Frame> pending_ ABSL_GUARDED_BY(mu_);
  // The snapshot being sent, until its last chunk's write is done.
  std::shared_ptr<const Frame> in_flight_ ABSL_GUARDED_BY(mu_);
  EncodingKey in_flight_key_ ABSL_GUARDED_BY(mu_);
  uint64_t in_flight_skipped_ ABSL_GUARDED_BY(mu_) = 0;
  size_t next_chunk_ ABSL_GUARDED_BY(mu_) = 0;  // of in_flight_
  // The message being written; written only by the thread that claimed the
  // write (writing_ false -> true), read by gRPC until OnWriteDone.
  grpc::ByteBuffer buffer_;
  size_t buffer_bytes_ ABSL_GUARDED_BY(mu_) = 0;  // buffer_'s length (ServiceStats)
  bool writing_ ABSL_GUARDED_BY(mu_) = false;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;  // Finish() claimed
  bool close_requested_ ABSL_GUARDED_BY(mu_) = false;
  grpc::Status close_status_ ABSL_GUARDED_BY(mu_);
  bool done_ ABSL_GUARDED_BY(mu_) = false;  // OnDone ran
  bool alarm_armed_ ABSL_GUARDED_BY(mu_) = false;
  absl::Time alarm_time_ ABSL_GUARDED_BY(mu_);
  bool cancelling_alarm_ ABSL_GUARDED_BY(mu_) = false;  // OnDone is inside Cancel()
  // A fresh alarm for every arming: gRPC's callback alarm stores the
  // callback it is running, so Set() on it again (from the callback, or
  // from the publisher while the callback returns) would replace that
  // callback mid-call. The previous alarm is destroyed when the next is
  // made, which gRPC allows once its callback has started (its state is
  // reference-counted until the callback returns).
  std::unique_ptr<grpc::Alarm> alarm_ ABSL_GUARDED_BY(mu_);
  uint64_t last_sequence_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t skipped_total_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t sent_ ABSL_GUARDED_BY(mu_) = 0;
  // When the next snapshot may start (the viewer's max_rate_hz).
  absl::Time next_write_ ABSL_GUARDED_BY(mu_) = absl::InfinitePast();
};

// Created with std::make_shared (a pending dispatch keeps it alive).
class StreamHub : public std::enable_shared_from_this<StreamHub> {
 public:
  // `stats` (the replica's, or the hub's own) counts what its viewers get.
  explicit StreamHub(std::string session_id,
                     std::shared_ptr<ServiceStats> stats = std::make_shared<ServiceStats>())
      : session_id_(std::move(session_id)), stats_(std::move(stats)) {}

  const std::string& session_id() const { return session_id_; }
  ServiceStats& stats() const { return *stats_; }

  // RESOURCE_EXHAUSTED at max_viewers or when `budget` (if any) has none
  // left (then nothing is taken from it); the close status once closed.
  absl::Status Add(WatchReactor* viewer, int max_viewers, ViewerBudget* budget);
  void Remove(WatchReactor* viewer);

  // What current viewers need from the next frame.
  struct Demand {
    int viewers = 0;
    std::set<EncodingKey> keys;
    bool velocities = false;
    double max_rate_hz = 0;  // the fastest viewer's rate
  };
  Demand CurrentDemand(uint64_t total_particles) const;

  // Offers `frame` (bodies encoded for every key of CurrentDemand) to all;
  // the writes start on a dispatcher thread (see the file comment).
  void Publish(const std::shared_ptr<const Frame>& frame);

  // Ends every stream with `status` and refuses new viewers with it.
  void CloseAll(const absl::Status& status);

  int size() const;

 private:
  const std::string session_id_;
  const std::shared_ptr<ServiceStats> stats_;
  mutable absl::Mutex mu_;
  // On a dispatcher thread: starts the writes of every viewer ready.
  void Dispatch() ABSL_LOCKS_EXCLUDED(mu_);

  std::set<WatchReactor*> viewers_ ABSL_GUARDED_BY(mu_);
  // Set while a publication waits for its writes to be started.
  bool dispatch_armed_ ABSL_GUARDED_BY(mu_) = false;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  absl::Status close_status_ ABSL_GUARDED_BY(mu_);
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_STREAM_HUB_H_
