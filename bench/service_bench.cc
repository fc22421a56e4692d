// Service benchmarks: an in-process eddyd (EddyServer on 127.0.0.1:0) driven
// over a real loopback channel.
//
//   BM_RawStreamSameSize / BM_StreamSnapshots100k
//       One viewer reading a 100k-particle float32 snapshot stream (raw
//       ByteBuffers, no client-side parse) vs a minimal callback generic
//       gRPC service streaming pre-built messages of the same size and the
//       same shape ([small header slice][shared body slice]) as fast as the
//       client reads. items_per_second = messages/s; bytes_per_second.
//       Target: snapshots >= 0.8 x raw (counter `vs_raw`).
//   BM_StreamVsRawPaired
//       Both streams open at once, measured in alternating windows (robust
//       to load from other processes); counter `vs_raw`.
//   BM_StreamSessionFixedCost/encode:0, /encode:1
//       That session's step, and its publication copy + encode, in-process
//       (no network): the per-snapshot work the raw stream does not do.
//   BM_FanOutCpuPerSnapshot/1, /8
//       Server process CPU (CLOCK_PROCESS_CPUTIME_ID) per published snapshot
//       with 1 or 8 viewers of one session. The viewers run in a child
//       process (this binary in --viewer mode, started with posix_spawn) so
//       their CPU is not counted. Target: /8 <= 1.5 x /1 (counter `vs_1`).
//   BM_FanOutVsRaw/1, /8
//       The same server CPU per snapshot against the honest peer: a raw
//       callback gRPC service fanning the same pre-encoded bytes at the
//       same rate to as many streams (latest wins, no simulation), measured
//       in alternating windows. Target: /8 vs_raw <= 1.1.
//   BM_SnapshotEncodingCost/0, /1, /2
//       Bytes and server CPU per snapshot of a 100k-particle curl-noise
//       session for float32, quantized16 and quantized16 + gzip.
//   BM_SessionStepInProcess / BM_SessionStepThroughServer
//       The same 20k-particle curl-noise RK4 session stepped by
//       Simulation::Step vs StepSession over loopback (EddyServer workers =
//       1). items_per_second = steps/s. Target: server >= 0.9 x in-process
//       (counter `vs_in_process`).
//   BM_SchedulerPacedSessionBesideBusyOnes
//       One worker; two sessions running as fast as possible and one paced
//       at 50 Hz, measured in one-second windows. Target: the paced one
//       keeps >= 0.95 x its rate (counter `vs_target`); the two busy ones
//       share the rest equally (counter `busy_share`, ~1). The tests assert
//       only the load-proof parts (shares in steps, the pace as a ceiling).
//
//   ./build/bench/eddy_service_bench --benchmark_min_time=1
//
// A summary line per target is printed after the run.

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "benchmark/benchmark.h"
#include "zlib.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/generic/async_generic_service.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/support/sync_stream.h"
#include "server/service/convert_sessions.h"
#include "server/service/server.h"
#include "server/service/snapshot.h"
#include "server/sim/simulation.h"

extern char** environ;

namespace eddy::service {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kStreamParticles = 100'000;
constexpr int kStepParticles = 20'000;
constexpr int kStepsPerCall = 4;
constexpr double kFanOutRateHz = 30;  // published snapshots/s in the fan-out runs
constexpr double kPacedRateHz = 50;   // the paced session beside busy ones

const char* g_argv0 = nullptr;
// Results kept for the ratios: every run of each benchmark (with
// --benchmark_repetitions the summary uses medians).
std::map<std::string, std::vector<double>> g_results;

double Median(const std::string& key) {
  auto it = g_results.find(key);
  if (it == g_results.end() || it->second.empty()) return 0;
  std::vector<double> v = it->second;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

double Last(const std::string& key) {
  auto it = g_results.find(key);
  return it == g_results.end() || it->second.empty() ? 0 : it->second.back();
}

// ---------------------------------------------------------------------------
// Client helpers

std::shared_ptr<grpc::Channel> NewChannel(const std::string& target, int tag) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetInt("grpc.use_local_subchannel_pool", 1);
  args.SetString("bench-connection", absl::StrCat(tag));  // its own HTTP/2 connection
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
}

grpc::ByteBuffer Serialized(const google::protobuf::MessageLite& m) {
  const std::string bytes = m.SerializeAsString();
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

// A server-streaming call read as raw ByteBuffers (no parse on the client).
std::unique_ptr<grpc::ClientReader<grpc::ByteBuffer>> RawStream(grpc::Channel* channel,
                                                                const char* method,
                                                                grpc::ClientContext* context,
                                                                const grpc::ByteBuffer& request) {
  const grpc::internal::RpcMethod rpc(method, grpc::internal::RpcMethod::SERVER_STREAMING);
  return std::unique_ptr<grpc::ClientReader<grpc::ByteBuffer>>(
      grpc::internal::ClientReaderFactory<grpc::ByteBuffer>::Create(channel, rpc, context,
                                                                    request));
}

constexpr char kWatchMethod[] = "/eddy.v1.Sessions/WatchSession";
constexpr char kRawMethod[] = "/bench.Raw/Stream";

grpc::ByteBuffer WatchRequest(const std::string& id) {
  v1::WatchSessionRequest w;
  w.set_id(id);
  w.set_max_rate_hz(1000);  // the API's maximum
  return Serialized(w);
}

double ProcessCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

double ProcessMinorFaults() {
  rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_minflt);
}

double ProcessUserSeconds() {
  rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6;
}

double ProcessSysSeconds() {
  rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
}

// ---------------------------------------------------------------------------
// The in-process eddyd

std::unique_ptr<EddyServer> StartEddy(int workers) {
  EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.workers = workers;
  auto started = EddyServer::Start(options);
  if (!started.ok()) {
    std::fprintf(stderr, "EddyServer::Start: %s\n", started.status().ToString().c_str());
    std::abort();
  }
  return std::move(started).value();
}

std::string CreateSession(EddyServer& server, const v1::SessionConfig& config) {
  auto created = server.sessions().Create(config);
  if (!created.ok()) {
    std::fprintf(stderr, "Create: %s\n", created.status().ToString().c_str());
    std::abort();
  }
  return created->id();
}

v1::Session GetSession(EddyServer& server, const std::string& id) {
  auto s = server.sessions().Get(id);
  if (!s.ok()) std::abort();
  return *s;
}

// Sets a session's run state (at kFanOutRateHz when running), in-process.
void SetRunState(EddyServer& server, const std::string& id, v1::RunState run_state) {
  v1::UpdateSessionRequest u;
  u.set_id(id);
  u.set_run_state(run_state);
  u.set_target_rate(kFanOutRateHz);
  if (!server.sessions().Update(u).ok()) std::abort();
}

// 100k tracers in a uniform flow, forward Euler, publishing every step: the
// cheapest possible step, so that the snapshot path dominates.
v1::SessionConfig StreamConfig(v1::RunState run_state, double target_rate) {
  v1::SessionConfig c;
  c.set_particle_count(kStreamParticles);
  v1::FieldTerm* t = c.mutable_field()->add_terms();
  t->set_kind(v1::FIELD_KIND_UNIFORM);
  t->mutable_velocity()->set_x(0.1);
  t->mutable_velocity()->set_y(0.05);
  c.set_integrator(v1::INTEGRATOR_EULER);
  c.set_snapshot_every(1);
  c.set_run_state(run_state);
  if (run_state == v1::RUN_STATE_RUNNING) c.set_target_rate(target_rate);
  return c;
}

// ---------------------------------------------------------------------------
// The raw reference: a callback generic service that streams pre-built
// messages as fast as the client reads them.

// A message of the size and shape of one viewer's snapshot of a
// kStreamParticles session: the real encoder's body, shared.
grpc::Slice SnapshotSizedBody() {
  Frame f;
  f.session_id = "s-000000000000";
  f.sequence = 1;
  f.step = 1;
  f.time = 0.01;
  f.total_particles = kStreamParticles;
  f.bounds_min = {-2, -2, -2};
  f.bounds_max = {2, 2, 2};
  f.positions.assign(3 * kStreamParticles, 0.5f);
  const EncodingKey key;
  EncodeBody(key, &f);
  return grpc::Slice(f.bodies.at(key).at(0).Flatten());
}

class RawStreamReactor final : public grpc::ServerGenericBidiReactor {
 public:
  explicit RawStreamReactor(const grpc::Slice& body) : body_(body) { StartRead(&request_); }

  void OnReadDone(bool ok) override {
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "no request"));
      return;
    }
    WriteNext();
  }
  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "write failed"));
      return;
    }
    WriteNext();
  }
  void OnDone() override { delete this; }

 private:
  void WriteNext() {
    // Same per-message work as a viewer: a fresh header slice + the shared body.
    v1::Snapshot header;
    header.set_skipped(++sent_ & 1);
    const grpc::Slice slices[2] = {grpc::Slice(header.SerializeAsString()), body_};
    buffer_ = grpc::ByteBuffer(slices, 2);
    StartWrite(&buffer_);
  }

  const grpc::Slice body_;
  grpc::ByteBuffer request_;
  grpc::ByteBuffer buffer_;
  uint64_t sent_ = 0;
};

class RawStreamService final : public grpc::CallbackGenericService {
 public:
  RawStreamService() : body_(SnapshotSizedBody()) {}
  grpc::ServerGenericBidiReactor* CreateReactor(grpc::GenericCallbackServerContext*) override {
    return new RawStreamReactor(body_);
  }

 private:
  const grpc::Slice body_;
};

// Reads one stream until the benchmark is done; the shared measuring loop.
void ReadLoop(benchmark::State& state, grpc::ClientReader<grpc::ByteBuffer>* reader,
              const char* what) {
  grpc::ByteBuffer message;
  for (int i = 0; i < 20; ++i) {  // warm up (connection windows, allocator)
    if (!reader->Read(&message)) {
      state.SkipWithError(absl::StrCat(what, ": stream ended during warm-up").c_str());
      return;
    }
  }
  int64_t bytes = 0;
  for (auto _ : state) {
    if (!reader->Read(&message)) {
      state.SkipWithError(absl::StrCat(what, ": stream ended").c_str());
      break;
    }
    bytes += static_cast<int64_t>(message.Length());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(bytes);
  state.counters["message_bytes"] =
      state.iterations() > 0 ? static_cast<double>(bytes) / state.iterations() : 0;
}

// A server of one callback generic service on 127.0.0.1 (the raw peers).
std::unique_ptr<grpc::Server> StartGenericServer(grpc::CallbackGenericService* service, int* port) {
  grpc::ServerBuilder builder;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), port);
  builder.SetMaxSendMessageSize(64 << 20);
  builder.RegisterCallbackGenericService(service);
  return builder.BuildAndStart();
}

void BM_RawStreamSameSize(benchmark::State& state) {
  RawStreamService service;
  int port = 0;
  std::unique_ptr<grpc::Server> server = StartGenericServer(&service, &port);
  {
    auto channel = NewChannel(absl::StrCat("127.0.0.1:", port), 0);
    grpc::ClientContext context;
    auto reader = RawStream(channel.get(), kRawMethod, &context, Serialized(v1::Snapshot()));
    ReadLoop(state, reader.get(), "raw");
    context.TryCancel();
    reader->Finish();
  }
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  server->Wait();
}
BENCHMARK(BM_RawStreamSameSize)->UseRealTime()->Unit(benchmark::kMicrosecond);

// Arg 0: RUN_STATE_AS_FAST_AS_POSSIBLE (steps between publications too);
// Arg 1: RUN_STATE_RUNNING at 1000 steps/s (= the viewer's max rate, so every
// step is published and the worker idles in between).
void BM_StreamSnapshots100k(benchmark::State& state) {
  const bool paced = state.range(0) == 1;
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  const std::string id = CreateSession(
      *server,
      StreamConfig(paced ? v1::RUN_STATE_RUNNING : v1::RUN_STATE_AS_FAST_AS_POSSIBLE, 1000));
  {
    auto channel = NewChannel(absl::StrCat("127.0.0.1:", server->port()), 0);
    grpc::ClientContext context;
    auto reader = RawStream(channel.get(), kWatchMethod, &context, WatchRequest(id));
    // Check once that this is the snapshot we mean to measure.
    grpc::ByteBuffer first;
    std::vector<grpc::Slice> slices;
    std::string bytes;
    v1::Snapshot snapshot;
    if (!reader->Read(&first) || !first.Dump(&slices).ok()) {
      state.SkipWithError("no snapshot");
    } else {
      for (const grpc::Slice& s : slices) {
        bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
      }
      if (!snapshot.ParseFromString(bytes) || snapshot.particle_count() != kStreamParticles) {
        state.SkipWithError("unexpected snapshot");
      }
    }
    const v1::Session before = GetSession(*server, id);
    const Clock::time_point start = Clock::now();
    ReadLoop(state, reader.get(), "watch");
    const v1::Session after = GetSession(*server, id);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    state.counters["steps_per_s"] = (after.step() - before.step()) / seconds;
    state.counters["published_per_s"] =
        (after.snapshots_published() - before.snapshots_published()) / seconds;
    context.TryCancel();
    reader->Finish();
  }
  server->Shutdown(absl::Seconds(2));
}
BENCHMARK(BM_StreamSnapshots100k)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("paced")
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// The same comparison with both streams open at once and measured in
// alternating 250 ms windows (raw, then the session running as fast as
// possible, then paused again), so that load from other processes affects
// both alike. Each window starts with 50 ms of uncounted reading, which
// drains what flow control let the idle stream buffer.
void BM_StreamVsRawPaired(benchmark::State& state) {
  RawStreamService service;
  int raw_port = 0;
  std::unique_ptr<grpc::Server> raw_server = StartGenericServer(&service, &raw_port);
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  const std::string id = CreateSession(*server, StreamConfig(v1::RUN_STATE_PAUSED, 0));
  auto set_state = [&](v1::RunState run_state) {
    v1::UpdateSessionRequest u;
    u.set_id(id);
    u.set_run_state(run_state);
    if (!server->sessions().Update(u).ok()) std::abort();
  };
  {
    auto raw_channel = NewChannel(absl::StrCat("127.0.0.1:", raw_port), 0);
    auto channel = NewChannel(absl::StrCat("127.0.0.1:", server->port()), 1);
    grpc::ClientContext raw_context, context;
    auto raw = RawStream(raw_channel.get(), kRawMethod, &raw_context, Serialized(v1::Snapshot()));
    auto watch = RawStream(channel.get(), kWatchMethod, &context, WatchRequest(id));
    const auto window = std::chrono::milliseconds(250), drain = std::chrono::milliseconds(50);
    double raw_seconds = 0, watch_seconds = 0;
    int64_t raw_messages = 0, watch_messages = 0, bytes = 0;
    grpc::ByteBuffer message;
    // Reads for `drain` uncounted, then for `window`; false if the stream ended.
    auto measure = [&](grpc::ClientReader<grpc::ByteBuffer>* reader, int64_t* messages,
                       double* seconds) {
      const Clock::time_point t0 = Clock::now();
      while (Clock::now() - t0 < drain) {
        if (!reader->Read(&message)) return false;
      }
      const Clock::time_point t1 = Clock::now();
      while (Clock::now() - t1 < window) {
        if (!reader->Read(&message)) return false;
        ++*messages;
        bytes += static_cast<int64_t>(message.Length());
      }
      *seconds += std::chrono::duration<double>(Clock::now() - t1).count();
      return true;
    };
    for (auto _ : state) {
      const Clock::time_point t0 = Clock::now();
      bool ok = measure(raw.get(), &raw_messages, &raw_seconds);
      set_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
      ok = ok && measure(watch.get(), &watch_messages, &watch_seconds);
      set_state(v1::RUN_STATE_PAUSED);
      if (!ok) {
        state.SkipWithError("a stream ended");
        break;
      }
      state.SetIterationTime(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    state.SetBytesProcessed(bytes);
    const double raw_rate = raw_seconds > 0 ? raw_messages / raw_seconds : 0;
    const double watch_rate = watch_seconds > 0 ? watch_messages / watch_seconds : 0;
    state.counters["raw_msgs_per_s"] = raw_rate;
    state.counters["snapshots_per_s"] = watch_rate;
    state.counters["vs_raw"] = raw_rate > 0 ? watch_rate / raw_rate : 0;
    raw_context.TryCancel();
    context.TryCancel();
    raw->Finish();
    watch->Finish();
  }
  server->Shutdown(absl::Seconds(2));
  raw_server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  raw_server->Wait();
}
BENCHMARK(BM_StreamVsRawPaired)->Iterations(6)->UseManualTime()->Unit(benchmark::kMillisecond);

// The fixed, per-snapshot work of the stream benchmarks' session without
// any network: one step of the 100k-particle uniform-flow Euler session,
// then the publication copy (WritePositions) and the body encode.
// Arg 0: step only; 1: copy + float32 encode; 2: copy + quantized16 encode.
void BM_StreamSessionFixedCost(benchmark::State& state) {
  RunSettings run;
  auto config =
      SimulationConfigFromProto(StreamConfig(v1::RUN_STATE_PAUSED, 0), ServerLimits(), &run);
  if (!config.ok()) std::abort();
  std::unique_ptr<Simulation> sim = Simulation::Create(*config);
  sim->Step();
  EncodingKey key;
  if (state.range(0) == 2) key.encoding = v1::ENCODING_QUANTIZED16;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      sim->Step();
    } else {
      Frame f;
      f.session_id = "s-000000000000";
      f.total_particles = sim->size();
      f.bounds_min = {-2, -2, -2};
      f.bounds_max = {2, 2, 2};
      f.positions.resize(3 * sim->size());
      sim->WritePositions(1, sim->size(), f.positions.data());
      EncodeBody(key, &f);
      benchmark::DoNotOptimize(f.bodies.at(key).at(0).size());
    }
  }
}
BENCHMARK(BM_StreamSessionFixedCost)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("encode")
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// Fan-out: viewers in a child process.

// --viewer=HOST:PORT,SESSION,N[,raw|float32|quantized16|quantized16+gzip]:
// N viewers, each on its own connection, read until their streams end
// (WatchSession with that encoding, or the raw fan-out service's method);
// prints "received MESSAGES BYTES" and exits.
int ViewerMain(const std::string& spec) {
  const std::vector<std::string> parts = absl::StrSplit(spec, ',');
  int n = 0;
  const std::string mode = parts.size() == 4 ? parts[3] : "float32";
  if (parts.size() < 3 || parts.size() > 4 || !absl::SimpleAtoi(parts[2], &n) || n < 1 ||
      (mode != "raw" && mode != "float32" && mode != "quantized16" &&
       mode != "quantized16+gzip")) {
    std::fprintf(stderr, "--viewer=HOST:PORT,SESSION,N[,raw|float32|quantized16|quantized16+gzip]\n");
    return 2;
  }
  const char* method = mode == "raw" ? kRawMethod : kWatchMethod;
  v1::WatchSessionRequest w;
  w.set_id(parts[1]);
  w.set_max_rate_hz(1000);
  if (mode.rfind("quantized16", 0) == 0) w.set_encoding(v1::ENCODING_QUANTIZED16);
  if (mode == "quantized16+gzip") w.set_compression(v1::COMPRESSION_GZIP);
  const grpc::ByteBuffer request = Serialized(w);
  std::atomic<int64_t> messages{0}, bytes{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) {
    threads.emplace_back([&, i] {
      auto channel = NewChannel(parts[0], i);
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(300));
      auto reader = RawStream(channel.get(), method, &context, request);
      grpc::ByteBuffer message;
      while (reader->Read(&message)) {
        messages.fetch_add(1, std::memory_order_relaxed);
        bytes.fetch_add(static_cast<int64_t>(message.Length()), std::memory_order_relaxed);
      }
      reader->Finish();
    });
  }
  for (std::thread& t : threads) t.join();
  std::printf("received %lld %lld\n", static_cast<long long>(messages.load()),
              static_cast<long long>(bytes.load()));
  std::fflush(stdout);
  return 0;
}

struct Child {
  pid_t pid = -1;
  int out = -1;  // read end of its stdout
};

Child SpawnViewers(const std::string& spec) {
  int fds[2];
  if (pipe(fds) != 0) std::abort();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  const std::string flag = "--viewer=" + spec;
  char* argv[] = {const_cast<char*>(g_argv0), const_cast<char*>(flag.c_str()), nullptr};
  Child c;
  if (posix_spawn(&c.pid, "/proc/self/exe", &actions, nullptr, argv, environ) != 0) std::abort();
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  c.out = fds[0];
  return c;
}

// Waits for the child; returns the messages it received (-1 on failure).
int64_t ReapViewers(const Child& c) {
  std::string out;
  char buf[256];
  ssize_t r;
  while ((r = read(c.out, buf, sizeof buf)) > 0) out.append(buf, static_cast<size_t>(r));
  close(c.out);
  int status = 0;
  waitpid(c.pid, &status, 0);
  long long messages = -1, bytes = -1;
  if (std::sscanf(out.c_str(), "received %lld %lld", &messages, &bytes) != 2) return -1;
  return messages;
}

void BM_FanOutCpuPerSnapshot(benchmark::State& state) {
  const int viewers = static_cast<int>(state.range(0));
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  const std::string id = CreateSession(*server, StreamConfig(v1::RUN_STATE_RUNNING, kFanOutRateHz));
  const Child child =
      SpawnViewers(absl::StrCat("127.0.0.1:", server->port(), ",", id, ",", viewers));
  // (the hub's count: GetSession hashes the whole particle state)
  const std::shared_ptr<StreamHub> hub = (*server->sessions().Find(id))->hub();
  for (int i = 0; i < 1000 && hub->size() < viewers; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (hub->size() < viewers) state.SkipWithError("viewers did not join");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // warm up

  const uint64_t published0 = GetSession(*server, id).snapshots_published();
  const double cpu0 = ProcessCpuSeconds(), user0 = ProcessUserSeconds(), sys0 = ProcessSysSeconds(),
               faults0 = ProcessMinorFaults();
  const Clock::time_point start = Clock::now();
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  const double cpu = ProcessCpuSeconds() - cpu0, user = ProcessUserSeconds() - user0,
               sys = ProcessSysSeconds() - sys0, faults = ProcessMinorFaults() - faults0;
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  const v1::Session end = GetSession(*server, id);
  const uint64_t published = end.snapshots_published() - published0;

  (void)server->sessions().Delete(id);  // ends the viewers' streams (NOT_FOUND)
  const int64_t received = ReapViewers(child);
  server->Shutdown(absl::Seconds(2));

  const double per = published > 0 ? cpu / published : 0;
  state.counters["published_per_s"] = published / seconds;
  state.counters["cpu_us_per_snapshot"] = per * 1e6;
  // getrusage's user/system split (tick-sampled; their sum ~ cpu).
  state.counters["user_us_per_snapshot"] = published > 0 ? user / published * 1e6 : 0;
  state.counters["sys_us_per_snapshot"] = published > 0 ? sys / published * 1e6 : 0;
  state.counters["page_faults_per_snapshot"] = published > 0 ? faults / published : 0;
  state.counters["server_cores"] = cpu / seconds;
  // Fraction of (viewers x published) that the viewers received over the
  // whole run (their streams start at slightly different snapshots).
  state.counters["delivered"] =
      received >= 0 && end.snapshots_published() > 0
          ? static_cast<double>(received) / (viewers * end.snapshots_published())
          : 0;
}
// A fixed 2 s window (20 x 100 ms): one child process per measurement.
BENCHMARK(BM_FanOutCpuPerSnapshot)
    ->Arg(1)
    ->Arg(8)
    ->Iterations(20)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------
// Fan-out against its honest peer.

class RawFanOutService;

// One stream of the raw fan-out: latest wins with one message in flight,
// writes started by whoever offers (the publisher thread) or completes one.
class FanOutReactor final : public grpc::ServerGenericBidiReactor {
 public:
  FanOutReactor(RawFanOutService* service, const grpc::Slice& body)
      : service_(service), body_(body) {
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override;
  void Offer(uint64_t sequence);
  void Close();
  void OnWriteDone(bool ok) override;
  void OnDone() override;

 private:
  // Claims the next write or the finish under mu_; runs it after.
  void Next(std::unique_lock<std::mutex>& lock);

  RawFanOutService* const service_;
  const grpc::Slice body_;
  grpc::ByteBuffer request_;
  grpc::ByteBuffer buffer_;
  std::mutex mu_;
  bool writing_ = false, closing_ = false, finished_ = false;
  uint64_t pending_ = 0, last_ = 0;
};

// The peer of a session's fan-out: a callback generic service whose
// publisher offers one pre-encoded snapshot-sized body (the real encoder's)
// at a fixed rate to every open stream — only the sending, nothing else.
class RawFanOutService final : public grpc::CallbackGenericService {
 public:
  RawFanOutService() : body_(SnapshotSizedBody()) {}
  ~RawFanOutService() override { Stop(); }

  grpc::ServerGenericBidiReactor* CreateReactor(grpc::GenericCallbackServerContext*) override {
    return new FanOutReactor(this, body_);
  }
  void Add(FanOutReactor* r) {
    std::lock_guard<std::mutex> lock(mu_);
    streams_.push_back(r);
  }
  void Remove(FanOutReactor* r) {
    std::lock_guard<std::mutex> lock(mu_);
    streams_.erase(std::remove(streams_.begin(), streams_.end(), r), streams_.end());
  }
  int size() {
    std::lock_guard<std::mutex> lock(mu_);
    return static_cast<int>(streams_.size());
  }
  void SetPublishing(bool on) { publishing_ = on; }
  uint64_t published() const { return sequence_; }

  void StartPublisher(double rate_hz) {
    publisher_ = std::thread([this, rate_hz] {
      const auto period = std::chrono::duration<double>(1.0 / rate_hz);
      auto next = Clock::now();
      while (!stop_) {
        next += std::chrono::duration_cast<Clock::duration>(period);
        std::this_thread::sleep_until(next);
        if (!publishing_) continue;
        const uint64_t sequence = ++sequence_;
        std::lock_guard<std::mutex> lock(mu_);
        for (FanOutReactor* r : streams_) r->Offer(sequence);
      }
    });
  }
  void Stop() {
    stop_ = true;
    if (publisher_.joinable()) publisher_.join();
    std::lock_guard<std::mutex> lock(mu_);
    for (FanOutReactor* r : streams_) r->Close();
  }

 private:
  const grpc::Slice body_;
  std::mutex mu_;
  std::vector<FanOutReactor*> streams_;
  std::thread publisher_;
  std::atomic<bool> stop_{false}, publishing_{false};
  std::atomic<uint64_t> sequence_{0};
};

void FanOutReactor::OnReadDone(bool ok) {
  if (!ok) {
    Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "no request"));
    return;
  }
  service_->Add(this);
}

void FanOutReactor::Offer(uint64_t sequence) {
  std::unique_lock<std::mutex> lock(mu_);
  pending_ = sequence;
  Next(lock);
}

void FanOutReactor::Close() {
  std::unique_lock<std::mutex> lock(mu_);
  closing_ = true;
  Next(lock);
}

void FanOutReactor::OnWriteDone(bool ok) {
  std::unique_lock<std::mutex> lock(mu_);
  writing_ = false;
  if (!ok) closing_ = true;
  Next(lock);
}

void FanOutReactor::OnDone() {
  service_->Remove(this);
  delete this;
}

void FanOutReactor::Next(std::unique_lock<std::mutex>& lock) {
  if (writing_ || finished_) return;
  if (closing_) {
    finished_ = true;
    lock.unlock();
    Finish(grpc::Status::OK);
    return;
  }
  if (pending_ == 0) return;
  // The same per-message work as a viewer: a header with the gap + the body.
  v1::Snapshot header;
  header.set_skipped(last_ == 0 ? 0 : pending_ - last_ - 1);
  last_ = pending_;
  pending_ = 0;
  const grpc::Slice slices[2] = {grpc::Slice(header.SerializeAsString()), body_};
  buffer_ = grpc::ByteBuffer(slices, 2);
  writing_ = true;
  lock.unlock();
  StartWrite(&buffer_);
}

// BM_FanOutVsRaw/N: the server CPU that streaming one session (100k
// float32 particles at 30 Hz) to N viewers costs, per snapshot, against
// RawFanOutService fanning the same bytes at the same rate to N streams.
// The raw service does not simulate, so eddy's streaming cost is its CPU
// with the viewers minus the CPU of an identical session stepping at the
// same rate without viewers (which publishes nothing): the publication
// copy, the encoding and the fan-out. Both servers and both sessions live
// in this process for the whole run, the viewers in child processes; the
// three are measured in alternating windows (the others paused), so load
// from elsewhere hits all alike. Counters: vs_raw = eddy streaming / raw;
// vs_raw_total = eddy with its stepping / raw. Target (issue 12): vs_raw
// <= 1.1 at N = 8.
void BM_FanOutVsRaw(benchmark::State& state) {
  const int viewers = static_cast<int>(state.range(0));
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  const std::string id = CreateSession(*server, StreamConfig(v1::RUN_STATE_PAUSED, 0));
  const std::string alone = CreateSession(*server, StreamConfig(v1::RUN_STATE_PAUSED, 0));
  RawFanOutService raw;
  int raw_port = 0;
  std::unique_ptr<grpc::Server> raw_server = StartGenericServer(&raw, &raw_port);
  raw.StartPublisher(kFanOutRateHz);

  const Child eddy_viewers =
      SpawnViewers(absl::StrCat("127.0.0.1:", server->port(), ",", id, ",", viewers));
  const Child raw_viewers = SpawnViewers(absl::StrCat("127.0.0.1:", raw_port, ",-,", viewers, ",raw"));
  const std::shared_ptr<StreamHub> hub = (*server->sessions().Find(id))->hub();
  for (int i = 0; i < 1000 && (hub->size() < viewers || raw.size() < viewers); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (hub->size() < viewers || raw.size() < viewers) state.SkipWithError("viewers did not join");
  auto set_state = [&](const std::string& session, v1::RunState run_state) {
    SetRunState(*server, session, run_state);
  };
  const auto window = std::chrono::milliseconds(1500), settle = std::chrono::milliseconds(200);
  // CPU and snapshots over one window of the running side.
  struct Window {
    double cpu = 0;
    uint64_t snapshots = 0;
  };
  auto measure = [&](const std::function<uint64_t()>& count) {
    std::this_thread::sleep_for(settle);
    const uint64_t p0 = count();
    const double c0 = ProcessCpuSeconds();
    std::this_thread::sleep_for(window);
    return Window{ProcessCpuSeconds() - c0, count() - p0};
  };
  std::vector<double> eddy_per, alone_per, raw_per;
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    set_state(id, v1::RUN_STATE_RUNNING);
    const Window e = measure([&] { return GetSession(*server, id).snapshots_published(); });
    set_state(id, v1::RUN_STATE_PAUSED);
    set_state(alone, v1::RUN_STATE_RUNNING);
    const Window a = measure([&] { return GetSession(*server, alone).step(); });
    set_state(alone, v1::RUN_STATE_PAUSED);
    raw.SetPublishing(true);
    const Window r = measure([&] { return raw.published(); });
    raw.SetPublishing(false);
    if (e.snapshots > 0) eddy_per.push_back(e.cpu / e.snapshots);
    if (a.snapshots > 0) alone_per.push_back(a.cpu / a.snapshots);
    if (r.snapshots > 0) raw_per.push_back(r.cpu / r.snapshots);
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  (void)server->sessions().Delete(id);  // ends the eddy viewers' streams
  raw.Stop();                           // and the raw ones
  ReapViewers(eddy_viewers);
  ReapViewers(raw_viewers);
  server->Shutdown(absl::Seconds(2));
  raw_server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  raw_server->Wait();

  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double e = median(eddy_per), a = median(alone_per), r = median(raw_per);
  state.counters["eddy_cpu_us_per_snapshot"] = e * 1e6;
  state.counters["stepping_cpu_us_per_step"] = a * 1e6;
  state.counters["raw_cpu_us_per_snapshot"] = r * 1e6;
  state.counters["vs_raw"] = r > 0 ? (e - a) / r : 0;
  state.counters["vs_raw_total"] = r > 0 ? e / r : 0;
}
BENCHMARK(BM_FanOutVsRaw)->Arg(1)->Arg(8)->Iterations(9)->UseManualTime()->Unit(
    benchmark::kMillisecond);

// BM_SnapshotEncodingCost/0..2: bytes per snapshot and server CPU per
// snapshot for one viewer of a 100k-particle session (curl noise, RK4, 30
// steps/s) asking for float32, quantized16, or quantized16 with gzip. The three
// viewers (child processes) watch three identical sessions, run in
// alternating windows; CPU is net of the same session stepping without
// viewers (as in BM_FanOutVsRaw). Bytes are the messages' encoded size;
// with gzip, the size zlib gives them at gRPC's settings (gzip wrapper,
// default level), which is what the wire carries.
void BM_SnapshotEncodingCost(benchmark::State& state) {
  static const char* const kModes[] = {"float32", "quantized16", "quantized16+gzip"};
  const int mode = static_cast<int>(state.range(0));
  state.SetLabel(kModes[mode]);
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  v1::SessionConfig config;
  config.set_particle_count(kStreamParticles);
  config.set_run_state(v1::RUN_STATE_PAUSED);
  // 30 steps/s, within one worker's reach (~55): a session behind its
  // pace would back its publications off (Session.publish_backoff).
  config.set_target_rate(30);
  const std::string watched = CreateSession(*server, config);
  const std::string alone = CreateSession(*server, config);
  const Child viewer = SpawnViewers(
      absl::StrCat("127.0.0.1:", server->port(), ",", watched, ",1,", kModes[mode]));
  const std::shared_ptr<StreamHub> hub = (*server->sessions().Find(watched))->hub();
  for (int i = 0; i < 1000 && hub->size() < 1; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (hub->size() < 1) state.SkipWithError("the viewer did not join");
  auto set_state = [&](const std::string& session, v1::RunState run_state) {
    SetRunState(*server, session, run_state);
  };
  // CPU per publication of the watched session, per step of the other
  // (which publishes nothing): with one viewer at 1000 Hz every step of
  // the watched one publishes, unless it falls behind and backs off.
  auto window = [&](const std::string& session) {
    set_state(session, v1::RUN_STATE_RUNNING);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    auto count = [&] {
      const v1::Session s = GetSession(*server, session);
      return session == watched ? static_cast<int64_t>(s.snapshots_published()) : s.step();
    };
    const int64_t n0 = count();
    const double c0 = ProcessCpuSeconds();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const double cpu = ProcessCpuSeconds() - c0;
    const int64_t n = count() - n0;
    set_state(session, v1::RUN_STATE_PAUSED);
    return n > 0 ? cpu / static_cast<double>(n) : 0.0;
  };
  std::vector<double> net;
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    const double with_viewer = window(watched), without = window(alone);
    net.push_back(with_viewer - without);
    state.SetIterationTime(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  (void)server->sessions().Delete(watched);
  ReapViewers(viewer);

  // The bytes of one snapshot as this viewer gets it, from the real encoder.
  Frame f;
  f.session_id = watched;
  f.sequence = 1;
  f.total_particles = kStreamParticles;
  {
    RunSettings run;
    auto core = SimulationConfigFromProto(config, ServerLimits(), &run);
    auto sim = Simulation::Create(*core);
    for (int i = 0; i < 10; ++i) sim->Step();
    f.positions.resize(3 * sim->size());
    sim->WritePositions(1, sim->size(), f.positions.data());
  }
  f.bounds_min = {-2, -2, -2};
  f.bounds_max = {2, 2, 2};
  ViewerOptions options;
  options.encoding = mode == 0 ? v1::ENCODING_FLOAT32 : v1::ENCODING_QUANTIZED16;
  const EncodingKey key = EncodingKey::For(options, f.total_particles);
  EncodeBody(key, &f);
  std::string message;
  std::vector<grpc::Slice> slices;
  (void)ViewerMessage(f, key, 0, 0).Dump(&slices);
  for (const grpc::Slice& slice : slices) {
    message.append(reinterpret_cast<const char*>(slice.begin()), slice.size());
  }
  double bytes = static_cast<double>(message.size());
  if (mode == 2) {
    z_stream z = {};
    deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 | 16, 8, Z_DEFAULT_STRATEGY);
    std::string out(deflateBound(&z, message.size()), '\0');
    z.next_in = reinterpret_cast<Bytef*>(message.data());
    z.avail_in = static_cast<uInt>(message.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    deflate(&z, Z_FINISH);
    bytes = static_cast<double>(z.total_out);
    deflateEnd(&z);
  }
  server->Shutdown(absl::Seconds(2));
  std::sort(net.begin(), net.end());
  state.counters["bytes_per_snapshot"] = bytes;
  state.counters["cpu_us_per_snapshot"] = net.empty() ? 0 : net[net.size() / 2] * 1e6;
}
BENCHMARK(BM_SnapshotEncodingCost)
    ->DenseRange(0, 2)
    ->Iterations(3)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------
// StepSession vs the core.

// 20k tracers in the default 3D curl noise (4 octaves), RK4, paused.
v1::SessionConfig StepConfig() {
  v1::SessionConfig c;
  c.set_particle_count(kStepParticles);
  c.set_integrator(v1::INTEGRATOR_RK4);
  c.set_run_state(v1::RUN_STATE_PAUSED);
  return c;
}

void BM_SessionStepInProcess(benchmark::State& state) {
  RunSettings run;
  auto config = SimulationConfigFromProto(StepConfig(), ServerLimits(), &run);
  if (!config.ok()) std::abort();
  std::unique_ptr<Simulation> sim = Simulation::Create(*config);
  sim->Step();  // warm up
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerCall; ++i) sim->Step();
  }
  benchmark::DoNotOptimize(sim->StateHash());
  const double steps = static_cast<double>(state.iterations()) * kStepsPerCall;
  state.SetItemsProcessed(static_cast<int64_t>(steps));
}

void BM_SessionStepThroughServer(benchmark::State& state) {
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  auto channel = NewChannel(absl::StrCat("127.0.0.1:", server->port()), 0);
  auto stub = v1::Sessions::NewStub(channel);
  v1::CreateSessionRequest create;
  *create.mutable_config() = StepConfig();
  v1::Session session;
  {
    grpc::ClientContext c;
    if (!stub->CreateSession(&c, create, &session).ok()) std::abort();
  }
  v1::StepSessionRequest step;
  step.set_id(session.id());
  auto call = [&](int64_t steps) {
    step.set_steps(steps);
    grpc::ClientContext c;
    c.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    v1::Session out;
    return stub->StepSession(&c, step, &out).ok();
  };
  if (!call(1)) state.SkipWithError("StepSession failed");  // warm up
  for (auto _ : state) {
    if (!call(kStepsPerCall)) {
      state.SkipWithError("StepSession failed");
      break;
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kStepsPerCall);
  server->Shutdown(absl::Seconds(2));
}

// Both with real time (the server steps on its worker thread, not this one).
// The ratio is computed from the reported rates in the reporter below.
BENCHMARK(BM_SessionStepInProcess)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SessionStepThroughServer)->UseRealTime()->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------
// Scheduling: a paced session beside sessions that run as fast as possible.

void BM_SchedulerPacedSessionBesideBusyOnes(benchmark::State& state) {
  std::unique_ptr<EddyServer> server = StartEddy(/*workers=*/1);
  v1::SessionConfig busy;  // 2000 tracers in the default curl noise, RK4
  busy.set_particle_count(2000);
  busy.set_run_state(v1::RUN_STATE_AS_FAST_AS_POSSIBLE);
  const std::string a = CreateSession(*server, busy), b = CreateSession(*server, busy);
  v1::SessionConfig paced;
  paced.set_particle_count(500);
  paced.set_run_state(v1::RUN_STATE_RUNNING);
  paced.set_target_rate(kPacedRateHz);
  const std::string p = CreateSession(*server, paced);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // all three under way
  double paced_steps = 0, a_steps = 0, b_steps = 0, seconds = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    const int64_t p0 = GetSession(*server, p).step(), a0 = GetSession(*server, a).step(),
                  b0 = GetSession(*server, b).step();
    std::this_thread::sleep_for(std::chrono::seconds(1));
    paced_steps += GetSession(*server, p).step() - p0;
    a_steps += GetSession(*server, a).step() - a0;
    b_steps += GetSession(*server, b).step() - b0;
    const double window = std::chrono::duration<double>(Clock::now() - start).count();
    seconds += window;
    state.SetIterationTime(window);
  }
  state.counters["vs_target"] = paced_steps / (kPacedRateHz * seconds);
  state.counters["busy_share"] = a_steps > 0 ? b_steps / a_steps : 0;
  server->Shutdown(absl::Seconds(2));
}
BENCHMARK(BM_SchedulerPacedSessionBesideBusyOnes)
    ->Iterations(3)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// Collects the figures of every reported run (not Google Benchmark's
// estimation runs), adds the ratio counters (against the latest run of the
// reference benchmark) and prints a summary of medians after the usual
// console output.
class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    std::vector<Run> copy = runs;
    for (Run& r : copy) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      const std::string name = r.benchmark_name();
      auto value = [&r](const char* counter) {
        auto it = r.counters.find(counter);
        return it == r.counters.end() ? 0.0 : it->second.value;
      };
      auto starts = [&name](const char* prefix) { return name.rfind(prefix, 0) == 0; };
      const double ips = value("items_per_second");
      if (starts("BM_RawStreamSameSize")) {
        g_results["raw_msgs_per_s"].push_back(ips);
      } else if (starts("BM_StreamSnapshots100k")) {
        const bool paced = name.find("paced:1") != std::string::npos;
        g_results[paced ? "watch_paced_msgs_per_s" : "watch_msgs_per_s"].push_back(ips);
        if (Last("raw_msgs_per_s") > 0) r.counters["vs_raw"] = ips / Last("raw_msgs_per_s");
      } else if (starts("BM_StreamVsRawPaired")) {
        g_results["paired_vs_raw"].push_back(value("vs_raw"));
        g_results["paired_raw"].push_back(value("raw_msgs_per_s"));
        g_results["paired_watch"].push_back(value("snapshots_per_s"));
      } else if (starts("BM_FanOutCpuPerSnapshot/")) {
        const int viewers = std::atoi(name.c_str() + std::strlen("BM_FanOutCpuPerSnapshot/"));
        const double per = value("cpu_us_per_snapshot");
        g_results[absl::StrCat("fanout_", viewers)].push_back(per);
        g_results[absl::StrCat("fanout_user_", viewers)].push_back(value("user_us_per_snapshot"));
        const double one = Last("fanout_1");
        if (viewers > 1 && one > 0) {
          r.counters["vs_1"] = per / one;
          // C(n) = fixed + n * per_viewer, from this run and the latest /1.
          const double per_viewer = (per - one) / (viewers - 1);
          r.counters["per_viewer_us"] = per_viewer;
          r.counters["fixed_us"] = one - per_viewer;
        }
      } else if (starts("BM_FanOutVsRaw/")) {
        const std::string n = name.substr(std::strlen("BM_FanOutVsRaw/"), name.find('/', 15) - 15);
        g_results["fanout_vs_raw_" + n].push_back(value("vs_raw"));
        g_results["fanout_eddy_" + n].push_back(value("eddy_cpu_us_per_snapshot"));
        g_results["fanout_raw_" + n].push_back(value("raw_cpu_us_per_snapshot"));
        g_results["fanout_step_" + n].push_back(value("stepping_cpu_us_per_step"));
        g_results["fanout_vs_raw_total_" + n].push_back(value("vs_raw_total"));
      } else if (starts("BM_SchedulerPacedSessionBesideBusyOnes")) {
        g_results["paced_vs_target"].push_back(value("vs_target"));
        g_results["busy_share"].push_back(value("busy_share"));
      } else if (starts("BM_SessionStepInProcess")) {
        g_results["step_in_process"].push_back(ips);
      } else if (starts("BM_SessionStepThroughServer")) {
        g_results["step_server"].push_back(ips);
        const double in_process = Last("step_in_process");
        if (in_process > 0) r.counters["vs_in_process"] = ips / in_process;
      }
    }
    ConsoleReporter::ReportRuns(copy);
  }

  void Summary() const {
    std::printf("\nsummary (medians over the repetitions; targets from the issue):\n");
    const double raw = Median("raw_msgs_per_s");
    const double asap = Median("watch_msgs_per_s"), paced = Median("watch_paced_msgs_per_s");
    if (raw > 0) {
      std::printf(
          "  streaming  raw %.0f msg/s; snapshots %.0f/s (ASAP) = %.2f x raw, "
          "%.0f/s (paced 1 kHz) = %.2f x raw   [target >= 0.80]\n",
          raw, asap, asap / raw, paced, paced / raw);
    }
    if (Median("paired_raw") > 0) {
      std::printf(
          "  paired     raw %.0f msg/s, snapshots (ASAP) %.0f/s = %.2f x raw"
          "   [target >= 0.80]\n",
          Median("paired_raw"), Median("paired_watch"), Median("paired_vs_raw"));
    }
    const double f1 = Median("fanout_1"), f8 = Median("fanout_8");
    const double u1 = Median("fanout_user_1"), u8 = Median("fanout_user_8");
    if (f1 > 0 && f8 > 0) {
      const double per_viewer = (f8 - f1) / 7;
      std::printf(
          "  fan-out    server CPU/snapshot 1 viewer %.0f us, 8 viewers %.0f us = %.2f x"
          "   [target <= 1.50]\n"
          "             = %.0f us fixed + %.0f us per viewer; user-space only "
          "%.0f vs %.0f us = %.2f x\n",
          f1, f8, f8 / f1, f1 - per_viewer, per_viewer, u1, u8, u1 > 0 ? u8 / u1 : 0);
    }
    for (const char* n : {"1", "8"}) {
      if (Median(absl::StrCat("fanout_vs_raw_", n)) <= 0) continue;
      const double e = Median(absl::StrCat("fanout_eddy_", n));
      const double a = Median(absl::StrCat("fanout_step_", n));
      std::printf(
          "  vs raw     %s viewer(s): eddy streaming %.0f us (%.0f with its %.0f us step), "
          "raw fan-out %.0f us server CPU/snapshot = %.2f x%s (%.2f x with the step)\n",
          n, e - a, e, a, Median(absl::StrCat("fanout_raw_", n)),
          Median(absl::StrCat("fanout_vs_raw_", n)),
          std::string(n) == "8" ? "   [target <= 1.10]" : "",
          Median(absl::StrCat("fanout_vs_raw_total_", n)));
    }
    const double in_process = Median("step_in_process"), server = Median("step_server");
    if (in_process > 0 && server > 0) {
      std::printf(
          "  stepping   in-process %.1f steps/s, StepSession %.1f steps/s = %.3f x"
          "   [target >= 0.90]\n",
          in_process, server, server / in_process);
    }
    if (Median("paced_vs_target") > 0) {
      std::printf(
          "  scheduling paced session beside two busy ones (1 worker): %.3f x its %.0f Hz"
          "   [target >= 0.95]; busy shares %.2f\n",
          Median("paced_vs_target"), kPacedRateHz, Median("busy_share"));
    }
  }
};

}  // namespace
}  // namespace eddy::service

int main(int argc, char** argv) {
  eddy::service::g_argv0 = argv[0];
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--viewer=", 9) == 0) {
      return eddy::service::ViewerMain(argv[i] + 9);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  eddy::service::Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.Summary();
  benchmark::Shutdown();
  return 0;
}
