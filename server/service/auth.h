// Bearer tokens with roles: who may call which eddy RPC.
//
// `eddyd --auth_tokens=FILE` names a token table, one token a line:
//
//   # TOKEN                             ROLE      [NAME]
//   3f9c1d0e8a7b4c2d9e1f0a3b5c7d9e1f    operator  ci-pipeline
//   b2a4c6e8d0f1a3c5e7092b4d6f8a0c2e    viewer    classroom
//
// Fields are separated by spaces or tabs; `#` starts a comment (a whole
// line, or after the fields); blank lines are ignored. ROLE is `viewer` or
// `operator`; NAME (default "line N") is what the log shows, never the
// token. A token is 16 to 512 printable ASCII characters without spaces or
// '#'. Duplicate tokens, unknown roles, a missing role, extra fields and a
// table with no token are errors that name the file and the line.
//
// Clients send `authorization: Bearer TOKEN` metadata. Roles:
//   viewer    GetSession, ListSessions, WatchSession, every Fields and
//             Studies RPC (reading and computing; nothing that changes state)
//   operator  everything (CreateSession, UpdateSession, StepSession and
//             DeleteSession too)
// Health (grpc.health.v1) and reflection are not checked: probes and
// grpcurl need no token.
//
// Secrets: the table keeps SHA-256 digests of the tokens, not the tokens. A
// presented token is hashed and compared with every digest by CRYPTO_memcmp
// (OpenSSL's constant-time comparison), all of them every time, so neither
// the time of a refusal nor of an acceptance tells which entry matched or
// how much of a token was right, and a token's length is not revealed.
//
// Example:
//   absl::StatusOr<TokenTable> table = LoadTokenTable("/etc/eddy/tokens");
//   Authorizer auth;
//   auth.Replace(std::move(*table));
//   grpc::Status s = auth.Check(*context, Role::kOperator, "DeleteSession");
//   if (!s.ok()) return s;

#ifndef EDDY_SERVER_SERVICE_AUTH_H_
#define EDDY_SERVER_SERVICE_AUTH_H_

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "grpcpp/server_context.h"
#include "grpcpp/support/status.h"

namespace eddy::service {

// What a token may do; an operator may do everything a viewer may.
enum class Role { kViewer, kOperator };

// "viewer" or "operator".
const char* RoleName(Role role);

// One line of a token table.
struct TokenEntry {
  std::array<uint8_t, 32> digest;  // SHA-256 of the token
  Role role = Role::kViewer;
  std::string name;  // for logs; never the token
};

// The tokens of one token file.
struct TokenTable {
  std::vector<TokenEntry> entries;
  int CountOf(Role role) const;
};

// Parses the text of a token file; `path` only names it in messages
// ("PATH:LINE: unknown role 'admin' (want viewer or operator)").
absl::StatusOr<TokenTable> ParseTokenTable(absl::string_view text, absl::string_view path);

// Reads and parses the token file at `path`.
absl::StatusOr<TokenTable> LoadTokenTable(const std::string& path);

// The SHA-256 digest of `token`.
std::array<uint8_t, 32> TokenDigest(absl::string_view token);

// Decides whether a call may run. Without a table (Replace never called)
// every call is allowed: eddyd without --auth_tokens.
//
// Thread-safe: Check runs on gRPC's threads while Replace (SIGHUP) swaps
// the table; a call sees the old table or the new one, never a mixture.
class Authorizer {
 public:
  Authorizer() = default;
  Authorizer(const Authorizer&) = delete;
  Authorizer& operator=(const Authorizer&) = delete;

  // Installs `table` for every call that starts from now on.
  void Replace(TokenTable table);

  // True once a table is installed.
  bool enabled() const;

  // OK if the call's bearer token has at least `needed`. UNAUTHENTICATED
  // when the `authorization` metadata is missing, is not "Bearer TOKEN" or
  // names no token of the table; PERMISSION_DENIED (naming the token's NAME
  // and role, and `rpc`) when the token's role is too low. Never quotes the
  // token presented.
  grpc::Status Check(const grpc::ServerContextBase& context, Role needed,
                     absl::string_view rpc) const;

 private:
  std::shared_ptr<const TokenTable> table() const;

  mutable absl::Mutex mu_;
  std::shared_ptr<const TokenTable> table_ ABSL_GUARDED_BY(mu_);
};

// Checks `auth` when it is not null (services built without one allow
// every call, as eddyd does without --auth_tokens).
inline grpc::Status Authorize(const Authorizer* auth, const grpc::ServerContextBase& context,
                              Role needed, absl::string_view rpc) {
  return auth == nullptr ? grpc::Status::OK : auth->Check(context, needed, rpc);
}

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_AUTH_H_
