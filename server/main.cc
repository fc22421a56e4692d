// eddyd: the eddy simulation server.
//
//   eddyd [--listen=0.0.0.0:50051] [--threads=N] [--simd=auto] [--state_dir=DIR] ...
//         [--tls_cert=FILE --tls_key=FILE [--tls_client_ca=FILE]] [--auth_tokens=FILE]
//         [--metrics_listen=HOST:PORT]
//
// Serves eddy.v1.Sessions, Fields and Studies plus grpc.health.v1 and
// server reflection. SIGTERM or SIGINT: health goes NOT_SERVING, snapshot
// streams end with UNAVAILABLE, the server shuts down within
// --shutdown_grace and the process exits 0. SIGHUP: the TLS files and the
// token table are read again (a bad file is logged and the old one kept).

#include <signal.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/flags/usage_config.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "server/field/simd.h"
#include "server/service/limits.h"
#include "server/service/log.h"
#include "server/service/server.h"

ABSL_FLAG(std::string, listen, "0.0.0.0:50051", "Address to listen on (host:port; port 0 = any).");
ABSL_FLAG(int, threads, 0, "Simulation worker threads; 0 = all cores.");
ABSL_FLAG(std::string, simd, "auto",
          "SIMD target of the field kernels: auto (the best this CPU supports), avx512vbmi, "
          "avx512, avx2, "
          "sse4 or scalar. Every target gives the same bits; only the speed differs.");
ABSL_FLAG(std::string, advertise, "",
          "Address clients should use for this replica's sessions (reported as Session.owner); "
          "empty = the listen address.");
ABSL_FLAG(std::string, replica, "",
          "This replica's name (e.g. the Kubernetes pod name); session ids become "
          "NAME/s-... so clients route session calls to the owning replica.");
ABSL_FLAG(int, max_sessions, eddy::service::ServerLimits().max_sessions, "Most sessions this replica hosts at once.");
ABSL_FLAG(int64_t, max_particles, eddy::service::ServerLimits().max_particles, "Most particles in one session.");
ABSL_FLAG(int, max_viewers, eddy::service::ServerLimits().max_viewers,
          "Most WatchSession streams per session.");
ABSL_FLAG(int, max_total_viewers, eddy::service::ServerLimits().max_total_viewers,
          "Most WatchSession streams over all sessions of this eddyd.");
ABSL_FLAG(int64_t, max_samples, eddy::service::ServerLimits().max_samples,
          "Most samples (points or grid cells, or LIC pixels) in one Fields request.");
ABSL_FLAG(int64_t, max_lic_steps, eddy::service::ServerLimits().max_lic_steps,
          "Most streamline steps in one RenderLic (width * height * 2 * floor(length / step); "
          "4 field evaluations each).");
ABSL_FLAG(int64_t, max_study_steps, eddy::service::ServerLimits().max_study_steps, "Most integration steps in one convergence study.");
ABSL_FLAG(int, max_message_bytes, eddy::service::ServerLimits().max_message_bytes, "Largest gRPC message sent or received.");
ABSL_FLAG(std::string, state_dir, "",
          "Directory that keeps every session durable: checkpointed there and restored at start "
          "(bit-identical continuation). Empty = sessions live only in memory.");
ABSL_FLAG(double, checkpoint_interval, 10.0,
          "Seconds a changed session goes at most without a checkpoint (with --state_dir).");
ABSL_FLAG(double, shutdown_grace, 5.0,
          "Seconds in-flight calls get to finish on SIGTERM/SIGINT before they are cancelled.");
ABSL_FLAG(std::string, tls_cert, "",
          "PEM certificate chain (leaf first); with --tls_key, eddyd serves TLS only. Re-read "
          "on SIGHUP.");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert (unencrypted).");
ABSL_FLAG(std::string, tls_client_ca, "",
          "PEM CA certificates; clients must present a certificate they signed (mTLS).");
ABSL_FLAG(std::string, metrics_listen, "",
          "Serve Prometheus metrics at http://HOST:PORT/metrics (plain HTTP, no auth: bind it "
          "where only the scraper reaches). Empty = no metrics endpoint.");
ABSL_FLAG(std::string, auth_tokens, "",
          "Token table: lines of TOKEN ROLE [NAME], ROLE viewer or operator; clients send "
          "'authorization: Bearer TOKEN'. Re-read on SIGHUP. Empty = no authentication.");

namespace {

int Fail(const std::string& message) {
  std::fprintf(stderr, "eddyd: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  // --help lists the flags of this file.
  absl::FlagsUsageConfig usage;
  usage.contains_help_flags = [](absl::string_view file) {
    return absl::StrContains(file, "server/main.cc");
  };
  usage.contains_helpshort_flags = usage.contains_help_flags;
  absl::SetFlagsUsageConfig(usage);
  absl::SetProgramUsageMessage(
      "eddy simulation server: sessions of particles in procedural flow fields, streamed over "
      "gRPC.\nUsage: eddyd [--listen=HOST:PORT] [--threads=N] [--simd=TARGET] [limits...]\n"
      "             [--tls_cert=FILE --tls_key=FILE [--tls_client_ca=FILE]] "
      "[--auth_tokens=FILE]\n"
      "             [--metrics_listen=HOST:PORT]");
  absl::ParseCommandLine(argc, argv);

  using eddy::service::EddyServer;
  EddyServer::Options options;
  options.listen = absl::GetFlag(FLAGS_listen);
  options.workers = absl::GetFlag(FLAGS_threads);
  options.advertise = absl::GetFlag(FLAGS_advertise);
  options.replica = absl::GetFlag(FLAGS_replica);
  options.tls.cert = absl::GetFlag(FLAGS_tls_cert);
  options.tls.key = absl::GetFlag(FLAGS_tls_key);
  options.tls.client_ca = absl::GetFlag(FLAGS_tls_client_ca);
  options.auth_tokens = absl::GetFlag(FLAGS_auth_tokens);
  options.metrics_listen = absl::GetFlag(FLAGS_metrics_listen);
  for (char c : options.replica) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.')) {
      return Fail("--replica may hold only letters, digits, '-' and '.' (a DNS label)");
    }
  }
  options.limits.max_sessions = absl::GetFlag(FLAGS_max_sessions);
  options.limits.max_particles = absl::GetFlag(FLAGS_max_particles);
  options.limits.max_viewers = absl::GetFlag(FLAGS_max_viewers);
  options.limits.max_total_viewers = absl::GetFlag(FLAGS_max_total_viewers);
  options.limits.max_samples = absl::GetFlag(FLAGS_max_samples);
  options.limits.max_lic_steps = absl::GetFlag(FLAGS_max_lic_steps);
  options.limits.max_study_steps = absl::GetFlag(FLAGS_max_study_steps);
  options.limits.max_message_bytes = absl::GetFlag(FLAGS_max_message_bytes);
  options.state_dir = absl::GetFlag(FLAGS_state_dir);
  const double interval = absl::GetFlag(FLAGS_checkpoint_interval);
  if (!(interval >= 0.01 && interval <= 86400)) {
    return Fail("--checkpoint_interval must be in [0.01, 86400] seconds");
  }
  options.checkpoint_interval = absl::Seconds(interval);
  const double grace = absl::GetFlag(FLAGS_shutdown_grace);
  if (options.workers < 0) return Fail("--threads must be >= 0");
  if (options.limits.max_sessions < 1 || options.limits.max_particles < 1 ||
      options.limits.max_viewers < 1 || options.limits.max_total_viewers < 1 ||
      options.limits.max_samples < 1 ||
      options.limits.max_lic_steps < 1 || options.limits.max_study_steps < 1 ||
      options.limits.max_study_steps > 1000000000000 || options.limits.max_message_bytes < 1024) {
    return Fail(
        "every --max_* limit must be positive (--max_message_bytes >= 1024, "
        "--max_study_steps <= 1e12)");
  }
  if (!(grace >= 0 && grace <= 3600)) return Fail("--shutdown_grace must be in [0, 3600]");
  // Before the server starts: the choice is process-wide (simd.h).
  const absl::StatusOr<eddy::SimdTarget> simd = eddy::ParseSimdTarget(absl::GetFlag(FLAGS_simd));
  if (!simd.ok()) return Fail(absl::StrCat("--simd: ", simd.status().message()));
  if (const absl::Status used = eddy::UseSimdTarget(*simd); !used.ok()) {
    return Fail(absl::StrCat("--simd: ", used.message()));
  }

  // A file-size limit makes a checkpoint write fail (logged, counted), not
  // the process die.
  signal(SIGXFSZ, SIG_IGN);
  // Block the shutdown and reload signals in every thread; one thread waits
  // for them with sigwait, so no work happens inside a signal handler.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  absl::StatusOr<std::unique_ptr<EddyServer>> server = EddyServer::Start(options);
  if (!server.ok()) return Fail(std::string(server.status().message()));

  std::thread waiter([&] {
    int signal_number = 0;
    while (sigwait(&signals, &signal_number) == 0 && signal_number == SIGHUP) {
      eddy::service::LogEvent("received SIGHUP");
      (void)(*server)->ReloadSecurity();  // logs what it reloaded or why not
    }
    eddy::service::LogEvent("received %s", signal_number == SIGTERM ? "SIGTERM" : "SIGINT");
    (*server)->Shutdown(absl::Seconds(grace));
  });
  waiter.join();
  // Everything has stopped: calls finished or cancelled, connections closed,
  // workers joined, the log written. Exit without gRPC's library teardown:
  // ~grpc::Server runs grpc_shutdown, which joins gRPC's executor threads,
  // and after a large response one of them may sit in the TCP backup
  // poller's epoll_wait for up to 10 s (measured: exit 10 s after "shut
  // down"). Nothing is left for destructors to flush.
  std::fflush(nullptr);
  std::_Exit(0);
}
