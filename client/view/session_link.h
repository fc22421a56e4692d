// SessionLink: eddy-view's connection to one session. Networking never
// blocks drawing: a stream thread runs WatchSession (a synchronous reader on
// its own thread), decodes each snapshot and hands it over latest-wins; a
// control thread runs the user's UpdateSession/StepSession calls and
// refreshes the session (run state, rate, obstacles) once a second.
//
// When the stream ends or the connection drops the link reconnects with
// exponential backoff (0.25 s doubling to 5 s, reset by a snapshot);
// NOT_FOUND (the session was deleted or never existed) is reported as its
// own state. Connects and disconnects are logged to stderr.
//
// Thread-safety: every public method may be called from any thread.
//
// Example:
//   SessionLink::Options options;
//   options.server = "localhost:50051";
//   options.session = id;
//   SessionLink link(options);
//   std::shared_ptr<const Frame> frame = link.Latest();   // null until the first
//   link.TogglePause();

#ifndef EDDY_CLIENT_VIEW_SESSION_LINK_H_
#define EDDY_CLIENT_VIEW_SESSION_LINK_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "client/common/channel_security.h"
#include "client/view/frame.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace eddy::view {

enum class LinkState {
  kConnecting,    // a WatchSession call is open, no snapshot yet
  kStreaming,     // snapshots are arriving
  kDisconnected,  // the stream ended; retrying at retry_at
  kNotFound,      // the server says the session does not exist (deleted)
};

// What the overlay shows about the link; a copy taken under the lock.
struct LinkStatus {
  LinkState state = LinkState::kConnecting;
  std::string error;                   // the last stream error ("UNAVAILABLE: ...")
  absl::Time retry_at;                 // kDisconnected, kNotFound: next attempt
  absl::Duration retry_wait;           // ... and how long before it that was set
  int failed_attempts = 0;             // attempts that failed since the last stream
  uint64_t frames_received = 0;        // snapshots received since the start
  uint64_t dropped = 0;                // sum of Snapshot.skipped
  double received_fps = 0;             // snapshots received in the last second
  std::optional<v1::Session> session;  // from the last GetSession/Update/Step
  std::string notice;                  // result of the last key action
  absl::Time notice_time;
};

class SessionLink {
 public:
  struct Options {
    std::string server;         // host:port
    std::string session;        // session id
    double max_rate_hz = 60;    // WatchSession.max_rate_hz
    int64_t max_particles = 0;  // WatchSession.max_particles; 0 = no cap
    bool quantized = true;      // ENCODING_QUANTIZED16, else FLOAT32
    absl::Duration initial_backoff = absl::Milliseconds(250);
    absl::Duration max_backoff = absl::Seconds(5);
    absl::Duration session_refresh = absl::Seconds(1);
    client::ChannelSecurity security;  // TLS and token; plaintext by default
  };

  // Starts both threads; returns at once.
  explicit SessionLink(Options options);
  ~SessionLink();  // Stop()

  SessionLink(const SessionLink&) = delete;
  SessionLink& operator=(const SessionLink&) = delete;

  // Cancels the stream and joins the threads (bounded by the control
  // calls' 3 s deadlines). Idempotent.
  void Stop();

  // The newest decoded snapshot; null until the first arrives.
  std::shared_ptr<const Frame> Latest() const;
  LinkStatus Status() const;

  // Blocks until more than `after` snapshots have been received, the link is
  // in kNotFound, or `timeout` passes. Returns frames_received.
  uint64_t WaitForFrame(uint64_t after, absl::Duration timeout) const;

  // Key actions, queued for the control thread (never block the caller).
  void TogglePause();                   // PAUSED <-> the previous run state
  void StepOnce();                      // StepSession(1)
  void ScaleTargetRate(double factor);  // UpdateSession(target_rate * factor)

 private:
  void StreamLoop();
  void ControlLoop();
  void Notice(const std::string& text);
  // Control-thread helpers; each runs one RPC with a deadline.
  bool RefreshSession();
  void RunUpdate(const v1::UpdateSessionRequest& request, const std::string& what);

  const Options options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Sessions::Stub> stub_;

  mutable absl::Mutex mu_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  grpc::ClientContext* stream_context_ ABSL_GUARDED_BY(mu_) = nullptr;
  std::shared_ptr<const Frame> latest_ ABSL_GUARDED_BY(mu_);
  LinkStatus status_ ABSL_GUARDED_BY(mu_);
  std::deque<absl::Time> receive_times_ ABSL_GUARDED_BY(mu_);  // the last second's
  std::deque<std::function<void()>> commands_ ABSL_GUARDED_BY(mu_);
  v1::RunState resume_state_ ABSL_GUARDED_BY(mu_) = v1::RUN_STATE_RUNNING;

  std::thread stream_thread_;
  std::thread control_thread_;
};

const char* LinkStateName(LinkState state);

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_SESSION_LINK_H_
