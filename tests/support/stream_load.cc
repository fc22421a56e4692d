#include "tests/support/stream_load.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace eddy::load {
namespace {

using Clock = std::chrono::steady_clock;

// Polls `condition` every 10 ms until it holds or `timeout` passes.
template <typename Condition>
bool PollUntil(Condition condition, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!condition()) {
    if (Clock::now() >= deadline) return condition();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// Bytes of a snapshot's positions for its particle count and encoding.
uint64_t ExpectedPositionBytes(const v1::Snapshot& s) {
  const uint64_t component = s.encoding() == v1::ENCODING_QUANTIZED16 ? 2 : 4;
  return uint64_t{s.particle_count()} * 3 * component;
}

}  // namespace

std::vector<std::shared_ptr<grpc::Channel>> MakeChannels(const std::string& address, int count) {
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int i = 0; i < count; ++i) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(-1);
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    // Channels with equal arguments may still share a subchannel through
    // the global pool in some gRPC versions; a distinct value rules it out.
    args.SetInt("eddy.load.channel", i);
    channels.push_back(
        grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
  }
  return channels;
}

bool SequenceTracker::Observe(uint64_t sequence) {
  const bool increasing = !any_ || sequence > last_;
  if (!any_) first_ = sequence;
  any_ = true;
  if (!increasing) ++violations_;
  last_ = sequence;
  return increasing;
}

SnapshotStream::SnapshotStream(v1::Sessions::Stub* stub, const v1::WatchSessionRequest& request)
    : request_(request) {
  stub->async()->WatchSession(&context_, &request_, this);
  StartRead(&snapshot_);
  StartCall();
}

void SnapshotStream::Cancel() {
  {
    absl::MutexLock lock(&mu_);
    if (done_) return;
    cancel_requested_ = true;
  }
  // TryCancel is safe until OnDone has returned, and this object lives
  // until then (StreamFleet keeps it).
  context_.TryCancel();
}

bool SnapshotStream::done() const {
  absl::MutexLock lock(&mu_);
  return done_;
}

void SnapshotStream::OnReadDone(bool ok) {
  if (!ok) return;  // the stream ended; OnDone follows with its status
  sequences_.Observe(snapshot_.sequence());
  if (snapshot_.session_id() != request_.id() ||
      snapshot_.positions().size() != ExpectedPositionBytes(snapshot_)) {
    ++malformed_;
  }
  if (first_step_ < 0) first_step_ = snapshot_.step();
  last_step_ = snapshot_.step();
  bytes_.fetch_add(snapshot_.ByteSizeLong(), std::memory_order_relaxed);
  skipped_.fetch_add(snapshot_.skipped(), std::memory_order_relaxed);
  frames_.fetch_add(1, std::memory_order_relaxed);
  StartRead(&snapshot_);
}

void SnapshotStream::OnDone(const grpc::Status& status) {
  absl::MutexLock lock(&mu_);
  status_ = status;
  done_ = true;
}

StreamResult SnapshotStream::result() const {
  absl::MutexLock lock(&mu_);
  StreamResult r;
  r.session_id = request_.id();
  r.frames = frames();
  r.bytes = bytes();
  r.skipped = skipped();
  r.order_violations = sequences_.violations();
  r.malformed = malformed_;
  r.first_sequence = sequences_.first();
  r.last_sequence = sequences_.last();
  r.first_step = first_step_;
  r.last_step = last_step_;
  r.cancelled_by_us = cancel_requested_;
  r.code = status_.error_code();
  r.message = status_.error_message();
  return r;
}

StreamFleet::StreamFleet(std::vector<std::shared_ptr<grpc::Channel>> channels)
    : channels_(std::move(channels)) {
  for (const auto& channel : channels_) stubs_.push_back(v1::Sessions::NewStub(channel));
}

StreamFleet::~StreamFleet() {
  CancelAll();
  if (!WaitAllDone(std::chrono::seconds(30))) {
    // gRPC may still call a stream that has not finished: leaking it and
    // the stubs (which hold the channels) is the only safe choice this late.
    for (auto& stream : streams_) {
      if (!stream->done()) (void)stream.release();
    }
    for (auto& stub : stubs_) (void)stub.release();
  }
}

void StreamFleet::Open(const std::vector<std::string>& session_ids,
                       const std::vector<int>& viewers_per_session,
                       const v1::WatchSessionRequest& request) {
  // Viewer-major order (one viewer of every session, then the next), so
  // each channel carries viewers of every session rather than all of one.
  int most = 0;
  for (int n : viewers_per_session) most = std::max(most, n);
  for (int v = 0; v < most; ++v) {
    for (size_t s = 0; s < session_ids.size(); ++s) {
      if (v >= viewers_per_session[s]) continue;
      v1::WatchSessionRequest r = request;
      r.set_id(session_ids[s]);
      auto* stub = stubs_[streams_.size() % stubs_.size()].get();
      streams_.push_back(std::make_unique<SnapshotStream>(stub, r));
    }
  }
}

FleetCounters StreamFleet::Counters() const {
  FleetCounters c;
  for (const auto& stream : streams_) {
    const uint64_t frames = stream->frames();
    c.frames += frames;
    c.bytes += stream->bytes();
    c.skipped += stream->skipped();
    if (frames > 0) ++c.receiving;
    if (stream->done()) ++c.done;
  }
  return c;
}

std::vector<uint64_t> StreamFleet::FramesPerStream() const {
  std::vector<uint64_t> frames;
  frames.reserve(streams_.size());
  for (const auto& stream : streams_) frames.push_back(stream->frames());
  return frames;
}

bool StreamFleet::WaitAllReceiving(std::chrono::milliseconds timeout) const {
  PollUntil(
      [&] {
        const FleetCounters c = Counters();
        return c.receiving == size() || c.done > 0;
      },
      timeout);
  const FleetCounters c = Counters();
  return c.receiving == size() && c.done == 0;
}

void StreamFleet::CancelAll() {
  for (auto& stream : streams_) stream->Cancel();
}

bool StreamFleet::WaitAllDone(std::chrono::milliseconds timeout) const {
  return PollUntil([&] { return Counters().done == size(); }, timeout);
}

std::vector<StreamResult> StreamFleet::Results() const {
  std::vector<StreamResult> results;
  results.reserve(streams_.size());
  for (const auto& stream : streams_) results.push_back(stream->result());
  return results;
}

FleetTotals Summarize(const std::vector<StreamResult>& results) {
  FleetTotals t;
  t.streams = static_cast<int>(results.size());
  bool first = true;
  for (const StreamResult& r : results) {
    t.frames += r.frames;
    t.bytes += r.bytes;
    t.skipped += r.skipped;
    t.min_frames = first ? r.frames : std::min(t.min_frames, r.frames);
    t.max_frames = std::max(t.max_frames, r.frames);
    first = false;
    if (r.frames == 0) ++t.without_frames;
    if (r.order_violations > 0) ++t.with_order_violations;
    if (r.malformed > 0) ++t.malformed;
    if (!r.EndedByUs()) {
      ++t.ended_by_server;
      if (t.first_server_end.empty()) {
        t.first_server_end = absl::StrCat("code ", static_cast<int>(r.code), ": ", r.message,
                                          r.cancelled_by_us ? " (after our cancel)" : "");
      }
    }
    if (r.frames > 0 && r.order_violations == 0 && r.malformed == 0 && r.EndedByUs()) ++t.ok;
  }
  return t;
}

HealthProber::HealthProber(const std::string& address, std::chrono::milliseconds interval,
                           std::chrono::milliseconds deadline) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetString("eddy.load.channel", "health");
  channel_ = grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
  thread_ = std::thread([this, interval, deadline] { Run(interval, deadline); });
}

HealthProber::~HealthProber() { Stop(); }

void HealthProber::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void HealthProber::Run(std::chrono::milliseconds interval, std::chrono::milliseconds deadline) {
  auto stub = grpc::health::v1::Health::NewStub(channel_);
  // Fixed-rate schedule: a slow answer does not shift later probes, and a
  // probe that is late starts at once (no catching up in a burst).
  auto next = Clock::now();
  while (!stop_) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + deadline);
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    const auto start = Clock::now();
    const grpc::Status status = stub->Check(&context, request, &response);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    latencies_ms_.push_back(ms);
    if (!status.ok() || response.status() != grpc::health::v1::HealthCheckResponse::SERVING) {
      ++failures_;
      if (first_failure_.empty()) {
        first_failure_ = status.ok() ? absl::StrCat("status ", response.status())
                                     : absl::StrCat("code ", static_cast<int>(status.error_code()),
                                                    ": ", status.error_message());
      }
    }
    next = std::max(next + interval, Clock::now());
    std::this_thread::sleep_until(next);
  }
}

HealthProber::Stats HealthProber::stats() const {
  Stats s;
  s.calls = static_cast<int>(latencies_ms_.size());
  s.failures = failures_;
  s.first_failure = first_failure_;
  s.p50_ms = Quantile(latencies_ms_, 0.5);
  s.p99_ms = Quantile(latencies_ms_, 0.99);
  s.max_ms = Quantile(latencies_ms_, 1.0);
  return s;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  // Nearest rank: the smallest value with at least q of the values <= it.
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const size_t index = rank < 1 ? 0 : static_cast<size_t>(rank) - 1;
  return values[std::min(index, values.size() - 1)];
}

namespace {

// utime + stime in seconds from a /proc/.../stat text; -1 if unreadable.
double StatCpuSeconds(const std::string& text) {
  const size_t paren = text.rfind(')');
  if (paren == std::string::npos || paren + 2 > text.size()) return -1;
  // After "pid (comm) ": state is field 3, utime 14, stime 15 (proc(5)).
  std::istringstream rest(text.substr(paren + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i >= 14) ticks += std::stod(field);
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::string ReadWhole(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

std::map<std::string, ThreadTimes> ThreadTimesByName(pid_t pid) {
  std::map<std::string, ThreadTimes> by_name;
  const std::string dir = absl::StrCat("/proc/", pid, "/task");
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    std::string name = ReadWhole(entry.path() / "comm");
    while (!name.empty() && name.back() == '\n') name.pop_back();
    // schedstat: nanoseconds on a CPU, nanoseconds runnable on a run queue,
    // time slices (sched-stats.rst).
    std::istringstream schedstat(ReadWhole(entry.path() / "schedstat"));
    double running_ns = 0, waiting_ns = 0;
    if (!(schedstat >> running_ns >> waiting_ns)) continue;
    ThreadTimes& t = by_name[name];
    t.running += running_ns / 1e9;
    t.waiting += waiting_ns / 1e9;
    ++t.threads;
  }
  return by_name;
}

ProcessUsage ReadProcessUsage(pid_t pid) {
  ProcessUsage u;
  std::ifstream status(absl::StrCat("/proc/", pid, "/status"));
  std::ifstream stat(absl::StrCat("/proc/", pid, "/stat"));
  if (!status || !stat) return u;
  std::string line;
  while (std::getline(status, line)) {
    std::istringstream fields(line);
    std::string key;
    int64_t value = 0;
    fields >> key >> value;
    if (key == "VmRSS:") u.rss_kb = value;
    if (key == "VmHWM:") u.hwm_kb = value;
    if (key == "Threads:") u.threads = static_cast<int>(value);
  }
  const std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  u.cpu_seconds = StatCpuSeconds(text);
  u.ok = u.cpu_seconds >= 0;
  return u;
}

double SelfCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return t.tv_sec + t.tv_usec / 1e6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

}  // namespace eddy::load
