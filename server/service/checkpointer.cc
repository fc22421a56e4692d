#include "server/service/checkpointer.h"

#include <algorithm>
#include <utility>

#include "absl/time/clock.h"
#include "server/service/log.h"

namespace eddy::service {

absl::StatusOr<std::unique_ptr<Checkpointer>> Checkpointer::Open(
    const std::string& dir, absl::Duration interval, std::shared_ptr<ServiceStats> stats) {
  absl::StatusOr<std::unique_ptr<store::CheckpointDir>> opened = store::CheckpointDir::Open(dir);
  if (!opened.ok()) return opened.status();
  for (const std::string& name : (*opened)->removed_temporaries()) {
    LogEvent("state dir %s: removed %s (a write the previous eddyd did not finish)", dir, name);
  }
  return std::unique_ptr<Checkpointer>(new Checkpointer(std::move(*opened), interval, std::move(stats)));
}

Checkpointer::~Checkpointer() { Stop(); }

int Checkpointer::RestoreEach(
    const std::function<absl::Status(const store::SessionCheckpoint&)>& restore) {
  absl::StatusOr<std::vector<std::string>> names = dir_->List();
  if (!names.ok()) {
    LogEvent("state dir %s: cannot list the checkpoints: %s", dir_->path(),
             names.status().ToString());
    return 0;
  }
  int restored = 0;
  for (const std::string& name : *names) {
    absl::StatusOr<store::SessionCheckpoint> c = dir_->Read(name);
    absl::Status status = c.ok() ? restore(*c) : c.status();
    if (status.ok()) {
      ++restored;
      continue;
    }
    if (status.code() == absl::StatusCode::kResourceExhausted) {
      LogEvent("checkpoint %s/%s is not restored: %s; it stays in place", dir_->path(), name,
               status.message());
      continue;
    }
    absl::StatusOr<std::string> moved = dir_->Quarantine(name);
    LogEvent("checkpoint %s/%s cannot be restored: %s; %s", dir_->path(), name, status.message(),
             moved.ok() ? "moved to " + *moved
                        : "and cannot be quarantined: " + moved.status().ToString());
  }
  return restored;
}

void Checkpointer::Start() {
  absl::MutexLock lock(&mu_);
  if (thread_.joinable() || stopping_) return;
  thread_ = std::thread([this] { Loop(); });
}

void Checkpointer::Add(std::shared_ptr<Session> session,
                       const store::SessionCheckpoint* restored_from) {
  auto entry = std::make_shared<Entry>(session);
  {
    absl::MutexLock write(&entry->write_mu);
    entry->status.enabled = true;
    if (restored_from != nullptr) {
      // The file it was restored from is its current checkpoint.
      entry->written_version = session->version();
      entry->status.version = entry->written_version;
      entry->status.last_step = restored_from->state.step;
      entry->status.last_time = restored_from->state.time;
      entry->status.last_written = absl::Now();
      entry->status.last_bytes = std::max<int64_t>(0, dir_->FileBytes(session->id()));
    }
    session->SetCheckpointStatus(entry->status);
  }
  absl::MutexLock lock(&mu_);
  entries_[session->id()] = std::move(entry);
}

std::shared_ptr<Checkpointer::Entry> Checkpointer::Find(const std::string& id) {
  absl::MutexLock lock(&mu_);
  auto it = entries_.find(id);
  return it == entries_.end() ? nullptr : it->second;
}

void Checkpointer::WriteNow(const std::string& id) {
  if (std::shared_ptr<Entry> e = Find(id)) Write(e.get());
}

void Checkpointer::Request(const std::string& id) {
  absl::MutexLock lock(&mu_);
  if (entries_.count(id) != 0) requested_.push_back(id);
}

void Checkpointer::RequestIfDue(const std::string& id) {
  std::shared_ptr<Entry> e = Find(id);
  if (e == nullptr) return;
  // A write under way holds the lock: then one is being made anyway, and
  // the StepSession reply does not wait for it.
  if (!e->write_mu.TryLock()) return;
  const bool due = absl::Now() - e->status.last_written >= interval_;
  e->write_mu.Unlock();
  if (due) Request(id);
}

void Checkpointer::Remove(const std::string& id) {
  std::shared_ptr<Entry> e;
  {
    absl::MutexLock lock(&mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return;
    e = std::move(it->second);
    entries_.erase(it);
  }
  absl::MutexLock write(&e->write_mu);
  e->removed = true;
  if (absl::Status removed = dir_->Remove(id); !removed.ok()) {
    LogEvent("session %s: cannot delete its checkpoint: %s", id, removed.ToString());
  }
}

void Checkpointer::Write(Entry* e) {
  absl::MutexLock write(&e->write_mu);
  if (e->removed) return;
  store::SessionCheckpoint checkpoint;
  uint64_t version = 0;
  absl::Duration held;
  if (!e->session->Capture(e->written_version, &checkpoint, &version, &held)) return;
  const absl::Time captured = absl::Now();
  absl::StatusOr<int64_t> bytes = dir_->Write(checkpoint);
  const absl::Time end = absl::Now();
  CheckpointStatus& s = e->status;
  if (bytes.ok()) {
    if (!s.last_error.empty()) {
      LogEvent("session %s: checkpoints work again (step %d written)", checkpoint.id,
               checkpoint.state.step);
    }
    e->written_version = version;
    s.version = version;
    ServiceStats::Add(stats_->checkpoints_written, 1);
    ServiceStats::Add(stats_->checkpoint_bytes, static_cast<uint64_t>(*bytes));
    s.last_step = checkpoint.state.step;
    s.last_time = checkpoint.state.time;
    s.last_written = end;
    s.last_bytes = *bytes;
    s.last_capture = held;
    s.last_write = end - captured;
    ++s.written;
    s.last_error.clear();
  } else {
    ++s.failures;
    ServiceStats::Add(stats_->checkpoint_failures, 1);
    const std::string error(bytes.status().message());
    // Once per distinct error, not once per interval.
    if (error != s.last_error) {
      LogEvent("session %s: checkpoint of step %d failed (the simulation continues, the previous "
               "checkpoint stays): %s",
               checkpoint.id, checkpoint.state.step, error);
    }
    s.last_error = error;
  }
  e->session->SetCheckpointStatus(s);
}

void Checkpointer::Loop() {
  absl::Time next_pass = absl::Now() + interval_;
  absl::MutexLock lock(&mu_);
  while (!stopping_) {
    auto wake = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return stopping_ || !requested_.empty();
    };
    mu_.AwaitWithDeadline(absl::Condition(&wake), next_pass);
    if (stopping_) break;
    std::vector<std::shared_ptr<Entry>> due;
    for (const std::string& id : requested_) {
      auto it = entries_.find(id);
      if (it != entries_.end()) due.push_back(it->second);
    }
    requested_.clear();
    if (absl::Now() >= next_pass) {
      for (const auto& [id, e] : entries_) due.push_back(e);
      next_pass = absl::Now() + interval_;
    }
    mu_.Unlock();
    // Unchanged sessions (and ones requested twice) cost one version check.
    for (const auto& e : due) Write(e.get());
    mu_.Lock();
  }
}

void Checkpointer::Stop() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  if (thread_.joinable()) thread_.join();
}

void Checkpointer::WriteAll() {
  std::vector<std::shared_ptr<Entry>> all;
  {
    absl::MutexLock lock(&mu_);
    for (const auto& [id, e] : entries_) all.push_back(e);
  }
  for (const auto& e : all) {
    Write(e.get());
    absl::MutexLock write(&e->write_mu);
    if (e->status.last_error.empty()) {
      LogEvent("session %s: final checkpoint at step %d", e->session->id(), e->status.last_step);
    }
  }
}

}  // namespace eddy::service
