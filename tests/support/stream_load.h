// Stream load: many WatchSession streams against one eddyd, opened with
// gRPC's callback client API, each checked as it receives; a health prober;
// the server process's memory and CPU from /proc. Shared by the load
// benchmark (bench/load_bench.cc, eddy_load) and its bounded test
// (tests/service/stream_load_test.cc), so both check the same things.
//
// Example:
//   auto channels = load::MakeChannels(address, 16);
//   load::StreamFleet fleet(channels);
//   fleet.Open({"s-1", "s-2"}, 50, request);
//   fleet.WaitAllReceiving(std::chrono::seconds(30));
//   ...
//   fleet.CancelAll();
//   fleet.WaitAllDone(std::chrono::seconds(30));
//   load::FleetTotals totals = load::Summarize(fleet.Results());

#ifndef EDDY_TESTS_SUPPORT_STREAM_LOAD_H_
#define EDDY_TESTS_SUPPORT_STREAM_LOAD_H_

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace eddy::load {

// `count` channels to `address`, each its own HTTP/2 connection: every
// channel has a local subchannel pool and a distinct argument, so gRPC does
// not share one connection between them (it would by default, and then all
// streams would be multiplexed over one TCP socket). Unlimited receive size.
std::vector<std::shared_ptr<grpc::Channel>> MakeChannels(const std::string& address, int count);

// Sequence order along one stream. Sequences must be strictly increasing
// (sessions.proto, Snapshot.sequence).
class SequenceTracker {
 public:
  // Records `sequence`; false (and counts a violation) unless it is greater
  // than the previous one.
  bool Observe(uint64_t sequence);
  uint64_t first() const { return first_; }
  uint64_t last() const { return last_; }
  uint64_t violations() const { return violations_; }

 private:
  bool any_ = false;
  uint64_t first_ = 0;
  uint64_t last_ = 0;
  uint64_t violations_ = 0;
};

// What one stream saw, read after it ended.
struct StreamResult {
  std::string session_id;
  uint64_t frames = 0;
  uint64_t bytes = 0;             // serialized Snapshot bytes received
  uint64_t skipped = 0;           // sum of Snapshot.skipped
  uint64_t order_violations = 0;  // sequences not strictly increasing
  uint64_t malformed = 0;         // wrong session id or positions size
  uint64_t first_sequence = 0, last_sequence = 0;
  int64_t first_step = -1, last_step = -1;
  bool cancelled_by_us = false;  // CancelAll ran before the stream ended
  grpc::StatusCode code = grpc::StatusCode::UNKNOWN;
  std::string message;
  // Ended as a load run wants: cancelled by us, with CANCELLED.
  bool EndedByUs() const { return cancelled_by_us && code == grpc::StatusCode::CANCELLED; }
};

// One WatchSession stream (a ClientReadReactor). Reactions run on gRPC's
// threads, one at a time per stream; the counters a monitor reads while it
// runs are atomics, the rest is read through result() after it is done.
class SnapshotStream final : public grpc::ClientReadReactor<v1::Snapshot> {
 public:
  SnapshotStream(v1::Sessions::Stub* stub, const v1::WatchSessionRequest& request);

  // Cancels the call (the stream then ends with CANCELLED). Safe at any
  // time, from any thread, also after it ended.
  void Cancel();
  bool done() const;
  uint64_t frames() const { return frames_.load(std::memory_order_relaxed); }
  uint64_t bytes() const { return bytes_.load(std::memory_order_relaxed); }
  uint64_t skipped() const { return skipped_.load(std::memory_order_relaxed); }
  // REQUIRES: done().
  StreamResult result() const;

  void OnReadDone(bool ok) override;
  void OnDone(const grpc::Status& status) override;

 private:
  grpc::ClientContext context_;
  const v1::WatchSessionRequest request_;
  v1::Snapshot snapshot_;  // the message being read; only reactions touch it
  // Written by reactions only (serialised by gRPC), read after OnDone.
  SequenceTracker sequences_;
  uint64_t malformed_ = 0;
  int64_t first_step_ = -1, last_step_ = -1;
  std::atomic<uint64_t> frames_{0}, bytes_{0}, skipped_{0};

  mutable absl::Mutex mu_;
  bool cancel_requested_ ABSL_GUARDED_BY(mu_) = false;
  bool done_ ABSL_GUARDED_BY(mu_) = false;
  grpc::Status status_ ABSL_GUARDED_BY(mu_);
};

// Counts of a fleet at one moment, for rates over a window.
struct FleetCounters {
  uint64_t frames = 0, bytes = 0, skipped = 0;
  int receiving = 0;  // streams with at least one frame
  int done = 0;       // streams that have ended
};

// Many streams over a few channels (round-robin). Not thread-safe: one
// thread drives it; the streams themselves run on gRPC's threads.
class StreamFleet {
 public:
  explicit StreamFleet(std::vector<std::shared_ptr<grpc::Channel>> channels);
  ~StreamFleet();  // cancels what still runs and waits (bounded) for it

  // Opens `viewers_per_session[i]` streams of `session_ids[i]`, each with
  // `request` (its id replaced). Streams alternate between channels.
  void Open(const std::vector<std::string>& session_ids,
            const std::vector<int>& viewers_per_session, const v1::WatchSessionRequest& request);

  FleetCounters Counters() const;
  // Frames received so far by each stream, in the order they were opened.
  std::vector<uint64_t> FramesPerStream() const;
  // Waits until every stream has a frame (true) or one has ended, or
  // `timeout` passed (false).
  bool WaitAllReceiving(std::chrono::milliseconds timeout) const;
  void CancelAll();
  // Waits until every stream has ended (true) or `timeout` passed.
  bool WaitAllDone(std::chrono::milliseconds timeout) const;
  // REQUIRES: WaitAllDone returned true.
  std::vector<StreamResult> Results() const;
  int size() const { return static_cast<int>(streams_.size()); }

 private:
  std::vector<std::shared_ptr<grpc::Channel>> channels_;
  std::vector<std::unique_ptr<v1::Sessions::Stub>> stubs_;
  std::vector<std::unique_ptr<SnapshotStream>> streams_;
};

// A fleet's results summed up.
struct FleetTotals {
  int streams = 0;
  int ok = 0;  // ≥ 1 frame, increasing, well formed, ended by us
  int without_frames = 0;
  int with_order_violations = 0;
  int malformed = 0;        // streams with a malformed snapshot
  int ended_by_server = 0;  // ended before CancelAll, or not with CANCELLED
  uint64_t frames = 0, bytes = 0, skipped = 0;
  uint64_t min_frames = 0, max_frames = 0;
  std::string first_server_end;  // "CODE: message" of one such stream
};
FleetTotals Summarize(const std::vector<StreamResult>& results);

// Calls grpc.health.v1.Health/Check ("" service) every `interval` on its own
// channel from its own thread, each with `deadline`, and records latency.
class HealthProber {
 public:
  HealthProber(const std::string& address, std::chrono::milliseconds interval,
               std::chrono::milliseconds deadline);
  ~HealthProber();  // stops

  void Stop();
  struct Stats {
    int calls = 0;
    int failures = 0;  // not OK or not SERVING
    std::string first_failure;
    double p50_ms = 0, p99_ms = 0, max_ms = 0;
  };
  // REQUIRES: Stop() returned.
  Stats stats() const;

 private:
  void Run(std::chrono::milliseconds interval, std::chrono::milliseconds deadline);

  std::shared_ptr<grpc::Channel> channel_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  // Written by thread_ only, read after it is joined.
  std::vector<double> latencies_ms_;
  int failures_ = 0;
  std::string first_failure_;
};

// The q-quantile (0..1) of `values` by nearest rank; 0 when empty.
double Quantile(std::vector<double> values, double q);

// A process's memory and CPU time, from /proc/PID/status and /proc/PID/stat.
struct ProcessUsage {
  bool ok = false;         // the files were read
  int64_t rss_kb = 0;      // VmRSS
  int64_t hwm_kb = 0;      // VmHWM: the peak RSS so far
  double cpu_seconds = 0;  // utime + stime
  int threads = 0;
};
ProcessUsage ReadProcessUsage(pid_t pid);
// Seconds a process's threads ran and waited for a CPU while runnable
// (/proc/PID/task/TID/schedstat), summed by thread name (.../comm): which
// threads are busy (gRPC's "default-executo", "nexting_thread", eddyd's
// "eddy-sim-N") and whether a slow one is starved of CPU (long waits) or
// blocked (neither running nor waiting).
struct ThreadTimes {
  double running = 0;
  double waiting = 0;
  int threads = 0;
};
std::map<std::string, ThreadTimes> ThreadTimesByName(pid_t pid);
// This process's user + system CPU seconds (getrusage).
double SelfCpuSeconds();

}  // namespace eddy::load

#endif  // EDDY_TESTS_SUPPORT_STREAM_LOAD_H_
