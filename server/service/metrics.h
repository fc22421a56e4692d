// Metrics: eddyd's Prometheus endpoint (eddyd --metrics_listen), served by
// prometheus-cpp's Exposer (civetweb) at http://HOST:PORT/metrics in the
// text exposition format.
//
// Three sources, all bounded in label cardinality (no session ids):
//  - RPCs, counted by a gRPC server interceptor (InterceptorFactory):
//    eddy_rpc_handled_total{service,method,code}, eddy_rpc_duration_seconds
//    {service,method} (histogram, to the status for streams too) and
//    eddy_rpc_in_flight{service,method}. Method names not served by eddyd
//    count as service="unknown", method="unknown".
//  - work done, ServiceStats' counters (steps, particle-steps, worker busy
//    time, snapshots, stream bytes, checkpoints), read at scrape time;
//  - what is true now, read from the sessions at scrape time: sessions by
//    run state, particles, viewers, steps behind target, backed-off
//    publications, the age of the oldest unsaved checkpoint, limits, build
//    info and the process' CPU, memory and file descriptors.
// The README's "Metrics" section lists every name with its meaning.
//
// Example (server.cc):
//   auto metrics = Metrics::Create(&manager, "127.0.0.1:9464", info);  // StatusOr
//   builder.experimental().SetInterceptorCreators(... (*metrics)->InterceptorFactory() ...);
//   ... (*metrics)->port() ...
//   (*metrics)->Stop();   // before `manager` goes

#ifndef EDDY_SERVER_SERVICE_METRICS_H_
#define EDDY_SERVER_SERVICE_METRICS_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grpcpp/support/server_interceptor.h"
#include "server/service/session_manager.h"

namespace eddy::service {

class MetricsState;  // metrics.cc

// What eddy_build_info reports.
struct BuildInfo {
  std::string version;      // eddy's (CMake's PROJECT_VERSION)
  std::string simd_target;  // the field kernels' (simd.h)
};

class Metrics {
 public:
  // Starts serving `listen` ("HOST:PORT", port 0 = any free one) over
  // `manager`, which must outlive Stop(). UNAVAILABLE naming the address if
  // it cannot be bound; INVALID_ARGUMENT if it is not HOST:PORT.
  static absl::StatusOr<std::unique_ptr<Metrics>> Create(SessionManager* manager,
                                                         const std::string& listen,
                                                         const BuildInfo& info);
  ~Metrics();  // Stop()

  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // The bound port.
  int port() const { return port_; }

  // Counts every RPC of the server it is installed in. REQUIRES: this
  // outlives that server.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> InterceptorFactory();

  // The page /metrics serves now (tests, and the HTTP handler).
  std::string Scrape() const;

  // Stops serving (waits for a scrape under way). Idempotent.
  void Stop();

 private:
  Metrics() = default;

  std::shared_ptr<MetricsState> state_;
  int port_ = 0;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_METRICS_H_
