// eddy_load: many concurrent WatchSession streams on one eddyd (issue 12,
// "Streams at scale").
//
// Starts a real eddyd child on 127.0.0.1 (or uses --server), creates
// --sessions sessions of --particles particles running at --session_rate
// steps/s, opens --viewers streams spread evenly over them and over
// --channels HTTP/2 connections (gRPC's callback client API, one
// ClientReadReactor per stream), and once every stream has its first frame
// measures for --seconds: frames and bytes received, skipped snapshots,
// snapshots published per session, grpc.health.v1 Check latency every
// --health_interval_ms from a child process on its own connection, the
// server's RSS (VmRSS sampled every second, VmHWM at the end) and CPU
// (/proc/PID/stat), each server thread's running and run-queue time by
// name (/proc/PID/task/*/schedstat), this process's CPU, and each
// session's step rate (step delta over the window, and GetSession's
// measured_rate). Every stream is checked: strictly increasing sequences,
// well-formed snapshots, open until we cancel it.
//
//   eddy_load                                  # 16 sessions x 62-63 viewers
//   eddy_load --particles=10000
//   eddy_load --particles=10000 --field=rotation   # cheap simulation
//   eddy_load --server=127.0.0.1:50051 --server_pid=1234
//   eddy_load --eddyd_args=--threads=2,--max_viewers=128
//
// Prints a summary for people and one line starting with "JSON " for
// scripts; its "server_threads" maps a thread name to [threads, cores
// running, cores' worth of time waiting for a CPU]. Exit status: 0 when
// every stream and every health probe was correct, 1 otherwise (the timing
// targets are reported, not enforced: they depend on the machine), 2 on a
// setup failure.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "absl/synchronization/mutex.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "tests/support/child_process.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/stream_load.h"

ABSL_FLAG(std::string, server, "", "HOST:PORT of a running eddyd; empty = start --eddyd here.");
ABSL_FLAG(int, server_pid, 0, "With --server: its process id, for RSS and CPU (0 = unknown).");
ABSL_FLAG(std::string, eddyd, EDDYD_PATH, "The eddyd binary to start.");
ABSL_FLAG(std::vector<std::string>, eddyd_args, {},
          "Extra eddyd flags, comma-separated (e.g. --threads=2,--max_viewers=128).");
ABSL_FLAG(
    std::vector<std::string>, eddyd_wrapper, {},
    "A command eddyd runs under, comma-separated (a path: /usr/bin/env,MALLOC_ARENA_MAX=1); it "
    "must exec eddyd in its own process, as env does, so RSS and CPU are eddyd's.");
ABSL_FLAG(int, sessions, 16, "Sessions to create.");
ABSL_FLAG(int, viewers, 1000, "WatchSession streams in total, spread evenly over the sessions.");
ABSL_FLAG(int, channels, 16, "Client channels (separate HTTP/2 connections) for the streams.");
ABSL_FLAG(int64_t, particles, 256, "Particles per session (every snapshot carries all).");
ABSL_FLAG(double, rate_hz, 30, "Each viewer's max_rate_hz.");
ABSL_FLAG(double, session_rate, 60, "Each session's target steps/s.");
ABSL_FLAG(std::string, field, "curl",
          "Session field: curl (the default session: 3D curl noise, RK4) or rotation (a cheap "
          "analytic field, to measure streaming without the simulation's CPU).");
ABSL_FLAG(int, snapshot_every, 1, "Sessions publish a snapshot every this many steps.");
ABSL_FLAG(std::string, encoding, "float32", "Snapshot encoding: float32 or quantized16.");
ABSL_FLAG(double, seconds, 20, "Length of the measured window once every stream receives.");
ABSL_FLAG(int, health_interval_ms, 20, "Health Check period.");
ABSL_FLAG(int, health_deadline_ms, 5000, "Health Check deadline (a miss counts as a failure).");
ABSL_FLAG(bool, health_in_process, false,
          "Probe health from this process instead of a child process. The child is the default: "
          "in this process the probe's answer is read by gRPC threads that also carry the 1000 "
          "streams, so it measures the client's backlog as much as the server's.");
ABSL_FLAG(std::string, probe_only, "",
          "Internal: be the health probe child: probe this HOST:PORT for --seconds, print one "
          "PROBE line.");
ABSL_FLAG(double, health_p99_target_ms, 50, "Target for the health p99 (reported).");
ABSL_FLAG(double, rate_tolerance, 0.10, "Target: every session within this of its rate.");

namespace eddy {
namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kSetupDeadline = std::chrono::seconds(60);

std::unique_ptr<grpc::ClientContext> Context(std::chrono::milliseconds deadline) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + deadline);
  return context;
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return absl::StrCat(one, " ", five, " ", fifteen);
}

// The sessions' state at one moment (step, measured_rate), by index.
struct SessionReading {
  bool ok = false;
  int64_t step = 0;
  double measured_rate = 0;
  uint64_t published = 0;  // snapshots_published
  Clock::time_point at;
};

// Reads every session at once (asynchronous calls): GetSession answers
// between two steps of its session, so on a starved machine sequential
// calls add up to seconds and would stretch the sampling ticks.
std::vector<SessionReading> ReadSessions(v1::Sessions::Stub* stub,
                                         const std::vector<std::string>& ids) {
  struct Call {
    std::unique_ptr<grpc::ClientContext> context = Context(std::chrono::seconds(5));
    v1::GetSessionRequest request;
    v1::Session session;
    SessionReading reading;
  };
  std::vector<Call> calls(ids.size());
  absl::Mutex mu;
  size_t pending = ids.size();
  for (size_t i = 0; i < ids.size(); ++i) {
    Call& call = calls[i];
    call.request.set_id(ids[i]);
    stub->async()->GetSession(call.context.get(), &call.request, &call.session,
                              [&call, &mu, &pending](grpc::Status status) {
                                call.reading.ok = status.ok();
                                call.reading.at = Clock::now();
                                absl::MutexLock lock(&mu);
                                --pending;
                              });
  }
  {
    // Every call ends by its deadline; the callbacks touch `calls` and `mu`,
    // so this waits for all of them.
    absl::MutexLock lock(&mu);
    mu.Await(absl::Condition(
        +[](size_t* n) { return *n == 0; }, &pending));
  }
  std::vector<SessionReading> readings;
  for (Call& call : calls) {
    call.reading.step = call.session.step();
    call.reading.measured_rate = call.session.measured_rate();
    call.reading.published = call.session.snapshots_published();
    readings.push_back(call.reading);
  }
  return readings;
}

std::chrono::milliseconds HealthInterval() {
  return std::chrono::milliseconds(absl::GetFlag(FLAGS_health_interval_ms));
}
std::chrono::milliseconds HealthDeadline() {
  return std::chrono::milliseconds(absl::GetFlag(FLAGS_health_deadline_ms));
}

// The health probe child (--probe_only): probes for `seconds`, then prints
// "PROBE calls failures p50 p99 max" (milliseconds) and the first failure.
int RunProbe(const std::string& address, double seconds) {
  load::HealthProber prober(address, HealthInterval(), HealthDeadline());
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  prober.Stop();
  const load::HealthProber::Stats s = prober.stats();
  std::printf("PROBE %d %d %.4f %.4f %.4f %s\n", s.calls, s.failures, s.p50_ms, s.p99_ms, s.max_ms,
              s.first_failure.c_str());
  return 0;
}

// Health probes over the window, in a child process (the default) or here.
class HealthProbe {
 public:
  HealthProbe(const std::string& address, double seconds) {
    if (absl::GetFlag(FLAGS_health_in_process)) {
      in_process_.emplace(address, HealthInterval(), HealthDeadline());
      return;
    }
    child_.emplace(std::vector<std::string>{
        "/proc/self/exe", absl::StrCat("--probe_only=", address),
        absl::StrCat("--seconds=", seconds),
        absl::StrCat("--health_interval_ms=", absl::GetFlag(FLAGS_health_interval_ms)),
        absl::StrCat("--health_deadline_ms=", absl::GetFlag(FLAGS_health_deadline_ms))});
  }

  // Waits for the probes to end; their figures (failures = -1 if the child
  // printed none).
  load::HealthProber::Stats Finish() {
    if (in_process_) {
      in_process_->Stop();
      return in_process_->stats();
    }
    load::HealthProber::Stats s;
    s.failures = -1;
    child_->Wait(HealthDeadline() + std::chrono::seconds(30));
    std::istringstream out(child_->Stdout());
    std::string tag;
    if (out >> tag >> s.calls >> s.failures >> s.p50_ms >> s.p99_ms >> s.max_ms && tag == "PROBE") {
      std::getline(out, s.first_failure);
      s.first_failure = std::string(absl::StripAsciiWhitespace(s.first_failure));
    } else {
      s.failures = -1;
      s.first_failure = "the probe child printed no result: " + child_->Stderr();
    }
    return s;
  }

 private:
  std::optional<load::HealthProber> in_process_;
  std::optional<testing::Child> child_;
};

struct RunConfig {
  int sessions, viewers, channels;
  int64_t particles;
  double rate_hz, session_rate, seconds;
  int snapshot_every;
  bool rotation_field;
  v1::Encoding encoding;
};

int Run(const RunConfig& config) {
  // --- The server ---
  std::optional<testing::EddydProcess> child;
  std::string address = absl::GetFlag(FLAGS_server);
  pid_t pid = absl::GetFlag(FLAGS_server_pid);
  if (address.empty()) {
    child.emplace(absl::GetFlag(FLAGS_eddyd), absl::GetFlag(FLAGS_eddyd_args),
                  absl::GetFlag(FLAGS_eddyd_wrapper));
    if (child->address().empty()) {
      std::fprintf(stderr, "eddy_load: eddyd did not start:\n%s\n", child->log().c_str());
      return 2;
    }
    address = child->address();
    pid = child->pid();
  }
  // Kills the child on every return below (EddydProcess's Child does).
  auto channels = load::MakeChannels(address, config.channels);
  auto control = v1::Sessions::NewStub(load::MakeChannels(address, 1)[0]);

  // --- Sessions ---
  std::vector<std::string> ids;
  for (int i = 0; i < config.sessions; ++i) {
    v1::CreateSessionRequest request;
    request.mutable_config()->set_particle_count(config.particles);
    request.mutable_config()->set_target_rate(config.session_rate);
    request.mutable_config()->set_snapshot_every(config.snapshot_every);
    request.mutable_config()->mutable_emitter()->set_seed(i + 1);
    if (config.rotation_field) {
      request.mutable_config()->mutable_field()->add_terms()->set_kind(v1::FIELD_KIND_ROTATION);
    }
    v1::Session session;
    const grpc::Status status =
        control->CreateSession(Context(kSetupDeadline).get(), request, &session);
    if (!status.ok()) {
      std::fprintf(stderr, "eddy_load: CreateSession: %s\n", status.error_message().c_str());
      return 2;
    }
    ids.push_back(session.id());
  }
  const load::ProcessUsage before_streams = load::ReadProcessUsage(pid);

  // --- Streams ---
  std::vector<int> viewers_per_session(config.sessions, config.viewers / config.sessions);
  for (int i = 0; i < config.viewers % config.sessions; ++i) ++viewers_per_session[i];
  v1::WatchSessionRequest watch;
  watch.set_max_rate_hz(config.rate_hz);
  watch.set_encoding(config.encoding);
  load::StreamFleet fleet(channels);
  const auto open_start = Clock::now();
  fleet.Open(ids, viewers_per_session, watch);
  if (!fleet.WaitAllReceiving(kSetupDeadline)) {
    const load::FleetCounters c = fleet.Counters();
    std::fprintf(stderr, "eddy_load: only %d of %d streams received a frame (%d ended)\n",
                 c.receiving, fleet.size(), c.done);
    if (child) std::fprintf(stderr, "%s\n", child->log().c_str());
    return 2;
  }
  const double open_seconds = std::chrono::duration<double>(Clock::now() - open_start).count();

  // --- The measured window ---
  const std::string load_before = LoadAverage();
  HealthProbe health(address, config.seconds);
  const std::vector<uint64_t> frames0 = fleet.FramesPerStream();
  const load::FleetCounters c0 = fleet.Counters();
  const std::vector<SessionReading> sessions0 = ReadSessions(control.get(), ids);
  const load::ProcessUsage u0 = load::ReadProcessUsage(pid);
  const std::map<std::string, load::ThreadTimes> threads0 = load::ThreadTimesByName(pid);
  const double self0 = load::SelfCpuSeconds();
  const auto t0 = Clock::now();

  int64_t rss_max_kb = u0.rss_kb;
  int threads_max = u0.threads;
  std::vector<double> min_measured(ids.size(), 1e300);
  const auto end = t0 + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(config.seconds));
  // One sample a second; bounded by the window's length.
  for (int tick = 1; Clock::now() < end && tick <= static_cast<int>(config.seconds) + 1; ++tick) {
    std::this_thread::sleep_until(std::min(end, t0 + std::chrono::seconds(tick)));
    const load::ProcessUsage u = load::ReadProcessUsage(pid);
    rss_max_kb = std::max(rss_max_kb, u.rss_kb);
    threads_max = std::max(threads_max, u.threads);
    const std::vector<SessionReading> now = ReadSessions(control.get(), ids);
    // measured_rate covers "the last few seconds": skip the first samples.
    const bool rate_settled = Clock::now() - t0 >= std::chrono::seconds(3);
    for (size_t i = 0; i < ids.size() && rate_settled; ++i) {
      if (now[i].ok) min_measured[i] = std::min(min_measured[i], now[i].measured_rate);
    }
    const load::FleetCounters c = fleet.Counters();
    std::fprintf(stderr, "  t=%4.1fs  frames %9llu  rss %6.1f MB  done %d\n",
                 std::chrono::duration<double>(Clock::now() - t0).count(),
                 static_cast<unsigned long long>(c.frames - c0.frames), u.rss_kb / 1024.0, c.done);
  }

  const auto t1 = Clock::now();
  const double self1 = load::SelfCpuSeconds();
  const load::ProcessUsage u1 = load::ReadProcessUsage(pid);
  const std::map<std::string, load::ThreadTimes> threads1 = load::ThreadTimesByName(pid);
  const std::vector<SessionReading> sessions1 = ReadSessions(control.get(), ids);
  const load::FleetCounters c1 = fleet.Counters();
  const std::vector<uint64_t> frames1 = fleet.FramesPerStream();
  const load::HealthProber::Stats probes = health.Finish();
  const std::string load_after = LoadAverage();
  const double wall = std::chrono::duration<double>(t1 - t0).count();

  fleet.CancelAll();
  const bool all_done = fleet.WaitAllDone(kSetupDeadline);
  const load::ProcessUsage u_end = load::ReadProcessUsage(pid);
  if (!all_done) {
    std::fprintf(stderr, "eddy_load: %d of %d streams did not end after cancel\n",
                 fleet.size() - fleet.Counters().done, fleet.size());
    return 2;
  }
  const load::FleetTotals totals = load::Summarize(fleet.Results());

  // --- Figures ---
  const double frames_window = static_cast<double>(c1.frames - c0.frames);
  const double skipped_window = static_cast<double>(c1.skipped - c0.skipped);
  const double bytes_window = static_cast<double>(c1.bytes - c0.bytes);
  uint64_t min_stream_frames = ~uint64_t{0};
  for (size_t i = 0; i < frames0.size(); ++i) {
    min_stream_frames = std::min(min_stream_frames, frames1[i] - frames0[i]);
  }
  const double publish_hz = config.session_rate / config.snapshot_every;
  double rate_min = 1e300, rate_sum = 0, measured_min = 1e300, published_sum = 0;
  int rate_n = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!sessions0[i].ok || !sessions1[i].ok) continue;
    const double dt = std::chrono::duration<double>(sessions1[i].at - sessions0[i].at).count();
    const double rate = (sessions1[i].step - sessions0[i].step) / dt;
    rate_min = std::min(rate_min, rate);
    rate_sum += rate;
    published_sum += (sessions1[i].published - sessions0[i].published) / dt;
    ++rate_n;
    measured_min = std::min(measured_min, min_measured[i]);
  }
  const double rate_mean = rate_n > 0 ? rate_sum / rate_n : 0;
  // Snapshots a session published per second: at most the fastest viewer's
  // rate (the session does not encode what no viewer may receive).
  const double published_hz = rate_n > 0 ? published_sum / rate_n : 0;
  // A stream's share of its session's publications.
  const double delivered =
      published_hz > 0 ? frames_window / wall / fleet.size() / published_hz : 0;
  // Server threads by name over the window, busiest first: cores running,
  // and cores' worth of time spent runnable but waiting for a CPU.
  struct ThreadUse {
    double running, waiting;
    int threads;
    std::string name;
  };
  std::vector<ThreadUse> thread_use;
  for (const auto& [name, t] : threads1) {
    const auto before = threads0.find(name);
    const load::ThreadTimes t0 = before == threads0.end() ? load::ThreadTimes{} : before->second;
    thread_use.push_back(
        {(t.running - t0.running) / wall, (t.waiting - t0.waiting) / wall, t.threads, name});
  }
  std::sort(thread_use.begin(), thread_use.end(),
            [](const ThreadUse& a, const ThreadUse& b) { return a.running > b.running; });
  std::string threads_text, threads_json;
  for (const ThreadUse& t : thread_use) {
    if (t.running < 0.005 && t.waiting < 0.005) continue;
    absl::StrAppend(&threads_text, threads_text.empty() ? "" : "\n                  ",
                    absl::StrFormat("%-16s x%-2d running %.2f, waiting for a CPU %.2f", t.name,
                                    t.threads, t.running, t.waiting));
    absl::StrAppend(
        &threads_json, threads_json.empty() ? "" : ",",
        absl::StrFormat("\"%s\":[%d,%.3f,%.3f]", t.name, t.threads, t.running, t.waiting));
  }
  if (rate_n == 0) rate_min = 0;
  if (measured_min > 1e299) measured_min = 0;
  const double server_cores = (u1.cpu_seconds - u0.cpu_seconds) / wall;
  const double client_cores = (self1 - self0) / wall;
  const bool correct = totals.ok == totals.streams && probes.failures == 0;
  const char* probe_where = absl::GetFlag(FLAGS_health_in_process) ? "in-process" : "child";
  const bool health_target = probes.p99_ms <= absl::GetFlag(FLAGS_health_p99_target_ms);
  const bool rate_target =
      rate_min >= config.session_rate * (1 - absl::GetFlag(FLAGS_rate_tolerance));

  std::printf(
      "eddy_load: %d sessions x %d particles (%s) at %.0f steps/s, %d streams at %.0f Hz over %d "
      "channels, %.1f s window (all streams open after %.2f s)\n",
      config.sessions, static_cast<int>(config.particles),
      config.rotation_field ? "rotation field" : "curl noise, rk4", config.session_rate,
      fleet.size(), config.rate_hz, config.channels, wall, open_seconds);
  std::printf("  load average    %s before, %s after (%u cores)\n", load_before.c_str(),
              load_after.c_str(), std::thread::hardware_concurrency());
  std::printf(
      "  streams ok      %d / %d  (no frame %d, out of order %d, malformed %d, ended by "
      "server %d%s%s)\n",
      totals.ok, totals.streams, totals.without_frames, totals.with_order_violations,
      totals.malformed, totals.ended_by_server, totals.first_server_end.empty() ? "" : ": ",
      totals.first_server_end.c_str());
  std::printf(
      "  frames          %.0f/s total, %.2f/s per stream (max %.0f), min %llu in the "
      "window; %.1f MB/s\n",
      frames_window / wall, frames_window / wall / fleet.size(),
      std::min(config.rate_hz, publish_hz), static_cast<unsigned long long>(min_stream_frames),
      bytes_window / wall / 1e6);
  std::printf("  published       %.2f snapshots/s per session; a stream received %.1f%% of them\n",
              published_hz, 100 * delivered);
  std::printf(
      "  skipped         %.1f%% of what streams could have received (Snapshot.skipped: "
      "replaced while pending or held above the rate)\n",
      100 * skipped_window / std::max(1.0, frames_window + skipped_window));
  std::printf(
      "  health          %d calls (%s), %d failed, p50 %.2f ms, p99 %.2f ms, max %.2f ms  "
      "[target p99 <= %.0f ms: %s]%s%s\n",
      probes.calls, probe_where, probes.failures, probes.p50_ms, probes.p99_ms, probes.max_ms,
      absl::GetFlag(FLAGS_health_p99_target_ms), health_target ? "met" : "MISSED",
      probes.first_failure.empty() ? "" : "; first failure: ", probes.first_failure.c_str());
  std::printf(
      "  step rate       min %.2f, mean %.2f steps/s (target %.0f); measured_rate min "
      "%.2f  [target within %.0f%%: %s]\n",
      rate_min, rate_mean, config.session_rate, measured_min,
      100 * absl::GetFlag(FLAGS_rate_tolerance), rate_target ? "met" : "MISSED");
  std::printf(
      "  server RSS      %.1f MB before streams, %.1f MB at window start, max %.1f MB "
      "sampled, VmHWM %.1f MB; %d threads max\n",
      before_streams.rss_kb / 1024.0, u0.rss_kb / 1024.0, rss_max_kb / 1024.0,
      u_end.hwm_kb / 1024.0, threads_max);
  std::printf("  CPU             server %.2f cores, client %.2f cores\n", server_cores,
              client_cores);
  std::printf("  server threads  (cores, by name)\n                  %s\n", threads_text.c_str());
  std::printf(
      "JSON "
      "{\"sessions\":%d,\"particles\":%lld,\"field\":\"%s\",\"session_rate\":%.1f,\"streams\":%d,"
      "\"rate_hz\":%.1f,\"channels\":%d,\"window_s\":%.2f,\"open_s\":%.3f,"
      "\"load_before\":\"%s\",\"load_after\":\"%s\","
      "\"streams_ok\":%d,\"ended_by_server\":%d,\"order_violations\":%d,"
      "\"frames_per_s\":%.1f,\"frames_per_s_per_stream\":%.3f,\"min_stream_frames\":%llu,"
      "\"mb_per_s\":%.2f,\"published_hz\":%.2f,\"skipped_pct\":%.2f,"
      "\"health_probe\":\"%s\",\"health_calls\":%d,\"health_failures\":%d,\"health_p50_ms\":%.3f,"
      "\"health_p99_ms\":%.3f,\"health_max_ms\":%.3f,"
      "\"step_rate_min\":%.3f,\"step_rate_mean\":%.3f,\"measured_rate_min\":%.3f,"
      "\"rss_before_streams_mb\":%.1f,\"rss_start_mb\":%.1f,\"rss_max_mb\":%.1f,"
      "\"rss_hwm_mb\":%.1f,\"server_threads_max\":%d,"
      "\"server_cores\":%.3f,\"client_cores\":%.3f,\"server_threads\":{%s},"
      "\"correct\":%s}\n",
      config.sessions, static_cast<long long>(config.particles),
      config.rotation_field ? "rotation" : "curl", config.session_rate, fleet.size(),
      config.rate_hz, config.channels, wall, open_seconds, load_before.c_str(), load_after.c_str(),
      totals.ok, totals.ended_by_server, totals.with_order_violations, frames_window / wall,
      frames_window / wall / fleet.size(), static_cast<unsigned long long>(min_stream_frames),
      bytes_window / wall / 1e6, published_hz,
      100 * skipped_window / std::max(1.0, frames_window + skipped_window), probe_where,
      probes.calls, probes.failures, probes.p50_ms, probes.p99_ms, probes.max_ms, rate_min,
      rate_mean, measured_min, before_streams.rss_kb / 1024.0, u0.rss_kb / 1024.0,
      rss_max_kb / 1024.0, u_end.hwm_kb / 1024.0, threads_max, server_cores, client_cores,
      threads_json.c_str(), correct ? "true" : "false");
  std::fflush(stdout);
  return correct ? 0 : 1;
}

}  // namespace
}  // namespace eddy

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "Many WatchSession streams on one eddyd: order, health latency, RSS, step rate.\n"
      "Usage: eddy_load [--sessions=16] [--viewers=1000] [--particles=256] [--seconds=20] ...");
  absl::ParseCommandLine(argc, argv);
  if (!absl::GetFlag(FLAGS_probe_only).empty()) {
    return eddy::RunProbe(absl::GetFlag(FLAGS_probe_only), absl::GetFlag(FLAGS_seconds));
  }
  eddy::RunConfig config;
  config.sessions = absl::GetFlag(FLAGS_sessions);
  config.viewers = absl::GetFlag(FLAGS_viewers);
  config.channels = absl::GetFlag(FLAGS_channels);
  config.particles = absl::GetFlag(FLAGS_particles);
  config.rate_hz = absl::GetFlag(FLAGS_rate_hz);
  config.session_rate = absl::GetFlag(FLAGS_session_rate);
  config.seconds = absl::GetFlag(FLAGS_seconds);
  config.snapshot_every = absl::GetFlag(FLAGS_snapshot_every);
  const std::string field = absl::GetFlag(FLAGS_field);
  if (field != "curl" && field != "rotation") {
    std::fprintf(stderr, "eddy_load: --field must be curl or rotation\n");
    return 2;
  }
  config.rotation_field = field == "rotation";
  const std::string encoding = absl::GetFlag(FLAGS_encoding);
  if (encoding != "float32" && encoding != "quantized16") {
    std::fprintf(stderr, "eddy_load: --encoding must be float32 or quantized16\n");
    return 2;
  }
  config.encoding =
      encoding == "float32" ? eddy::v1::ENCODING_FLOAT32 : eddy::v1::ENCODING_QUANTIZED16;
  if (config.sessions < 1 || config.viewers < config.sessions || config.channels < 1 ||
      config.seconds <= 0 || config.seconds > 3600 || config.snapshot_every < 1) {
    std::fprintf(stderr,
                 "eddy_load: need --sessions >= 1, --viewers >= --sessions, --channels >= 1, "
                 "0 < --seconds <= 3600, --snapshot_every >= 1\n");
    return 2;
  }
  return eddy::Run(config);
}
