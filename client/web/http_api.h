// HttpApi: what eddy-web answers over plain HTTP — the page's files and
// JSON endpoints that turn into eddyd calls. Independent of the socket
// layer (gateway_server.h), so tests call Handle directly.
//
//   GET  /                       the session list page (index.html)
//   GET  /sessions/ID            the viewer page of session ID
//   GET  /assets/NAME            an embedded file (viewer.js, ...)
//   GET  /healthz                "ok"
//   GET  /api/sessions           ListSessions: {"sessions": [Session...]}
//   POST /api/sessions           CreateSession from parameters (below)
//   GET  /api/session?id=ID      GetSession
//   POST /api/session/update?id=ID&run_state=paused|running|fast&target_rate=X
//   POST /api/session/step?id=ID&steps=N
//   GET  /api/stats              the gateway's counters
//   GET  /ws?id=ID&rate=HZ&max_particles=N&encoding=float32|quantized16
//                                the WebSocket (gateway_server.cc upgrades it;
//                                ParseWatchOptions checks its parameters)
//
// Parameters come from the query string and, for POST, from an
// application/x-www-form-urlencoded body. Sessions are protobuf's JSON of
// eddy.v1.Session with the proto's field names (64-bit integers are
// strings, as proto3 JSON has them). Errors are {"error": "...", "code":
// "NOT_FOUND"} with 400 (bad parameter), 404 (unknown path or session),
// 405, 409 (FAILED_PRECONDITION), 429 (RESOURCE_EXHAUSTED), 401/403, 502
// (eddyd unreachable) or 504 (deadline).
//
// Thread-safety: Handle may be called from any thread; it blocks for the
// eddyd call (deadline 5 s), so callers run it off their I/O threads.

#ifndef EDDY_CLIENT_WEB_HTTP_API_H_
#define EDDY_CLIENT_WEB_HTTP_API_H_

#include <functional>
#include <map>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "client/web/eddyd_channels.h"
#include "client/web/watch_hub.h"

namespace eddy::web {

struct HttpReply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

// Query or form parameters, percent- and '+'-decoded. INVALID_ARGUMENT for
// a bad %-escape.
using Params = std::map<std::string, std::string>;
absl::StatusOr<Params> ParseParams(absl::string_view encoded);

// Splits "/path?query" into its decoded path and parameters.
absl::Status SplitTarget(absl::string_view target, std::string* path, Params* params);

// The options of a /ws request: id (required, at most 256 bytes), rate
// (0, 1000] default 30, max_particles [0, 1e9] default 0 = all, encoding
// float32 | quantized16 (default). INVALID_ARGUMENT naming the parameter.
absl::StatusOr<WatchOptions> ParseWatchOptions(const Params& params);

// The HTTP status for a gRPC/absl code (INVALID_ARGUMENT -> 400, ...).
int HttpStatusFor(absl::StatusCode code);
HttpReply ErrorReply(const absl::Status& status);

class HttpApi {
 public:
  // `channels` and `stats` outlive the HttpApi; stats() is the body of
  // /api/stats (a JSON object).
  HttpApi(EddydChannels* channels, std::function<std::string()> stats);

  HttpReply Handle(absl::string_view method, absl::string_view target, absl::string_view body);

 private:
  HttpReply Asset(absl::string_view name);
  HttpReply ListSessions();
  HttpReply CreateSession(const Params& params);
  HttpReply GetSession(const Params& params);
  HttpReply UpdateSession(const Params& params);
  HttpReply StepSession(const Params& params);

  EddydChannels* const channels_;
  const std::function<std::string()> stats_;
};

}  // namespace eddy::web

#endif  // EDDY_CLIENT_WEB_HTTP_API_H_
