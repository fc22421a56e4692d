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
namespace {

std::string DescribeTokens(const TokenTable& table, const std::string& path) {
  return absl::StrCat(table.entries.size(), " tokens from ", path, " (",
                      table.CountOf(Role::kOperator), " operator, ", table.CountOf(Role::kViewer),
                      " viewer)");
}

}  // namespace

bool IsLoopbackListenAddress(const std::string& listen) {
  if (listen.rfind("unix:", 0) == 0) return true;
  const std::string host = listen.substr(0, listen.rfind(':'));
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "[::1]" || host == "::1";
}

absl::StatusOr<std::unique_ptr<EddyServer>> EddyServer::Start(const Options& options) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  std::unique_ptr<EddyServer> s(new EddyServer());
  const int workers = options.workers > 0
                          ? options.workers
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  if (options.tls.cert.empty() != options.tls.key.empty() ||
      (options.tls.cert.empty() && !options.tls.client_ca.empty())) {
    return absl::InvalidArgumentError(
        "TLS needs both a certificate and its key (--tls_cert and --tls_key); "
        "--tls_client_ca needs them too");
  }
  s->auth_ = std::make_unique<Authorizer>();
  s->auth_tokens_ = options.auth_tokens;
  if (!options.auth_tokens.empty()) {
    absl::StatusOr<TokenTable> table = LoadTokenTable(options.auth_tokens);
    if (!table.ok()) return table.status();
    LogEvent("auth: %s", DescribeTokens(*table, options.auth_tokens));
    s->auth_->Replace(std::move(*table));
  }
  std::shared_ptr<grpc::ServerCredentials> credentials = grpc::InsecureServerCredentials();
  if (!options.tls.cert.empty()) {
    absl::StatusOr<std::unique_ptr<ServerTls>> tls = ServerTls::Create(options.tls);
    if (!tls.ok()) return tls.status();
    s->tls_ = std::move(tls).value();
    credentials = s->tls_->Credentials();
    LogEvent("tls: %s from %s%s", s->tls_->summary(), options.tls.cert,
             s->tls_->mutual()
                 ? absl::StrCat("; client certificates required (CA ", options.tls.client_ca, ")")
                 : "");
  }

  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, credentials, &s->port_);
  builder.SetMaxReceiveMessageSize(options.limits.max_message_bytes);
  builder.SetMaxSendMessageSize(options.limits.max_message_bytes);
  // The manager is created first so the services and the metrics can point
  // at it; its owner string is fixed up once the port is known.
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
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  s->calls_ = std::make_unique<CallTracker>();
  interceptors.push_back(s->calls_->InterceptorFactory());
  if (!options.metrics_listen.empty()) {
    absl::StatusOr<std::unique_ptr<Metrics>> metrics = Metrics::Create(
        s->manager_.get(), options.metrics_listen,
        BuildInfo{EDDY_VERSION, SimdTargetName(CurrentSimdTarget())});
    if (!metrics.ok()) {
      s->manager_->Shutdown();
      return metrics.status();
    }
    s->metrics_ = std::move(metrics).value();
    interceptors.push_back(s->metrics_->InterceptorFactory());
    LogEvent("metrics on http://%s/metrics (port %d)", options.metrics_listen,
             s->metrics_->port());
  }
  interceptors.push_back(ParseErrorInterceptorFactory());
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
  s->sessions_service_ = std::make_unique<SessionsService>(s->manager_.get(), s->auth_.get());
  s->fields_service_ = std::make_unique<FieldsService>(options.limits, s->auth_.get());
  s->studies_service_ = std::make_unique<StudiesService>(options.limits, s->auth_.get(), s->manager_.get());
  builder.RegisterService(s->sessions_service_.get());
  builder.RegisterService(s->fields_service_.get());
  builder.RegisterService(s->studies_service_.get());
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || s->port_ == 0) {
    if (s->metrics_ != nullptr) s->metrics_->Stop();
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
  if (!IsLoopbackListenAddress(options.listen)) {
    if (s->tls_ == nullptr) {
      LogEvent(
          "warning: %s is not a loopback address and eddyd serves it without TLS "
          "(--tls_cert, --tls_key): calls and tokens cross the network in plaintext",
          options.listen);
    }
    if (!s->auth_->enabled()) {
      LogEvent(
          "warning: %s is not a loopback address and eddyd has no --auth_tokens: "
          "anyone who reaches it may change and delete every session",
          options.listen);
    }
  }
  return s;
}

absl::Status EddyServer::ReloadSecurity() {
  absl::Status first;
  if (tls_ != nullptr) {
    if (absl::Status reloaded = tls_->Reload(); reloaded.ok()) {
      LogEvent("tls: reloaded %s from %s", tls_->summary(), tls_->files().cert);
    } else {
      LogEvent("tls: reload failed, the certificate in use stays: %s", reloaded.message());
      first.Update(reloaded);
    }
  }
  if (!auth_tokens_.empty()) {
    if (absl::StatusOr<TokenTable> table = LoadTokenTable(auth_tokens_); table.ok()) {
      LogEvent("auth: reloaded %s", DescribeTokens(*table, auth_tokens_));
      auth_->Replace(std::move(*table));
    } else {
      LogEvent("auth: reload failed, the tokens in use stay: %s", table.status().message());
      first.Update(table.status());
    }
  }
  if (tls_ == nullptr && auth_tokens_.empty()) LogEvent("nothing to reload (no TLS, no tokens)");
  return first;
}

EddyServer::~EddyServer() { Shutdown(absl::ZeroDuration()); }

void EddyServer::Shutdown(absl::Duration grace) {
  if (shut_down_) return;
  shut_down_ = true;
  if (server_ == nullptr) {  // Start failed: nothing was served
    if (metrics_ != nullptr) metrics_->Stop();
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
  // Scrapes until here show the drain; none may outlive the manager.
  if (metrics_ != nullptr) metrics_->Stop();
  if (idle) {
    LogEvent("shut down");
  } else {
    LogEvent("shut down; calls still running at the deadline were cancelled");
  }
}

}  // namespace eddy::service
