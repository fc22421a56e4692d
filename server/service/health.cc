#include "server/service/health.h"

#include "server/util/check.h"

namespace eddy::service {

// One Watch stream: the current status first, then each change. At most one
// write in flight; a change that arrives meanwhile waits as the pending
// status (latest wins). gRPC operations are claimed under mu_ and started
// after it is released, as in WatchReactor (stream_hub.h).
class HealthService::Watcher final : public grpc::ServerWriteReactor<Response> {
 public:
  explicit Watcher(HealthService* service) : service_(service) {}

  // A status to send. From Watch() and SetServing(), under the service's
  // mutex, so statuses are offered in the order they were set.
  void Offer(Response::ServingStatus status) ABSL_LOCKS_EXCLUDED(mu_) {
    {
      absl::MutexLock lock(&mu_);
      if (finishing_) return;
      pending_ = status;
      has_pending_ = true;
      if (!ClaimWriteLocked()) return;
    }
    StartWrite(&response_);
  }

  void OnWriteDone(bool ok) override ABSL_LOCKS_EXCLUDED(mu_) {
    bool write = false, finish = false;
    {
      absl::MutexLock lock(&mu_);
      writing_ = false;
      if (!ok || cancelled_) {
        finish = !finishing_;
        finishing_ = true;
      } else {
        write = ClaimWriteLocked();
      }
    }
    if (write) StartWrite(&response_);
    if (finish) Finish(grpc::Status::CANCELLED);
  }

  void OnCancel() override ABSL_LOCKS_EXCLUDED(mu_) {
    bool finish = false;
    {
      absl::MutexLock lock(&mu_);
      cancelled_ = true;
      // With a write in flight, OnWriteDone finishes.
      finish = !writing_ && !finishing_;
      if (finish) finishing_ = true;
    }
    if (finish) Finish(grpc::Status::CANCELLED);
  }

  void OnDone() override {
    service_->Remove(this);
    delete this;
  }

 private:
  // Claims a write of the pending status if one is due and none is in
  // flight; true if the caller must start it.
  bool ClaimWriteLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    if (writing_ || !has_pending_) return false;
    has_pending_ = false;
    if (sent_any_ && pending_ == sent_) return false;  // no change to report
    writing_ = true;
    sent_any_ = true;
    sent_ = pending_;
    // Only this claimant touches response_ until OnWriteDone.
    response_.set_status(pending_);
    return true;
  }

  HealthService* const service_;
  absl::Mutex mu_;
  Response response_;
  bool writing_ ABSL_GUARDED_BY(mu_) = false;
  bool finishing_ ABSL_GUARDED_BY(mu_) = false;
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
  bool has_pending_ ABSL_GUARDED_BY(mu_) = false;
  Response::ServingStatus pending_ ABSL_GUARDED_BY(mu_) = Response::UNKNOWN;
  bool sent_any_ ABSL_GUARDED_BY(mu_) = false;
  Response::ServingStatus sent_ ABSL_GUARDED_BY(mu_) = Response::UNKNOWN;
};

HealthService::~HealthService() {
  absl::MutexLock lock(&mu_);
  EDDY_DCHECK(watchers_.empty());
}

void HealthService::SetServing(bool serving) {
  absl::MutexLock lock(&mu_);
  serving_ = serving;
  for (Watcher* watcher : watchers_) {
    watcher->Offer(serving ? Response::SERVING : Response::NOT_SERVING);
  }
}

HealthService::Response::ServingStatus HealthService::StatusOf(const Request& request) {
  if (!request.service().empty()) return Response::SERVICE_UNKNOWN;
  absl::MutexLock lock(&mu_);
  return serving_ ? Response::SERVING : Response::NOT_SERVING;
}

grpc::Status HealthService::Check(grpc::ServerContext* /*context*/, const Request* request,
                                  Response* response) {
  const Response::ServingStatus status = StatusOf(*request);
  if (status == Response::SERVICE_UNKNOWN) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "unknown service");
  }
  response->set_status(status);
  return grpc::Status::OK;
}

grpc::ServerWriteReactor<HealthService::Response>* HealthService::Watch(
    grpc::CallbackServerContext* /*context*/, const Request* request) {
  auto* watcher = new Watcher(this);
  absl::MutexLock lock(&mu_);
  if (!request->service().empty()) {
    // Never changes: reported once, then the stream stays open until the
    // client cancels it (as gRPC's default service does).
    watcher->Offer(Response::SERVICE_UNKNOWN);
  } else {
    watchers_.insert(watcher);
    watcher->Offer(serving_ ? Response::SERVING : Response::NOT_SERVING);
  }
  return watcher;
}

void HealthService::Remove(Watcher* watcher) {
  absl::MutexLock lock(&mu_);
  watchers_.erase(watcher);
}

}  // namespace eddy::service
