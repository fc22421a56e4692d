// WatchStream: runs one WatchSession stream to completion — until `frames`
// snapshots, the server ending it, or Ctrl-C (SIGINT cancels the call; the
// command then exits 0 after its summary).

#ifndef EDDY_CLIENT_CLI_STREAM_H_
#define EDDY_CLIENT_CLI_STREAM_H_

#include <cstdint>
#include <functional>

#include "absl/status/status.h"
#include "client/cli/command.h"
#include "eddy/v1/sessions.pb.h"

namespace eddy::cli {

struct StreamResult {
  grpc::Status status;       // OK when it ended by frames or Ctrl-C
  uint64_t received = 0;     // snapshots
  uint64_t skipped = 0;      // sum of Snapshot.skipped
  double seconds = 0;        // wall time from the first request
  bool interrupted = false;  // by SIGINT
  absl::Status local;        // the callback's failure, if it stopped the stream
};

// Streams `request`; calls on_snapshot for each snapshot (a non-OK status
// stops the stream and is returned in `local`). frames = 0: no limit. The
// SIGINT handler is installed only for the duration of the call.
StreamResult WatchStream(CommandContext& ctx, const v1::WatchSessionRequest& request,
                         int64_t frames,
                         const std::function<absl::Status(const v1::Snapshot&)>& on_snapshot);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_STREAM_H_
