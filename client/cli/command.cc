#include "client/cli/command.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/common/routing.h"
#include "client/common/status_name.h"
#include "google/protobuf/util/json_util.h"

namespace eddy::cli {

const char* StatusCodeName(grpc::StatusCode code) {
  return client::StatusCodeName(static_cast<int>(code));
}

void AddGlobalFlags(FlagSet& flags, GlobalOptions* options) {
  flags.AddString("server", &options->server, "eddyd address; also $EDDY_SERVER", "HOST:PORT",
                  "$EDDY_SERVER or localhost:50051");
  flags.AddDouble("timeout", &options->timeout,
                  "deadline of every unary call, > 0; 1e9 or more (or inf) = no deadline",
                  "SECONDS");
  flags.AddBool("json", &options->json, "print protobuf JSON (one object per line)");
  client::SecurityFlags& security = options->security;
  flags.AddString("tls-ca", &security.tls_ca,
                  "use TLS, trusting the CA certificates in FILE (PEM); also $EDDY_TLS_CA", "FILE",
                  "$EDDY_TLS_CA or plaintext");
  flags.AddString("tls-cert", &security.tls_cert,
                  "client certificate for mTLS (PEM, with --tls-key); also $EDDY_TLS_CERT", "FILE",
                  "$EDDY_TLS_CERT or none");
  flags.AddString("tls-key", &security.tls_key,
                  "private key of --tls-cert (PEM); also $EDDY_TLS_KEY", "FILE",
                  "$EDDY_TLS_KEY or none");
  flags.AddString("tls-server-name", &security.tls_server_name,
                  "name to check in the server's certificate instead of the --server host; "
                  "also $EDDY_TLS_SERVER_NAME",
                  "NAME", "$EDDY_TLS_SERVER_NAME or the host");
  flags.AddString("token-file", &security.token_file,
                  "send the bearer token in FILE on every call; also $EDDY_TOKEN (the token "
                  "itself) or $EDDY_TOKEN_FILE",
                  "FILE", "$EDDY_TOKEN, $EDDY_TOKEN_FILE or none");
}

absl::Status ValidateGlobals(const GlobalOptions& options) {
  const bool blank = absl::StripAsciiWhitespace(options.server).empty();
  const bool spaced = std::any_of(options.server.begin(), options.server.end(),
                                  [](unsigned char c) { return absl::ascii_isspace(c); });
  if (blank || spaced) {
    return absl::InvalidArgumentError(
        absl::StrCat(options.server_origin, ": '", options.server, "' is not an address",
                     blank ? "" : " (it contains whitespace)", "; expected HOST:PORT"));
  }
  if (!(options.timeout > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--timeout must be > 0 seconds, got ", options.timeout));
  }
  return absl::OkStatus();
}

CommandContext::CommandContext(GlobalOptions globals, std::ostream& out, std::ostream& err,
                               bool interactive)
    : globals_(std::move(globals)), out_(out), err_(err), interactive_(interactive) {}

namespace {

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const client::ChannelSecurity& security) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(-1);
  args.SetMaxSendMessageSize(-1);
  args.SetLoadBalancingPolicyName("round_robin");
  return client::MakeChannel(target, security, args);
}

}  // namespace

std::shared_ptr<grpc::Channel> CommandContext::Channel() {
  if (channel_ == nullptr)
    channel_ = MakeChannel(client::StatelessTarget(globals_.server), security_);
  return channel_;
}

std::shared_ptr<grpc::Channel> CommandContext::SessionChannel(const std::string& id) {
  const std::string target = client::SessionTarget(globals_.server, id);
  if (target == globals_.server) return Channel();
  if (session_channel_ == nullptr || session_target_ != target) {
    session_target_ = target;
    session_channel_ = MakeChannel(target, security_);
  }
  return session_channel_;
}

std::unique_ptr<grpc::ClientContext> CommandContext::UnaryContext() const {
  auto context = std::make_unique<grpc::ClientContext>();
  if (globals_.timeout >= kNoDeadlineTimeout) {
    context->set_deadline(std::chrono::system_clock::time_point::max());  // gpr_inf_future
  } else {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::duration<double>(globals_.timeout)));
  }
  return context;
}

int CommandContext::RpcError(const grpc::Status& status) {
  ClearStatus();
  std::string message = status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    absl::StrAppend(&message, " (is eddyd running at ", globals_.server, "?)");
  } else if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    absl::StrAppend(&message, " (after --timeout ", globals_.timeout, " s)");
  }
  err_ << "eddy: " << StatusCodeName(status.error_code()) << ": " << message << "\n";
  return kExitRpcBase + static_cast<int>(status.error_code());
}

int CommandContext::UsageError(const FlagSet& flags, const std::string& message) {
  ClearStatus();
  // The usage line starts with "eddy <command words>", then operands in
  // capitals or [brackets].
  std::string command;
  for (absl::string_view word : absl::StrSplit(flags.usage(), ' ')) {
    if (word.empty() || word[0] == '[' || word[0] == '-' || absl::ascii_isupper(word[0]) ||
        word.find('|') != absl::string_view::npos) {
      break;
    }
    absl::StrAppend(&command, command.empty() ? "" : " ", word);
  }
  err_ << command << ": " << message << "\n"
       << "usage: " << flags.usage() << "\n"
       << "Run '" << command << " --help' for every flag and its default.\n";
  return kExitUsage;
}

int CommandContext::UsageError(const FlagSet& flags, const absl::Status& status) {
  return UsageError(flags, std::string(status.message()));
}

int CommandContext::Failure(const std::string& message) {
  ClearStatus();
  err_ << "eddy: " << message << "\n";
  return kExitFailure;
}

int CommandContext::Failure(const absl::Status& status) {
  return Failure(std::string(status.message()));
}

int CommandContext::ParseFlags(FlagSet& flags, const std::vector<std::string>& args,
                               std::vector<std::string>* positional) {
  AddGlobalFlags(flags, &globals_);
  absl::Status parsed = flags.Parse(args, positional);
  if (flags.help_requested()) {
    out_ << flags.Help();
    return kExitOk;
  }
  if (!parsed.ok()) return UsageError(flags, std::string(parsed.message()));
  if (flags.IsSet("server")) globals_.server_origin = "--server";
  if (absl::Status s = ValidateGlobals(globals_); !s.ok()) {
    return UsageError(flags, std::string(s.message()));
  }
  absl::StatusOr<client::ChannelSecurity> security = client::LoadChannelSecurity(globals_.security);
  if (!security.ok()) {
    if (absl::IsInvalidArgument(security.status())) return UsageError(flags, security.status());
    return Failure(security.status());
  }
  security_ = std::move(*security);
  return -1;
}

int CommandContext::ParseFlagsOnly(FlagSet& flags, const std::vector<std::string>& args) {
  std::vector<std::string> positional;
  if (int code = ParseFlags(flags, args, &positional); code >= 0) return code;
  if (!positional.empty()) return UsageError(flags, "unexpected argument '" + positional[0] + "'");
  return -1;
}

int CommandContext::ParseFlagsAndSession(FlagSet& flags, const std::vector<std::string>& args,
                                         std::string* id) {
  std::vector<std::string> positional;
  if (int code = ParseFlags(flags, args, &positional); code >= 0) return code;
  if (positional.empty()) return UsageError(flags, "missing the SESSION id (s-...)");
  if (positional.size() > 1) {
    return UsageError(flags, "unexpected argument '" + positional[1] + "'");
  }
  *id = positional[0];
  return -1;
}

std::string ToJson(const google::protobuf::Message& message) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = false;
  (void)google::protobuf::util::MessageToJsonString(message, &json, options);
  return json;
}

void CommandContext::PrintJson(const google::protobuf::Message& message) {
  out_ << ToJson(message) << "\n";
}

grpc::Status CommandContext::WithProgress(const std::string& label,
                                          const std::function<grpc::Status()>& call) {
  if (!interactive_) return call();
  std::atomic<bool> done{false};
  grpc::Status status;
  std::thread worker([&] {
    status = call();
    done = true;
  });
  const auto start = std::chrono::steady_clock::now();
  while (!done) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > 0.5 && !done) Status(absl::StrFormat("%s: %.1f s", label, elapsed));
  }
  worker.join();
  ClearStatus();
  return status;
}

void CommandContext::Status(const std::string& text) {
  if (!interactive_) return;
  err_ << "\r" << text << "\x1b[K" << std::flush;
  status_shown_ = true;
}

void CommandContext::ClearStatus() {
  if (!status_shown_) return;
  err_ << "\r\x1b[K" << std::flush;
  status_shown_ = false;
}

void Table::AddRow(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }

namespace {

bool LooksNumeric(const std::string& s) {
  if (s.empty() || s == "-") return true;
  for (char c : s) {
    if (!absl::ascii_isdigit(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '+' &&
        c != 'e' && c != 'x' && c != '%' && c != 'n' && c != 'a' && c != 'i' && c != 'f') {
      return false;
    }
  }
  return absl::ascii_isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-' || s[0] == '+' ||
         s == "nan" || s == "inf";
}

}  // namespace

void Table::Print(std::ostream& out) const {
  size_t columns = 0;
  for (const auto& row : rows_) columns = std::max(columns, row.size());
  std::vector<size_t> width(columns, 0);
  std::vector<bool> numeric(columns, true);
  for (size_t r = 0; r < rows_.size(); ++r) {
    for (size_t c = 0; c < rows_[r].size(); ++c) {
      width[c] = std::max(width[c], rows_[r][c].size());
      if (r > 0 && !LooksNumeric(rows_[r][c])) numeric[c] = false;
    }
  }
  for (const auto& row : rows_) {
    std::string line;
    for (size_t c = 0; c < row.size(); ++c) {
      const std::string& cell = row[c];
      const std::string pad(width[c] - cell.size(), ' ');
      if (c > 0) line += "  ";
      if (numeric[c] && c > 0) {
        line += pad + cell;
      } else {
        line += cell + (c + 1 < row.size() ? pad : "");
      }
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out << line << "\n";
  }
}

std::string FormatNumber(double value, int precision) {
  if (std::isnan(value)) return "-";
  return absl::StrFormat("%.*g", precision, value);
}

std::string FormatScientific(double value) {
  if (std::isnan(value)) return "-";
  return absl::StrFormat("%.3e", value);
}

}  // namespace eddy::cli
