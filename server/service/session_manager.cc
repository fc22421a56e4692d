#include "server/service/session_manager.h"

#include <random>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/service/log.h"
#include "server/service/request_checks.h"
#include "server/util/rng.h"
#include "server/util/status.h"

namespace eddy::service {
namespace {

absl::Status Draining() {
  return absl::UnavailableError("eddyd is shutting down; retry on another replica");
}

absl::Status UnknownSession(const std::string& id) {
  return absl::NotFoundError(absl::StrCat("no session with id ", QuoteClientString(id)));
}

}  // namespace

SessionManager::SessionManager(const ServerLimits& limits, int workers, std::string owner,
                               std::string replica)
    : limits_(limits),
      viewer_budget_(std::make_shared<ViewerBudget>(limits.max_total_viewers)),
      replica_(std::move(replica)),
      stats_(std::make_shared<ServiceStats>()),
      scheduler_(workers, stats_),
      owner_(std::move(owner)) {
  std::random_device rd;
  id_state_ = (static_cast<uint64_t>(rd()) << 32) ^ rd();
}

SessionManager::~SessionManager() { Shutdown(); }

void SessionManager::set_owner(const std::string& owner) {
  absl::MutexLock lock(&mu_);
  owner_ = owner;
}

std::string SessionManager::NewId() {
  while (true) {
    SplitMix64 rng(id_state_++);
    std::string id = absl::StrFormat("%s%ss-%012x", replica_, replica_.empty() ? "" : "/",
                                     rng.Next() & 0xFFFFFFFFFFFFull);
    if (sessions_.count(id) == 0) return id;
  }
}

std::vector<SessionGauges> SessionManager::Gauges() {
  std::vector<std::shared_ptr<Session>> sessions;
  {
    absl::MutexLock lock(&mu_);
    sessions.reserve(sessions_.size());
    for (const auto& [id, s] : sessions_) {
      if (s != nullptr) sessions.push_back(s);  // null: a Create under way
    }
  }
  std::vector<SessionGauges> gauges;
  gauges.reserve(sessions.size());
  for (const auto& s : sessions) gauges.push_back(s->Gauges());
  return gauges;
}

v1::Session SessionManager::Describe(Session& s) {
  v1::Session out;
  s.Describe(&out);
  absl::MutexLock lock(&mu_);
  out.set_owner(owner_);
  return out;
}

absl::Status SessionManager::EnableDurability(const std::string& dir, absl::Duration interval) {
  EDDY_ASSIGN_OR_RETURN(checkpointer_, Checkpointer::Open(dir, interval, stats_));
  const int restored = checkpointer_->RestoreEach(
      [this](const store::SessionCheckpoint& c) { return Restore(c); });
  LogEvent("state dir %s: %d session(s) restored; checkpoints every %s", dir, restored,
           absl::FormatDuration(interval));
  checkpointer_->Start();
  return absl::OkStatus();
}

absl::Status SessionManager::Restore(const store::SessionCheckpoint& c) {
  EDDY_RETURN_IF_ERROR(CheckSessionId(c.id, "the session id"));
  v1::SessionConfig config;
  if (!config.ParseFromString(c.config)) {
    return absl::DataLossError("its config is not a valid SessionConfig");
  }
  RunSettings run;
  EDDY_ASSIGN_OR_RETURN(const SimulationConfig sim_config,
                        SimulationConfigFromProto(config, limits_, &run));
  {
    absl::MutexLock lock(&mu_);
    if (sessions_.count(c.id) != 0) {
      return absl::AlreadyExistsError(absl::StrCat("session ", c.id, " is restored already"));
    }
    if (static_cast<int>(sessions_.size()) >= limits_.max_sessions) {
      return LimitExceeded("sessions", static_cast<int64_t>(sessions_.size()) + 1,
                           limits_.max_sessions, "max_sessions");
    }
  }
  auto session = std::make_shared<Session>(c.id, sim_config, run, stats_);
  EDDY_RETURN_IF_ERROR(session->Restore(c));
  {
    absl::MutexLock lock(&mu_);
    sessions_[c.id] = session;
  }
  checkpointer_->Add(session, &c);
  scheduler_.Add(session);
  LogEvent("session %s restored at step %d (%s), %d particles", c.id, c.state.step,
           v1::RunState_Name(run.run_state), c.state.count);
  if (!replica_.empty() && c.id.rfind(replica_ + "/", 0) != 0) {
    LogEvent("warning: restored session %s is named for another replica than %s; clients route "
             "its calls by the id",
             c.id, replica_);
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Session> SessionManager::Create(const v1::SessionConfig& config) {
  RunSettings run;
  EDDY_ASSIGN_OR_RETURN(const SimulationConfig sim_config,
                        SimulationConfigFromProto(config, limits_, &run));
  std::shared_ptr<Session> session;
  {
    absl::MutexLock lock(&mu_);
    if (draining_) return Draining();
    if (static_cast<int>(sessions_.size()) >= limits_.max_sessions) {
      return LimitExceeded("sessions", static_cast<int64_t>(sessions_.size()) + 1,
                           limits_.max_sessions, "max_sessions");
    }
    // Reserve the id; the (possibly large) emission runs outside the lock.
    const std::string id = NewId();
    sessions_[id] = nullptr;
    mu_.Unlock();
    session = std::make_shared<Session>(id, sim_config, run, stats_);
    mu_.Lock();
    if (draining_) {
      sessions_.erase(id);
      return Draining();
    }
    sessions_[id] = session;
  }
  if (checkpointer_ != nullptr) {
    // On disk before the client hears of it: a created session is never
    // lost whole.
    checkpointer_->Add(session, nullptr);
    checkpointer_->WriteNow(session->id());
  }
  scheduler_.Add(session);
  v1::Session out = Describe(*session);
  LogEvent("session %s created: %dD %s field, %d particles, %s, %s precision", session->id(),
           sim_config.field.dimension, FieldKindName(sim_config.field.terms[0].kind),
           sim_config.particles.count, IntegratorName(sim_config.particles.integrator),
           PrecisionName(sim_config.precision));
  return out;
}

absl::StatusOr<std::shared_ptr<Session>> SessionManager::Find(const std::string& id) {
  EDDY_RETURN_IF_ERROR(CheckSessionId(id, "id"));
  absl::MutexLock lock(&mu_);
  if (draining_) return Draining();
  auto it = sessions_.find(id);
  if (it == sessions_.end() || it->second == nullptr) return UnknownSession(id);
  return it->second;
}

absl::StatusOr<v1::Session> SessionManager::Get(const std::string& id) {
  EDDY_ASSIGN_OR_RETURN(std::shared_ptr<Session> s, Find(id));
  return Describe(*s);
}

std::vector<v1::Session> SessionManager::List() {
  std::vector<std::shared_ptr<Session>> all;
  {
    absl::MutexLock lock(&mu_);
    for (const auto& [id, s] : sessions_) {
      if (s != nullptr) all.push_back(s);
    }
  }
  std::vector<v1::Session> out;
  out.reserve(all.size());
  for (const auto& s : all) out.push_back(Describe(*s));
  return out;
}

absl::StatusOr<v1::Session> SessionManager::Update(const v1::UpdateSessionRequest& r) {
  // Validate everything before touching the session (all-or-nothing).
  EDDY_RETURN_IF_ERROR(CheckSessionId(r.id(), "id"));
  EDDY_RETURN_IF_ERROR(CheckFiniteNumbers(r, ""));
  SessionUpdate u;
  if (r.run_state() != v1::RUN_STATE_UNSPECIFIED) {
    EDDY_RETURN_IF_ERROR(CheckRunState(r.run_state(), "run_state"));
    u.run_state = r.run_state();
  }
  if (r.has_target_rate()) {
    EDDY_RETURN_IF_ERROR(CheckTargetRate(r.target_rate(), "target_rate"));
    u.target_rate = r.target_rate();
  }
  if (r.has_dt()) {
    EDDY_RETURN_IF_ERROR(CheckDt(r.dt(), "dt"));
    u.dt = r.dt();
  }
  if (r.has_field()) {
    EDDY_ASSIGN_OR_RETURN(u.field, FieldFromProto(r.field(), "field."));
  }
  EDDY_ASSIGN_OR_RETURN(std::shared_ptr<Session> s, Find(r.id()));
  EDDY_RETURN_IF_ERROR(s->Apply(u));
  scheduler_.Wake();
  if (checkpointer_ != nullptr && u.run_state == v1::RUN_STATE_PAUSED) {
    checkpointer_->Request(r.id());
  }
  return Describe(*s);
}

absl::StatusOr<v1::Session> SessionManager::Step(const std::string& id, int64_t steps,
                                                 absl::Time deadline,
                                                 const std::function<bool()>& cancelled) {
  EDDY_RETURN_IF_ERROR(CheckIntRange("steps", steps, 1, 10'000'000));
  EDDY_ASSIGN_OR_RETURN(std::shared_ptr<Session> s, Find(id));
  EDDY_ASSIGN_OR_RETURN(const Session::StepTicket ticket, s->RequestSteps(steps));
  scheduler_.Wake();
  EDDY_RETURN_IF_ERROR(s->WaitForStep(ticket, deadline, cancelled));
  if (checkpointer_ != nullptr) checkpointer_->RequestIfDue(id);
  return Describe(*s);
}

absl::Status SessionManager::Delete(const std::string& id) {
  EDDY_RETURN_IF_ERROR(CheckSessionId(id, "id"));
  std::shared_ptr<Session> s;
  {
    absl::MutexLock lock(&mu_);
    if (draining_) return Draining();
    auto it = sessions_.find(id);
    if (it == sessions_.end() || it->second == nullptr) return UnknownSession(id);
    s = std::move(it->second);
    sessions_.erase(it);
  }
  scheduler_.Remove(s.get());
  s->Close(absl::NotFoundError(absl::StrCat("session ", id, " was deleted")));
  if (checkpointer_ != nullptr) checkpointer_->Remove(id);
  LogEvent("session %s deleted", id);
  return absl::OkStatus();
}

void SessionManager::Shutdown() {
  std::vector<std::shared_ptr<Session>> all;
  {
    absl::MutexLock lock(&mu_);
    if (draining_) return;
    draining_ = true;
    for (auto& [id, s] : sessions_) {
      if (s != nullptr) all.push_back(s);
    }
  }
  const absl::Status unavailable = absl::UnavailableError("eddyd is shutting down");
  for (auto& s : all) s->Close(unavailable);
  scheduler_.Stop();
  if (checkpointer_ != nullptr) {
    // No step runs any more: these are the sessions' final states.
    checkpointer_->Stop();
    checkpointer_->WriteAll();
    LogEvent("state dir %s: final checkpoints written (%d session(s))", checkpointer_->dir(),
             static_cast<int>(all.size()));
  }
}

}  // namespace eddy::service
