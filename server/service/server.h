// EddyServer: one eddyd replica — the gRPC server with the Sessions,
// Fields and Studies services, the standard health service
// (grpc.health.v1) and server reflection, over a SessionManager;
// optionally TLS (tls.h) and bearer tokens with roles (auth.h), both
// reloadable while it serves (ReloadSecurity, on SIGHUP).
//
// Example:
//   EddyServer::Options options;
//   options.listen = "127.0.0.1:0";
//   auto server = EddyServer::Start(options);    // StatusOr
//   int port = (*server)->port();
//   ...
//   (*server)->Shutdown(absl::Seconds(5));

#ifndef EDDY_SERVER_SERVICE_SERVER_H_
#define EDDY_SERVER_SERVICE_SERVER_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "grpcpp/server.h"
#include "server/service/auth.h"
#include "server/service/call_tracker.h"
#include "server/service/fields_service.h"
#include "server/service/limits.h"
#include "server/service/metrics.h"
#include "server/service/session_manager.h"
#include "server/service/sessions_service.h"
#include "server/service/studies_service.h"
#include "server/service/tls.h"

namespace eddy::service {

// True if `listen` ("HOST:PORT" or "unix:PATH") accepts connections from
// this machine only: localhost, 127.0.0.0/8, [::1], a Unix socket. eddyd
// warns when it serves any other address without TLS or without tokens.
bool IsLoopbackListenAddress(const std::string& listen);

class EddyServer {
 public:
  struct Options {
    std::string listen = "0.0.0.0:50051";  // host:port; port 0 picks a free one
    int workers = 0;                       // simulation threads; 0 = all cores
    ServerLimits limits;
    // The address clients should use for this replica's sessions (reported
    // as Session.owner); empty = the listen address with the chosen port.
    std::string advertise;
    // This replica's name (e.g. the StatefulSet pod name); prefixes session
    // ids as "<replica>/s-...". Empty = plain "s-..." ids.
    std::string replica;
    // Durable sessions (checkpointer.h): the state directory (empty = none)
    // and the longest a changed session goes without a checkpoint.
    std::string state_dir;
    absl::Duration checkpoint_interval = absl::Seconds(10);
    // TLS: with tls.cert and tls.key set, TLS only (plaintext connections
    // fail their handshake); with tls.client_ca too, mTLS. Empty = plaintext.
    TlsFiles tls;
    // A token table (auth.h); empty = every call allowed.
    std::string auth_tokens;
    // Prometheus metrics (metrics.h) at http://metrics_listen/metrics
    // ("HOST:PORT", port 0 = any); empty = none.
    std::string metrics_listen;
  };

  // Builds and starts the server, after restoring the sessions of
  // options.state_dir. UNAVAILABLE if the address cannot be bound; the
  // state dir's error if it cannot be used (e.g. held by another eddyd);
  // INVALID_ARGUMENT (or the read error) naming the file if a TLS file or
  // the token table is bad, or if only one of tls.cert and tls.key is set.
  static absl::StatusOr<std::unique_ptr<EddyServer>> Start(const Options& options);

  ~EddyServer();  // Shutdown(absl::ZeroDuration()) if not done

  int port() const { return port_; }
  // The metrics' bound port; 0 without metrics_listen.
  int metrics_port() const { return metrics_ == nullptr ? 0 : metrics_->port(); }
  Metrics* metrics() { return metrics_.get(); }
  const std::string& owner() const { return owner_; }
  SessionManager& sessions() { return *manager_; }

  // Re-reads the TLS files and the token table (whichever are configured)
  // and logs what was reloaded (file names, the certificate's subject and
  // expiry, token counts by role; never a secret). Each part that fails
  // keeps what it had and logs why; returns the first error, OK when all
  // reloaded or nothing is configured. Thread-safe with serving calls.
  absl::Status ReloadSecurity();

  // Health goes NOT_SERVING, streams end with UNAVAILABLE, workers stop,
  // calls in flight get until `grace` to finish (then are cancelled), and
  // connections close, idle ones at once. Idempotent; returns when
  // everything has stopped: within `grace` plus the time a cancelled
  // handler takes to notice (a few milliseconds).
  void Shutdown(absl::Duration grace);

 private:
  EddyServer() = default;

  int port_ = 0;
  std::string owner_;
  bool shut_down_ = false;
  std::unique_ptr<CallTracker> calls_;  // outlives server_ (its interceptors)
  std::unique_ptr<Metrics> metrics_;    // outlives server_ (its interceptors); stopped before manager_ goes
  std::string auth_tokens_;
  std::unique_ptr<Authorizer> auth_;  // outlives server_ (its handlers)
  std::unique_ptr<ServerTls> tls_;    // null = plaintext; outlives server_ (its handshakes)
  std::unique_ptr<SessionManager> manager_;
  std::unique_ptr<SessionsService> sessions_service_;
  std::unique_ptr<FieldsService> fields_service_;
  std::unique_ptr<StudiesService> studies_service_;
  std::unique_ptr<grpc::Server> server_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SERVER_H_
