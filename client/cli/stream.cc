#include "client/cli/stream.h"

#include <signal.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "client/common/snapshot_assembler.h"
#include "eddy/v1/sessions.grpc.pb.h"

namespace eddy::cli {
namespace {

// Set by the handler, read by the canceller thread: an atomic, not a
// volatile sig_atomic_t (which is safe against the handler but is a data
// race between threads; ThreadSanitizer reported it). Lock-free atomics are
// async-signal-safe.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void OnSigint(int) { g_interrupted.store(true); }

// Installs OnSigint for its lifetime and restores the previous handler.
class SigintScope {
 public:
  SigintScope() {
    g_interrupted.store(false);
    struct sigaction action = {};
    action.sa_handler = OnSigint;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &previous_);
  }
  ~SigintScope() { sigaction(SIGINT, &previous_, nullptr); }

 private:
  struct sigaction previous_ = {};
};

}  // namespace

StreamResult WatchStream(CommandContext& ctx, const v1::WatchSessionRequest& request,
                         int64_t frames,
                         const std::function<absl::Status(const v1::Snapshot&)>& on_snapshot) {
  StreamResult result;
  SigintScope sigint;
  auto stub = v1::Sessions::NewStub(ctx.SessionChannel(request.id()));
  grpc::ClientContext context;
  const auto start = std::chrono::steady_clock::now();

  // The signal handler only sets a flag; this thread turns it into a
  // cancellation of the call, which makes the blocked Read return.
  std::atomic<bool> done{false};
  std::atomic<bool> cancelled_by_signal{false};
  std::thread canceller([&] {
    while (!done) {
      if (g_interrupted.load()) {
        cancelled_by_signal = true;
        context.TryCancel();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  std::unique_ptr<grpc::ClientReader<v1::Snapshot>> reader = stub->WatchSession(&context, request);
  v1::Snapshot snapshot;
  client::SnapshotAssembler assembler;
  bool stopped_by_us = false;
  while (reader->Read(&snapshot)) {
    absl::StatusOr<bool> whole = assembler.Add(std::move(snapshot));
    if (whole.ok() && !*whole) continue;  // a chunk; the rest follows
    if (whole.ok()) {
      ++result.received;
      result.skipped += assembler.snapshot().skipped();
      result.local = on_snapshot(assembler.snapshot());
    } else {
      result.local = whole.status();
    }
    if (!result.local.ok() || (frames > 0 && static_cast<int64_t>(result.received) >= frames)) {
      stopped_by_us = true;
      context.TryCancel();
      // Drain what is already buffered; Read returns false promptly.
      while (reader->Read(&snapshot)) {
      }
      break;
    }
  }
  grpc::Status status = reader->Finish();
  done = true;
  canceller.join();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.interrupted = cancelled_by_signal;
  if ((stopped_by_us || result.interrupted) && status.error_code() == grpc::StatusCode::CANCELLED) {
    status = grpc::Status::OK;
  }
  result.status = status;
  return result;
}

}  // namespace eddy::cli
