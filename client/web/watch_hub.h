// WatchHub: eddy-web's upstream streams. However many browsers watch a
// session, the gateway holds one WatchSession call per (session, options)
// — the options being what changes the snapshots: rate, particle cap,
// encoding — and fans each snapshot out to every browser subscribed with
// those options. The frame body is made once and shared; the call is
// cancelled when the last subscriber leaves. Upstream asks for 1 MiB
// chunks (WatchSessionRequest.max_message_bytes) and joins them
// (client/common/snapshot_assembler.h), so any snapshot size works within
// gRPC's default message limit.
//
// A subscriber's callbacks run on the stream's thread under its lock, so
// they must only hand work over (post to the browser's strand) and never
// call back into the hub. After Subscription's destructor returns, none of
// its callbacks runs again. When the call ends (session deleted, eddyd
// unreachable, shutting down) every subscriber gets on_end once and the
// stream is gone; a later Subscribe opens a new call (browsers reconnect
// with backoff, so a dead eddyd is retried at their pace).
//
// Lock order: WatchHub::mu_ before Upstream::mu_.
//
// Example:
//   WatchHub hub(&channels);
//   std::unique_ptr<WatchHub::Subscription> s = hub.Subscribe(
//       {"s-0123456789ab", 30, 0, true},
//       {[](std::shared_ptr<const SharedFrame> f) { ... }, [](absl::Status) { ... }});

#ifndef EDDY_CLIENT_WEB_WATCH_HUB_H_
#define EDDY_CLIENT_WEB_WATCH_HUB_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "client/web/eddyd_channels.h"
#include "client/web/frame_format.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::web {

// What a browser asks of a stream; equal options share one upstream call.
struct WatchOptions {
  std::string session;
  double max_rate_hz = 30;    // (0, 1000]
  int64_t max_particles = 0;  // 0 = no cap; else [1, 1e9]
  bool quantized = true;      // ENCODING_QUANTIZED16, else FLOAT32

  // The map key: equal for options that give the same snapshots.
  std::string Key() const;
};

// One snapshot as every browser of a stream gets it (header per browser).
using SharedFrame = SnapshotFrame;

class WatchHub {
 public:
  struct Subscriber {
    std::function<void(std::shared_ptr<const SharedFrame>)> on_frame;
    std::function<void(const absl::Status&)> on_end;  // the call ended
  };

  class Upstream;
  // Unsubscribes when destroyed.
  class Subscription {
   public:
    Subscription(WatchHub* hub, std::shared_ptr<Upstream> upstream, int64_t id);
    ~Subscription();
    Subscription(const Subscription&) = delete;
    Subscription& operator=(const Subscription&) = delete;

   private:
    WatchHub* hub_;
    std::shared_ptr<Upstream> upstream_;
    int64_t id_;
  };

  explicit WatchHub(EddydChannels* channels);
  // Cancels every call and waits (up to 5 s) for their threads to finish.
  // REQUIRES: every Subscription is destroyed first.
  ~WatchHub();

  // REQUIRES: options are valid (the HTTP layer checks them).
  std::unique_ptr<Subscription> Subscribe(const WatchOptions& options, Subscriber subscriber);

  // Open upstream WatchSession calls, and snapshots received over all of them.
  int upstreams() const;
  uint64_t snapshots_received() const;

 private:
  friend class Subscription;
  friend class Upstream;
  void Unsubscribe(const std::shared_ptr<Upstream>& upstream, int64_t id);
  void Forget(const Upstream* upstream);  // the call ended; erase it from the map
  void ThreadFinished();

  EddydChannels* const channels_;
  mutable absl::Mutex mu_;
  std::map<std::string, std::shared_ptr<Upstream>> upstreams_ ABSL_GUARDED_BY(mu_);
  int live_threads_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t snapshots_received_ ABSL_GUARDED_BY(mu_) = 0;
  int64_t next_id_ ABSL_GUARDED_BY(mu_) = 1;
};

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_WATCH_HUB_H_
