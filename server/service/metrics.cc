#include "server/service/metrics.h"

#include <dirent.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <sstream>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "eddy/v1/fields.grpc.pb.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "eddy/v1/studies.grpc.pb.h"
#include "google/protobuf/descriptor.h"
#include "grpcpp/grpcpp.h"
#include "prometheus/collectable.h"
#include "prometheus/counter.h"
#include "prometheus/exposer.h"
#include "prometheus/family.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"
#include "prometheus/text_serializer.h"

namespace eddy::service {
namespace {

using prometheus::ClientMetric;
using prometheus::MetricFamily;
using prometheus::MetricType;

// RPC latency buckets, in seconds: from a cached unary call (~100 µs) to a
// long study or a viewer's stream (minutes).
const std::vector<double>& DurationBuckets() {
  static const auto* const buckets = new std::vector<double>{
      0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
      0.25,   0.5,     1,      2.5,   5,      10,    30,   60,    300,  1800};
  return *buckets;
}

// The methods eddyd serves, by full name ("/eddy.v1.Sessions/ListSessions"):
// eddy's from their descriptors, plus the health and reflection services'.
struct Method {
  std::string service;  // "eddy.v1.Sessions"
  std::string name;     // "ListSessions"
};

std::vector<Method> ServedMethods() {
  std::vector<Method> methods;
  for (const char* name : {v1::Sessions::service_full_name(), v1::Fields::service_full_name(),
                           v1::Studies::service_full_name()}) {
    const google::protobuf::ServiceDescriptor* service =
        google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(name);
    if (service == nullptr) continue;  // not linked: cannot happen in eddyd
    for (int i = 0; i < service->method_count(); ++i) {
      methods.push_back({service->full_name(), service->method(i)->name()});
    }
  }
  methods.push_back({"grpc.health.v1.Health", "Check"});
  methods.push_back({"grpc.health.v1.Health", "Watch"});
  methods.push_back({"grpc.reflection.v1alpha.ServerReflection", "ServerReflectionInfo"});
  methods.push_back({"unknown", "unknown"});  // last: anything else
  return methods;
}

std::string CodeName(grpc::StatusCode code) {
  const std::string name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
  return name.empty() ? "UNKNOWN" : name;
}

ClientMetric Sample(double value, std::vector<ClientMetric::Label> labels = {}) {
  ClientMetric m;
  m.label = std::move(labels);
  m.counter.value = value;  // the serializer reads the member of the family's type
  m.gauge.value = value;
  return m;
}

MetricFamily Family(std::string name, std::string help, MetricType type,
                    std::vector<ClientMetric> samples) {
  MetricFamily f;
  f.name = std::move(name);
  f.help = std::move(help);
  f.type = type;
  f.metric = std::move(samples);
  return f;
}

MetricFamily Counter(std::string name, std::string help, double value) {
  return Family(std::move(name), std::move(help), MetricType::Counter, {Sample(value)});
}

MetricFamily Gauge(std::string name, std::string help, double value) {
  return Family(std::move(name), std::move(help), MetricType::Gauge, {Sample(value)});
}

// The standard process_* metrics (as Prometheus' client libraries export
// them), from /proc/self. Missing files (not Linux) give no samples.
void AppendProcessMetrics(std::vector<MetricFamily>* out) {
  std::ifstream stat_file("/proc/self/stat");
  std::string stat((std::istreambuf_iterator<char>(stat_file)), std::istreambuf_iterator<char>());
  // Fields after the command, which is in parentheses and may hold spaces.
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return;
  const std::vector<std::string> f =
      absl::StrSplit(absl::string_view(stat).substr(close + 2), ' ', absl::SkipEmpty());
  // f[0] is field 3 (state): field N is f[N - 3].
  auto field = [&f](size_t n) {
    double v = 0;
    if (n - 3 < f.size()) (void)absl::SimpleAtod(f[n - 3], &v);
    return v;
  };
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double page = static_cast<double>(sysconf(_SC_PAGESIZE));
  double boot_time = 0;
  std::ifstream proc_stat("/proc/stat");
  for (std::string line; std::getline(proc_stat, line);) {
    if (absl::StartsWith(line, "btime ")) (void)absl::SimpleAtod(line.substr(6), &boot_time);
  }
  out->push_back(Counter("process_cpu_seconds_total", "User and system CPU time spent, seconds.",
                         (field(14) + field(15)) / ticks));
  out->push_back(Gauge("process_resident_memory_bytes", "Resident memory size, bytes.",
                       field(24) * page));
  out->push_back(Gauge("process_virtual_memory_bytes", "Virtual memory size, bytes.", field(23)));
  out->push_back(Gauge("process_start_time_seconds",
                       "Start time of the process since the Unix epoch, seconds.",
                       boot_time + field(22) / ticks));
  out->push_back(Gauge("process_threads", "Threads of the process.", field(20)));
  int fds = 0;
  if (DIR* dir = opendir("/proc/self/fd")) {
    while (dirent* e = readdir(dir)) {
      if (e->d_name[0] != '.') ++fds;
    }
    closedir(dir);
    out->push_back(Gauge("process_open_fds", "Open file descriptors.", fds - 1));  // not the DIR's
  }
  rlimit limit;
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0) {
    out->push_back(Gauge("process_max_fds", "Most open file descriptors allowed.",
                         static_cast<double>(limit.rlim_cur)));
  }
}

}  // namespace

// Shared by the exposer's handler (a collectable, held weakly), the
// interceptors and Metrics.
class MetricsState : public prometheus::Collectable {
 public:
  MetricsState(SessionManager* manager, const BuildInfo& info)
      : manager_(manager), info_(info), registry_(std::make_shared<prometheus::Registry>()) {
    auto& handled = prometheus::BuildCounter()
                        .Name("eddy_rpc_handled_total")
                        .Help("RPCs completed, by method and gRPC status code.")
                        .Register(*registry_);
    auto& duration = prometheus::BuildHistogram()
                         .Name("eddy_rpc_duration_seconds")
                         .Help("Time from an RPC's start to its status (a stream's whole "
                               "life), seconds.")
                         .Register(*registry_);
    auto& in_flight = prometheus::BuildGauge()
                          .Name("eddy_rpc_in_flight")
                          .Help("RPCs under way (open streams included), by method.")
                          .Register(*registry_);
    handled_ = &handled;
    for (const Method& m : ServedMethods()) {
      MethodMetrics mm;
      mm.labels = {{"service", m.service}, {"method", m.name}};
      mm.duration = &duration.Add(mm.labels, DurationBuckets());
      mm.in_flight = &in_flight.Add(mm.labels);
      // OK is there from the start, so rate() sees a method's first calls.
      handled.Add({{"service", m.service}, {"method", m.name}, {"code", "OK"}});
      methods_.emplace(absl::StrCat("/", m.service, "/", m.name), std::move(mm));
    }
  }

  struct MethodMetrics {
    prometheus::Labels labels;
    prometheus::Histogram* duration = nullptr;
    prometheus::Gauge* in_flight = nullptr;
  };

  const MethodMetrics& ForMethod(const char* full_name) const {
    auto it = methods_.find(full_name == nullptr ? "" : full_name);
    return it != methods_.end() ? it->second : methods_.at("/unknown/unknown");
  }

  void Handled(const MethodMetrics& m, grpc::StatusCode code, double seconds) {
    prometheus::Labels labels = m.labels;
    labels["code"] = CodeName(code);
    handled_->Add(labels).Increment();  // the family's lookup is thread-safe
    m.duration->Observe(seconds);
  }

  std::vector<MetricFamily> Collect() const override {
    std::vector<MetricFamily> out = registry_->Collect();
    AppendServiceMetrics(&out);
    AppendProcessMetrics(&out);
    return out;
  }

  const std::shared_ptr<prometheus::Registry>& registry() const { return registry_; }

  // Serves until Stop. False (with *error) if `listen` cannot be bound.
  bool Serve(const std::string& listen, std::shared_ptr<MetricsState> self, std::string* error,
             int* port) {
    try {
      // One thread answers scrapes (a scrape reads the sessions, briefly).
      exposer_ = std::make_unique<prometheus::Exposer>(listen, 1);
    } catch (const std::exception& e) {
      *error = e.what();
      return false;
    }
    exposer_->RegisterCollectable(self);
    const std::vector<int> ports = exposer_->GetListeningPorts();
    *port = ports.empty() ? 0 : ports.front();
    return true;
  }

  void Stop() {
    std::lock_guard<std::mutex> lock(stop_mu_);
    exposer_.reset();  // joins its threads
  }

 private:
  void AppendServiceMetrics(std::vector<MetricFamily>* out) const;

  SessionManager* const manager_;
  const BuildInfo info_;
  const std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>* handled_ = nullptr;
  std::map<std::string, MethodMetrics, std::less<>> methods_;  // by full name
  std::mutex stop_mu_;
  std::unique_ptr<prometheus::Exposer> exposer_;
};

void MetricsState::AppendServiceMetrics(std::vector<MetricFamily>* out) const {
  // ServiceStats' counters: one row each (name, help, field, unit scale).
  struct CounterRow {
    const char* name;
    const char* help;
    ServiceStats::Counter ServiceStats::*field;
    double scale;
  };
  static constexpr CounterRow kCounters[] = {
      {"eddy_steps_total", "Simulation steps taken over all sessions.", &ServiceStats::steps, 1},
      {"eddy_particle_steps_total",
       "Particle steps taken (each step counts its particles); its rate is particle-steps per "
       "second.",
       &ServiceStats::particle_steps, 1},
      {"eddy_worker_busy_seconds_total",
       "Time the simulation workers spent stepping (and publishing), seconds; its rate divided "
       "by eddy_workers is their utilisation.",
       &ServiceStats::worker_busy_ns, 1e-9},
      {"eddy_snapshots_published_total",
       "Snapshots made for viewers (one per publication, whatever the viewer count).",
       &ServiceStats::snapshots_published, 1},
      {"eddy_snapshots_sent_total", "Snapshots a viewer's stream took whole (each viewer counts).",
       &ServiceStats::snapshots_sent, 1},
      {"eddy_snapshots_skipped_total",
       "Snapshots viewers missed because a newer one replaced them (slow viewers, or rates below "
       "the session's).",
       &ServiceStats::snapshots_skipped, 1},
      {"eddy_stream_messages_sent_total",
       "WatchSession messages written (a chunked snapshot counts each chunk).",
       &ServiceStats::messages_sent, 1},
      {"eddy_stream_sent_bytes_total",
       "Bytes of WatchSession messages written, before gRPC's framing.", &ServiceStats::bytes_sent,
       1},
      {"eddy_streams_opened_total", "WatchSession streams accepted.",
       &ServiceStats::streams_opened, 1},
      {"eddy_streams_refused_total",
       "WatchSession streams refused at --max_viewers or --max_total_viewers.",
       &ServiceStats::streams_refused, 1},
      {"eddy_checkpoints_written_total", "Session checkpoints written.",
       &ServiceStats::checkpoints_written, 1},
      {"eddy_checkpoint_failures_total",
       "Session checkpoint writes that failed (the previous one stays).",
       &ServiceStats::checkpoint_failures, 1},
      {"eddy_checkpoint_written_bytes_total", "Bytes of checkpoints written.",
       &ServiceStats::checkpoint_bytes, 1},
  };
  const ServiceStats& stats = manager_->stats();
  for (const CounterRow& c : kCounters) {
    out->push_back(
        Counter(c.name, c.help, static_cast<double>(ServiceStats::Read(stats.*c.field)) * c.scale));
  }
  out->push_back(Gauge("eddy_workers", "Simulation worker threads.", manager_->workers()));

  // What is true now.
  std::map<v1::RunState, int> by_state;
  for (int st = v1::RunState_MIN; st <= v1::RunState_MAX; ++st) {
    if (v1::RunState_IsValid(st) && st != v1::RUN_STATE_UNSPECIFIED) {
      by_state[static_cast<v1::RunState>(st)] = 0;
    }
  }
  double particles = 0, behind = 0, viewers = 0, durable = 0;
  int behind_sessions = 0, backed_off = 0;
  double unsaved_age = 0;
  const absl::Time now = absl::Now();
  for (const SessionGauges& g : manager_->Gauges()) {
    ++by_state[g.run_state];
    particles += static_cast<double>(g.particles);
    viewers += g.viewers;
    // A step's worth of lag is the pace's normal jitter; more is behind.
    if (g.steps_behind > 1) ++behind_sessions;
    behind += g.steps_behind;
    if (g.publish_backoff > 1) ++backed_off;
    if (g.durable) ++durable;
    if (g.unsaved && g.last_checkpoint != absl::InfinitePast()) {
      unsaved_age = std::max(unsaved_age, absl::ToDoubleSeconds(now - g.last_checkpoint));
    }
  }
  std::vector<ClientMetric> states;
  for (const auto& [state, count] : by_state) {
    std::string name = v1::RunState_Name(state);  // "RUN_STATE_RUNNING" -> "running"
    if (absl::StartsWith(name, "RUN_STATE_")) name = name.substr(10);
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    states.push_back(Sample(count, {{"state", name}}));
  }
  out->push_back(Family("eddy_sessions", "Sessions hosted, by run state.", MetricType::Gauge,
                        std::move(states)));
  out->push_back(Gauge("eddy_particles", "Particles hosted over all sessions.", particles));
  out->push_back(Gauge("eddy_viewers", "Open WatchSession streams over all sessions.", viewers));
  out->push_back(Gauge("eddy_steps_behind_target",
                       "Steps the running sessions are behind their target_rate's schedule, "
                       "summed.",
                       behind));
  out->push_back(Gauge("eddy_sessions_behind_target",
                       "Running sessions more than a step behind their target_rate.",
                       behind_sessions));
  out->push_back(Gauge("eddy_sessions_publish_backed_off",
                       "Sessions publishing at a fraction of their viewers' rate because they "
                       "are behind (Session.publish_backoff > 1).",
                       backed_off));
  out->push_back(Gauge("eddy_durable_sessions", "Sessions kept in --state_dir.", durable));
  out->push_back(Gauge("eddy_checkpoint_age_seconds",
                       "Age of the last checkpoint of the session whose unsaved changes are "
                       "oldest, seconds (0: every durable session is saved); the most work a "
                       "crash would lose.",
                       unsaved_age));
  const ServerLimits& limits = manager_->limits();
  out->push_back(Family(
      "eddy_limit", "eddyd's configured limits (--max_*), by name.", MetricType::Gauge,
      {Sample(limits.max_sessions, {{"limit", "max_sessions"}}),
       Sample(static_cast<double>(limits.max_particles), {{"limit", "max_particles"}}),
       Sample(limits.max_viewers, {{"limit", "max_viewers"}}),
       Sample(limits.max_total_viewers, {{"limit", "max_total_viewers"}}),
       Sample(static_cast<double>(limits.max_samples), {{"limit", "max_samples"}}),
       Sample(limits.max_message_bytes, {{"limit", "max_message_bytes"}})}));
  out->push_back(Family("eddy_build_info",
                        "Always 1; the labels say which eddyd this is and what it runs on.",
                        MetricType::Gauge,
                        {Sample(1, {{"version", info_.version},
                                    {"simd_target", info_.simd_target},
                                    {"grpc_version", grpc::Version()}})}));
}

namespace {

// Lives as long as its call (see call_tracker.cc).
class MetricsInterceptor : public grpc::experimental::Interceptor {
 public:
  MetricsInterceptor(MetricsState* state, const MetricsState::MethodMetrics* method)
      : state_(state), method_(method), start_(std::chrono::steady_clock::now()) {
    method_->in_flight->Increment();
  }
  ~MetricsInterceptor() override {
    // A call that ends without a status sent (the client cancelled, the
    // server shut down) is counted as CANCELLED.
    if (!status_sent_) Record(grpc::StatusCode::CANCELLED);
    method_->in_flight->Decrement();
  }

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      status_sent_ = true;
      Record(methods->GetSendStatus().error_code());
    }
    methods->Proceed();
  }

 private:
  void Record(grpc::StatusCode code) {
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start_;
    state_->Handled(*method_, code, elapsed.count());
  }

  MetricsState* const state_;
  const MetricsState::MethodMetrics* const method_;
  const std::chrono::steady_clock::time_point start_;
  bool status_sent_ = false;
};

class MetricsInterceptorFactory : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit MetricsInterceptorFactory(std::shared_ptr<MetricsState> state)
      : state_(std::move(state)) {}

  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new MetricsInterceptor(state_.get(), &state_->ForMethod(info->method()));
  }

 private:
  const std::shared_ptr<MetricsState> state_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<Metrics>> Metrics::Create(SessionManager* manager,
                                                         const std::string& listen,
                                                         const BuildInfo& info) {
  const size_t colon = listen.rfind(':');
  int port = 0;
  if (colon == std::string::npos || colon == 0 ||
      !absl::SimpleAtoi(listen.substr(colon + 1), &port) || port < 0 || port > 65535) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--metrics_listen '", listen, "' is not HOST:PORT (e.g. 0.0.0.0:9464 or [::1]:9464)"));
  }
  std::unique_ptr<Metrics> metrics(new Metrics());
  metrics->state_ = std::make_shared<MetricsState>(manager, info);
  std::string error;
  if (!metrics->state_->Serve(listen, metrics->state_, &error, &metrics->port_)) {
    return absl::UnavailableError(
        absl::StrCat("cannot serve metrics on ", listen, ": ", error));
  }
  return metrics;
}

Metrics::~Metrics() { Stop(); }

void Metrics::Stop() {
  if (state_ != nullptr) state_->Stop();
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>
Metrics::InterceptorFactory() {
  return std::make_unique<MetricsInterceptorFactory>(state_);
}

std::string Metrics::Scrape() const {
  return prometheus::TextSerializer().Serialize(state_->Collect());
}

}  // namespace eddy::service
