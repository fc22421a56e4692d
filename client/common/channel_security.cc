#include "client/common/channel_security.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/client_interceptor.h"

namespace eddy::client {
namespace {

// One option's value and where it came from ("--tls-ca" or "$EDDY_TLS_CA").
struct Source {
  std::string value;
  std::string origin;
  bool set() const { return !value.empty(); }
};

Source Pick(const std::string& flag_value, const char* flag, const char* variable,
            const EnvLookup& env) {
  if (!flag_value.empty()) return {flag_value, flag};
  const char* v = env(variable);
  if (v != nullptr && *v != '\0') return {v, absl::StrCat("$", variable)};
  return {};
}

absl::StatusOr<std::string> ReadFile(const Source& source) {
  std::ifstream in(source.value, std::ios::binary);
  if (!in) {
    const int error = errno;
    const std::string message =
        absl::StrCat(source.origin, ": cannot read ", source.value, ": ", std::strerror(error));
    if (error == ENOENT) return absl::NotFoundError(message);
    if (error == EACCES) return absl::PermissionDeniedError(message);
    return absl::InternalError(message);
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    return absl::InternalError(absl::StrCat(source.origin, ": cannot read ", source.value));
  }
  return text.str();
}

// True if `token` is one non-empty word.
bool IsOneWord(const std::string& token) {
  if (token.empty()) return false;
  for (char c : token) {
    if (absl::ascii_isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

// The token in a token file: its one word, surrounding whitespace (the
// final newline) dropped.
absl::StatusOr<std::string> ReadToken(const Source& source) {
  absl::StatusOr<std::string> text = ReadFile(source);
  if (!text.ok()) return text.status();
  std::string token(absl::StripAsciiWhitespace(*text));
  if (!IsOneWord(token)) {
    return absl::InvalidArgumentError(absl::StrCat(source.origin, ": the token file ", source.value,
                                                   " must hold one word, the token",
                                                   token.empty() ? " (it is empty)" : ""));
  }
  return token;
}

// Adds `authorization: Bearer TOKEN` to every call's initial metadata.
class BearerTokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit BearerTokenInterceptor(const std::string* header) : header_(header) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", *header_});
    }
    methods->Proceed();
  }

 private:
  const std::string* header_;  // owned by the factory, which the channel keeps
};

class BearerTokenInterceptorFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerTokenInterceptorFactory(const std::string& token)
      : header_(absl::StrCat("Bearer ", token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerTokenInterceptor(&header_);
  }

 private:
  const std::string header_;
};

}  // namespace

absl::StatusOr<ChannelSecurity> LoadChannelSecurity(const SecurityFlags& flags,
                                                    const EnvLookup& env_lookup) {
  const EnvLookup env = env_lookup ? env_lookup : [](const char* name) {
    return static_cast<const char*>(std::getenv(name));
  };
  const Source ca = Pick(flags.tls_ca, "--tls-ca", "EDDY_TLS_CA", env);
  const Source cert = Pick(flags.tls_cert, "--tls-cert", "EDDY_TLS_CERT", env);
  const Source key = Pick(flags.tls_key, "--tls-key", "EDDY_TLS_KEY", env);
  const Source name = Pick(flags.tls_server_name, "--tls-server-name", "EDDY_TLS_SERVER_NAME", env);
  ChannelSecurity security;
  if (cert.set() != key.set()) {
    return absl::InvalidArgumentError(
        cert.set()
            ? absl::StrCat(cert.origin, " needs a key too (--tls-key or $EDDY_TLS_KEY)")
            : absl::StrCat(key.origin, " needs a certificate too (--tls-cert or $EDDY_TLS_CERT)"));
  }
  security.tls = ca.set() || cert.set() || name.set();
  if (ca.set()) {
    absl::StatusOr<std::string> text = ReadFile(ca);
    if (!text.ok()) return text.status();
    security.root_certs = std::move(*text);
  }
  if (cert.set()) {
    absl::StatusOr<std::string> chain = ReadFile(cert);
    if (!chain.ok()) return chain.status();
    absl::StatusOr<std::string> private_key = ReadFile(key);
    if (!private_key.ok()) return private_key.status();
    security.cert_chain = std::move(*chain);
    security.private_key = std::move(*private_key);
  }
  security.server_name = name.value;

  const Source literal = Pick("", "", "EDDY_TOKEN", env);
  const Source file = Pick(flags.token_file, "--token-file", "EDDY_TOKEN_FILE", env);
  if (flags.token_file.empty() && literal.set() && file.set()) {
    return absl::InvalidArgumentError(
        "both $EDDY_TOKEN and $EDDY_TOKEN_FILE are set; unset one (or pass --token-file)");
  }
  if (!flags.token_file.empty() || !literal.set()) {
    if (file.set()) {
      absl::StatusOr<std::string> token = ReadToken(file);
      if (!token.ok()) return token.status();
      security.token = std::move(*token);
    }
  } else {
    security.token = std::string(absl::StripAsciiWhitespace(literal.value));
    if (!IsOneWord(security.token)) {
      return absl::InvalidArgumentError("$EDDY_TOKEN must be one word, the token itself");
    }
  }
  return security;
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ChannelSecurity& security,
                                           grpc::ChannelArguments args) {
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (security.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = security.root_certs;
    ssl.pem_cert_chain = security.cert_chain;
    ssl.pem_private_key = security.private_key;
    credentials = grpc::SslCredentials(ssl);
    if (!security.server_name.empty()) args.SetSslTargetNameOverride(security.server_name);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  if (!security.token.empty()) {
    interceptors.push_back(std::make_unique<BearerTokenInterceptorFactory>(security.token));
  }
  return grpc::experimental::CreateCustomChannelWithInterceptors(target, credentials, args,
                                                                 std::move(interceptors));
}

}  // namespace eddy::client
