// HealthService: grpc.health.v1.Health for eddyd, in place of gRPC's
// default health service, so that probes are answered while many snapshot
// streams are busy.
//
// Why not the default: with gRPC 1.51 on Linux every callback-API reaction
// of the server (each WatchSession write completion and alarm, and the
// default health service, which is a callback service) runs on one shared
// pool of "nexting_thread"s, max(2, cores / 2) of them. Under 1000 streams
// of 10,000-particle snapshots a Check waited behind thousands of stream
// reactions: eddy_load measured a health p99 of 0.7-1.3 s. Here Check is a
// synchronous method, run by the sync server's own threads. Watch stays a
// callback stream (a synchronous one would hold a thread per watcher).
//
// Only the server as a whole ("") is known, as with the default service
// when only SetServingStatus(bool) is used: another name is NOT_FOUND for
// Check and SERVICE_UNKNOWN for Watch. Starts NOT_SERVING.

#ifndef EDDY_SERVER_SERVICE_HEALTH_H_
#define EDDY_SERVER_SERVICE_HEALTH_H_

#include <set>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace eddy::service {

class HealthService final
    : public grpc::health::v1::Health::WithCallbackMethod_Watch<grpc::health::v1::Health::Service> {
 public:
  using Request = grpc::health::v1::HealthCheckRequest;
  using Response = grpc::health::v1::HealthCheckResponse;

  HealthService() = default;
  HealthService(const HealthService&) = delete;
  HealthService& operator=(const HealthService&) = delete;
  // REQUIRES: every Watch has ended (the server has shut down).
  ~HealthService() override;

  // SERVING or NOT_SERVING for "", sent to every watcher (latest wins).
  void SetServing(bool serving) ABSL_LOCKS_EXCLUDED(mu_);

  grpc::Status Check(grpc::ServerContext* context, const Request* request,
                     Response* response) override;
  grpc::ServerWriteReactor<Response>* Watch(grpc::CallbackServerContext* context,
                                            const Request* request) override;

 private:
  class Watcher;
  Response::ServingStatus StatusOf(const Request& request) ABSL_LOCKS_EXCLUDED(mu_);
  void Remove(Watcher* watcher) ABSL_LOCKS_EXCLUDED(mu_);

  // Lock order: mu_ before a Watcher's mutex.
  absl::Mutex mu_;
  bool serving_ ABSL_GUARDED_BY(mu_) = false;
  std::set<Watcher*> watchers_ ABSL_GUARDED_BY(mu_);
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_HEALTH_H_
