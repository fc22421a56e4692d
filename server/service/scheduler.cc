#include "server/service/scheduler.h"

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "absl/time/clock.h"

namespace eddy::service {

Scheduler::Scheduler(int workers, std::shared_ptr<ServiceStats> stats)
    : workers_(std::max(1, workers)), stats_(std::move(stats)) {
  for (int i = 0; i < workers_; ++i) {
    threads_.emplace_back([this, i] {
      // Named, so /proc/PID/task/*/comm, top -H and eddy_load tell the
      // simulation's CPU from gRPC's (unnamed threads show as "eddyd").
      const std::string name = "eddy-sim-" + std::to_string(i);
      pthread_setname_np(pthread_self(), name.c_str());
      WorkerLoop();
    });
  }
}

Scheduler::~Scheduler() { Stop(); }

void Scheduler::Add(std::shared_ptr<Session> session) {
  absl::MutexLock lock(&mu_);
  sessions_.push_back(std::move(session));
  cv_.SignalAll();
}

void Scheduler::Remove(const Session* session) {
  absl::MutexLock lock(&mu_);
  sessions_.erase(std::remove_if(sessions_.begin(), sessions_.end(),
                                 [session](const auto& s) { return s.get() == session; }),
                  sessions_.end());
  if (cursor_ >= sessions_.size()) cursor_ = 0;
}

void Scheduler::Wake() {
  absl::MutexLock lock(&mu_);
  cv_.SignalAll();
}

void Scheduler::Stop() {
  {
    absl::MutexLock lock(&mu_);
    if (stopping_) return;
    stopping_ = true;
    cv_.SignalAll();
  }
  // Every step under way ends (its EndStep runs what was queued between
  // steps), so no session is left busy.
  for (std::thread& t : threads_) t.join();
}

void Scheduler::WorkerLoop() {
  absl::MutexLock lock(&mu_);
  while (true) {
    // Stopping finishes the step under way (its chunks are queued or
    // running) and starts no other: a session is never left half-stepped,
    // so the state a final checkpoint saves is a whole step's.
    if (!chunks_.empty()) {
      Chunk chunk = std::move(chunks_.front());
      chunks_.pop_front();
      StepStats stats;
      mu_.Unlock();
      // Busy time: the chunks and each step's end (its publication too).
      const auto start = std::chrono::steady_clock::now();
      chunk.session->sim()->StepRange(chunk.begin, chunk.end, &stats);
      mu_.Lock();
      Session* s = chunk.session.get();
      s->chunk_stats_ += stats;
      if (--s->chunks_left_ == 0) {
        const StepStats total = s->chunk_stats_;
        mu_.Unlock();
        s->EndStep(total);
        mu_.Lock();
        cv_.SignalAll();  // the session (or its waiters' next request) may be due again
      }
      ServiceStats::Add(stats_->worker_busy_ns,
                        std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::steady_clock::now() - start)
                            .count());
      continue;
    }
    if (stopping_) break;
    // Round-robin: the first session after the cursor that wants a step.
    const absl::Time now = absl::Now();
    absl::Time earliest = absl::InfiniteFuture();
    std::shared_ptr<Session> pick;
    const size_t n = sessions_.size();
    for (size_t i = 0; i < n; ++i) {
      const size_t index = (cursor_ + i) % n;
      absl::Time due;
      if (sessions_[index]->TryBeginStep(now, &due)) {
        pick = sessions_[index];
        cursor_ = (index + 1) % n;
        break;
      }
      earliest = std::min(earliest, due);
    }
    if (pick != nullptr) {
      const size_t particles = pick->sim()->size();
      const size_t max_chunks = 2 * static_cast<size_t>(workers_);
      const size_t chunks = std::clamp<size_t>(
          (particles + kMinChunkParticles - 1) / kMinChunkParticles, 1, max_chunks);
      pick->chunks_left_ = static_cast<int>(chunks);
      pick->chunk_stats_ = StepStats();
      for (size_t c = 0; c < chunks; ++c) {
        chunks_.push_back({pick, particles * c / chunks, particles * (c + 1) / chunks});
      }
      if (chunks > 1) cv_.SignalAll();
      continue;
    }
    if (earliest == absl::InfiniteFuture()) {
      cv_.Wait(&mu_);
    } else {
      cv_.WaitWithDeadline(&mu_, earliest);
    }
  }
}

}  // namespace eddy::service
