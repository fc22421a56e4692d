#include "server/service/server.h"

#include <chrono>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "server/field/simd.h"
#include "server/service/log.h"
#include "server/service/parse_errors.h"

namespace eddy::service {

absl::StatusOr<std::unique_ptr<EddyServer>> EddyServer::Start(const Options& options) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  std::unique_ptr<EddyServer> s(new EddyServer());
  const int workers = options.workers > 0
                          ? options.workers
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, grpc::InsecureServerCredentials(), &s->port_);
  builder.SetMaxReceiveMessageSize(options.limits.max_message_bytes);
  builder.SetMaxSendMessageSize(options.limits.max_message_bytes);
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  s->calls_ = std::make_unique<CallTracker>();
  interceptors.push_back(s->calls_->InterceptorFactory());
  interceptors.push_back(ParseErrorInterceptorFactory());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  // The manager is created first so the services can point at it; its
  // owner string is fixed up once the port is known.
  s->manager_ =
      std::make_unique<SessionManager>(options.limits, workers, options.advertise, options.replica);
  if (!options.state_dir.empty()) {
    const absl::Status durable =
        s->manager_->EnableDurability(options.state_dir, options.checkpoint_interval);
    if (!durable.ok()) {
      s->manager_->Shutdown();
      return durable;
    }
  }
  s->sessions_service_ = std::make_unique<SessionsService>(s->manager_.get());
  s->fields_service_ = std::make_unique<FieldsService>(options.limits);
  s->studies_service_ = std::make_unique<StudiesService>(options.limits);
  builder.RegisterService(s->sessions_service_.get());
  builder.RegisterService(s->fields_service_.get());
  builder.RegisterService(s->studies_service_.get());
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || s->port_ == 0) {
    s->manager_->Shutdown();
    return absl::UnavailableError(absl::StrCat("cannot listen on ", options.listen));
  }
  if (options.advertise.empty()) {
    const std::string host = options.listen.substr(0, options.listen.rfind(':'));
    s->owner_ = absl::StrCat(host, ":", s->port_);
    s->manager_->set_owner(s->owner_);
  } else {
    s->owner_ = options.advertise;
  }
  s->server_->GetHealthCheckService()->SetServingStatus(true);
  LogEvent("listening on %s (port %d), %d simulation workers, owner %s, simd=%s", options.listen,
           s->port_, workers, s->owner_, SimdTargetName(CurrentSimdTarget()));
  return s;
}

EddyServer::~EddyServer() { Shutdown(absl::ZeroDuration()); }

void EddyServer::Shutdown(absl::Duration grace) {
  if (shut_down_) return;
  shut_down_ = true;
  if (server_ == nullptr) {  // Start failed: nothing was served
    if (manager_ != nullptr) manager_->Shutdown();
    return;
  }
  LogEvent("shutting down (grace %s)", absl::FormatDuration(grace));
  server_->GetHealthCheckService()->SetServingStatus(false);
  const absl::Time deadline = absl::Now() + grace;
  // Streams first, so they end with UNAVAILABLE rather than being cut at
  // the deadline; then the calls in flight get until the deadline to finish.
  manager_->Shutdown();
  const bool idle = calls_->WaitUntilIdle(deadline);
  // An immediate deadline: gRPC cancels what is still running (long
  // handlers poll for cancellation) and closes idle connections now instead
  // of waiting for their clients to acknowledge GOAWAY (call_tracker.h).
  server_->Shutdown(std::chrono::system_clock::now());
  server_->Wait();
  if (idle) {
    LogEvent("shut down");
  } else {
    LogEvent("shut down; calls still running at the deadline were cancelled");
  }
}

}  // namespace eddy::service
