// ServiceStats: the replica-wide counters of work done, bumped where the
// work happens (the scheduler's workers, each session's publications and
// viewers, the checkpointer) and read by eddyd's metrics (metrics.h).
//
// Plain relaxed atomics, so that counting costs an uncontended add and the
// code that counts knows nothing of Prometheus. Every field only grows: a
// deleted session's work stays counted (Prometheus counters must never go
// down). What is true "now" (sessions, particles, viewers, steps behind)
// is read from the sessions at scrape time instead (SessionManager).

#ifndef EDDY_SERVER_SERVICE_SERVICE_STATS_H_
#define EDDY_SERVER_SERVICE_SERVICE_STATS_H_

#include <atomic>
#include <cstdint>

namespace eddy::service {

struct ServiceStats {
  using Counter = std::atomic<uint64_t>;
  static void Add(Counter& c, uint64_t n) { c.fetch_add(n, std::memory_order_relaxed); }
  static uint64_t Read(const Counter& c) { return c.load(std::memory_order_relaxed); }

  // Scheduler: whole steps, steps times particles, and the time workers
  // spent running steps' chunks (utilisation = its rate / workers).
  Counter steps{0};
  Counter particle_steps{0};
  Counter worker_busy_ns{0};

  // Streams: snapshots made for viewers; snapshots whose last message a
  // viewer's stream took (ok); snapshots a viewer never got because a newer
  // one replaced them (its `skipped`); messages and their bytes written.
  Counter snapshots_published{0};
  Counter snapshots_sent{0};
  Counter snapshots_skipped{0};
  Counter messages_sent{0};
  Counter bytes_sent{0};
  Counter streams_opened{0};
  Counter streams_refused{0};  // over --max_viewers / --max_total_viewers

  // Checkpointer: files written, failed writes, bytes written.
  Counter checkpoints_written{0};
  Counter checkpoint_failures{0};
  Counter checkpoint_bytes{0};
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SERVICE_STATS_H_
