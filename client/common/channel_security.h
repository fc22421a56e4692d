// How eddy's clients secure their channels: TLS (optionally with a client
// certificate, mTLS) and a bearer token, shared by eddy and eddy-view so
// that every channel a client opens — to the server it was given and to the
// replica that owns a session (routing.h) — carries the same credentials.
//
// Sources, a flag winning over its environment variable:
//   --tls-ca FILE           $EDDY_TLS_CA           PEM CA certificates to trust
//   --tls-cert FILE         $EDDY_TLS_CERT         client certificate chain (mTLS)
//   --tls-key FILE          $EDDY_TLS_KEY          its private key (mTLS)
//   --tls-server-name NAME  $EDDY_TLS_SERVER_NAME  name to check in the server's
//                                                  certificate instead of the host
//   --token-file FILE       $EDDY_TOKEN (the token itself) or $EDDY_TOKEN_FILE
// Any TLS option turns TLS on (without a CA, gRPC's default roots are
// trusted); none of them means plaintext, the default. The token is sent
// as `authorization: Bearer TOKEN` on every call, with or without TLS
// (without TLS it crosses the network readable: use TLS off loopback).
//
// Example:
//   SecurityFlags flags;           // bound to the command line
//   absl::StatusOr<ChannelSecurity> security = LoadChannelSecurity(flags);
//   std::shared_ptr<grpc::Channel> channel =
//       MakeChannel("localhost:50051", *security, grpc::ChannelArguments());

#ifndef EDDY_CLIENT_COMMON_CHANNEL_SECURITY_H_
#define EDDY_CLIENT_COMMON_CHANNEL_SECURITY_H_

#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/channel.h"
#include "grpcpp/support/channel_arguments.h"

namespace eddy::client {

// The security options as given on a command line; empty = not given.
struct SecurityFlags {
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string tls_server_name;
  std::string token_file;
};

// What channels are made with: the files' contents, read once.
struct ChannelSecurity {
  bool tls = false;
  std::string root_certs;   // PEM; empty (with tls) = gRPC's default roots
  std::string cert_chain;   // mTLS client certificate; with private_key
  std::string private_key;  //
  std::string server_name;  // overrides the target's host in the certificate check
  std::string token;        // bearer token; empty = none
};

// Looks an environment variable up; null if unset. std::getenv by default.
using EnvLookup = std::function<const char*(const char* name)>;

// Merges `flags` with the environment (flags win; an empty variable counts
// as unset) and reads the files. INVALID_ARGUMENT naming the flag or
// variable for a certificate without its key (or the reverse), both
// $EDDY_TOKEN and $EDDY_TOKEN_FILE set, or a token file that does not hold
// exactly one word; NOT_FOUND / PERMISSION_DENIED / INTERNAL naming it and
// the file when a file cannot be read.
absl::StatusOr<ChannelSecurity> LoadChannelSecurity(const SecurityFlags& flags,
                                                    const EnvLookup& env = nullptr);

// A channel to `target` with `security` (TLS or plaintext; the token on
// every call) and `args` (the server-name override is added to them).
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ChannelSecurity& security,
                                           grpc::ChannelArguments args);

}  // namespace eddy::client

#endif  // EDDY_CLIENT_COMMON_CHANNEL_SECURITY_H_
