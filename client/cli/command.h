// CommandContext: what every eddy command gets — the global options, the
// output streams, a lazily created channel, deadlines, and the one place
// that turns failures into messages and exit codes.
//
// Exit codes (see kExit*): 0 ok, 1 a local failure (a file that cannot be
// written or read, a server that is up but not SERVING), 2 a usage error,
// 64 + the gRPC status code when an RPC fails (NOT_FOUND = 69,
// UNAVAILABLE = 78, DEADLINE_EXCEEDED = 68, INVALID_ARGUMENT = 67, ...).

#ifndef EDDY_CLIENT_CLI_COMMAND_H_
#define EDDY_CLIENT_CLI_COMMAND_H_

#include <chrono>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/cli/flags.h"
#include "client/common/channel_security.h"
#include "google/protobuf/message.h"
#include "grpcpp/grpcpp.h"

namespace eddy::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kExitRpcBase = 64;

// "OK", "NOT_FOUND", ... for a gRPC status code.
const char* StatusCodeName(grpc::StatusCode code);

// A --timeout of this many seconds or more (up to inf) means no deadline:
// 1e9 s is about 32 years, and a larger count of microseconds from now
// would overflow the clock's 64-bit nanoseconds.
constexpr double kNoDeadlineTimeout = 1e9;

// Options accepted before the command and by every command.
struct GlobalOptions {
  std::string server;  // host:port; from --server, $EDDY_SERVER or localhost:50051
  // Where `server` came from, for messages: "--server" or "$EDDY_SERVER".
  std::string server_origin = "--server";
  double timeout = 30;  // seconds, every unary call; >= kNoDeadlineTimeout: none
  bool json = false;    // protobuf JSON output
  // --tls-ca, --tls-cert, --tls-key, --tls-server-name, --token-file; the
  // environment fills what is not given (client/common/channel_security.h).
  client::SecurityFlags security;
};

// Adds --server, --timeout, --json and the security flags bound to *options.
void AddGlobalFlags(FlagSet& flags, GlobalOptions* options);

// INVALID_ARGUMENT naming the option if the server address is empty or
// contains whitespace, or the timeout is not > 0 (NaN included).
absl::Status ValidateGlobals(const GlobalOptions& options);

class CommandContext {
 public:
  // `interactive`: stderr is a terminal (live status and progress lines).
  CommandContext(GlobalOptions globals, std::ostream& out, std::ostream& err, bool interactive);

  GlobalOptions& globals() { return globals_; }
  std::ostream& out() { return out_; }
  std::ostream& err() { return err_; }
  bool interactive() const { return interactive_; }
  bool json() const { return globals_.json; }

  // The channel for stateless calls to globals().server, created on first
  // use (TLS and token as the security flags say, plaintext by default; no
  // message size cap on receive: the server enforces its limits;
  // round_robin over every address a DNS name resolves to).
  std::shared_ptr<grpc::Channel> Channel();
  // The channel for calls about session `id`: to its owning replica when
  // the id names one (client/common/routing.h), else Channel(); the same
  // security as Channel().
  std::shared_ptr<grpc::Channel> SessionChannel(const std::string& id);

  // A ClientContext with the unary deadline, now + globals().timeout, or
  // none (gRPC's infinite future) from kNoDeadlineTimeout on.
  std::unique_ptr<grpc::ClientContext> UnaryContext() const;

  // Prints "eddy: <CODE_NAME>: <message>" to stderr and returns 64 + code.
  int RpcError(const grpc::Status& status);
  // Prints "eddy: <command>: <message>", the usage line and a pointer to
  // --help; returns 2.
  int UsageError(const FlagSet& flags, const std::string& message);
  int UsageError(const FlagSet& flags, const absl::Status& status);
  // Prints "eddy: <message>"; returns 1.
  int Failure(const std::string& message);
  int Failure(const absl::Status& status);

  // Parses a command's flags and loads the security files. Returns -1 to go
  // on, or the exit code to return now (0 after printing --help, 2 on a
  // usage error, 1 when a certificate, key or token file cannot be read).
  int ParseFlags(FlagSet& flags, const std::vector<std::string>& args,
                 std::vector<std::string>* positional);
  // ParseFlags for a command without operands: any operand is a usage error.
  int ParseFlagsOnly(FlagSet& flags, const std::vector<std::string>& args);
  // ParseFlags for a command about one session: exactly one SESSION
  // operand, stored in *id.
  int ParseFlagsAndSession(FlagSet& flags, const std::vector<std::string>& args, std::string* id);

  // Calls a unary RPC of a generated stub with UnaryContext():
  //   ctx.Call(*stub, &v1::Sessions::Stub::GetSession, request, &session)
  template <typename Stub, typename Request, typename Response>
  grpc::Status Call(Stub& stub,
                    grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&, Response*),
                    const Request& request, Response* response) const {
    std::unique_ptr<grpc::ClientContext> context = UnaryContext();
    return (stub.*method)(context.get(), request, response);
  }
  // Call() inside WithProgress(label, ...), for calls that may take a while.
  template <typename Stub, typename Request, typename Response>
  grpc::Status CallWithProgress(const std::string& label, Stub& stub,
                                grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                                             Response*),
                                const Request& request, Response* response) {
    return WithProgress(label, [&] { return Call(stub, method, request, response); });
  }

  // One protobuf JSON object on one line of out().
  void PrintJson(const google::protobuf::Message& message);

  // Runs `call` (a blocking RPC) on another thread; while it runs and stderr
  // is a terminal, shows "<label>: 1.2 s" on stderr. Returns its status.
  grpc::Status WithProgress(const std::string& label, const std::function<grpc::Status()>& call);

  // Writes "\r<text>\x1b[K" to stderr when interactive (a live status line).
  void Status(const std::string& text);
  // Ends a live status line, if one was shown.
  void ClearStatus();

 private:
  GlobalOptions globals_;
  std::ostream& out_;
  std::ostream& err_;
  bool interactive_;
  bool status_shown_ = false;
  client::ChannelSecurity security_;  // loaded by ParseFlags
  std::shared_ptr<grpc::Channel> channel_;
  std::string session_target_;
  std::shared_ptr<grpc::Channel> session_channel_;
};

// Protobuf JSON of one message on one line (MessageToJsonString).
std::string ToJson(const google::protobuf::Message& message);

// An aligned text table: the first row is the header; columns whose cells
// (after the header) all look numeric are right-aligned.
class Table {
 public:
  void AddRow(std::vector<std::string> cells);
  void Print(std::ostream& out) const;

 private:
  std::vector<std::vector<std::string>> rows_;
};

// Formatting helpers for tables: %.4g-style numbers, NaN as "-".
std::string FormatNumber(double value, int precision = 4);
std::string FormatScientific(double value);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_COMMAND_H_
