// TLS for eddyd: certificate files checked at start, served to every new
// connection, and replaced on SIGHUP without a restart.
//
// `eddyd --tls_cert=FILE --tls_key=FILE` serves TLS only (PEM files: the
// certificate chain, leaf first, and its private key, unencrypted);
// `--tls_client_ca=FILE` also requires every client to present a
// certificate that chains to one of the CA certificates in FILE (mTLS).
//
// Validation. LoadTlsMaterial parses each file with OpenSSL (the library
// Debian's gRPC links, so a file it accepts is one gRPC's handshaker
// accepts) and checks that the key belongs to the leaf certificate
// (X509_check_private_key). A file that cannot be read or parsed, or a key
// that does not match, is an error naming the file and the reason.
//
// Rotation. ServerTls hands gRPC a certificate *fetcher*
// (grpc_ssl_server_credentials_create_options_using_config_fetcher): gRPC
// asks it at every TLS handshake whether the certificates changed. Reload
// re-reads and re-validates all the files and, only if every one is good,
// swaps the whole set (key, chain and client CA together) under a mutex;
// the next handshake then uses it, and established connections keep the
// certificate they were opened with. A bad file leaves the set in use
// untouched. No copy of the key is written anywhere.
//
// Why not grpc::experimental::TlsServerCredentials with a
// FileWatcherCertificateProvider: that provider re-reads files on its own
// timer (an interval in whole seconds), not at SIGHUP, and reads the key
// and the chain as two files, so eddyd would have to keep private copies of
// the validated key on disk and a poll between the replacement of the two
// files could pick up a mismatched pair. The fetcher is asked at the
// handshake itself and gets the pair in one piece from memory. It is a
// C-core API; gRPC 1.51's C++ API wraps a C credentials object only by
// overriding ServerCredentials::AddPortToServer (what
// grpc::InsecureServerCredentials does itself), which tls.cc does. A gRPC
// upgrade that removes that hook fails to compile here; it does not break
// silently.
//
// Example:
//   absl::StatusOr<std::unique_ptr<ServerTls>> tls = ServerTls::Create(files);
//   builder.AddListeningPort(address, (*tls)->Credentials(), &port);
//   ...
//   absl::Status reloaded = (*tls)->Reload();   // on SIGHUP

#ifndef EDDY_SERVER_SERVICE_TLS_H_
#define EDDY_SERVER_SERVICE_TLS_H_

#include <grpc/grpc_security.h>

#include <cstdint>
#include <memory>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "grpcpp/security/server_credentials.h"

namespace eddy::service {

// Where the PEM files are.
struct TlsFiles {
  std::string cert;       // certificate chain, leaf first
  std::string key;        // the leaf's private key (not encrypted)
  std::string client_ca;  // CA certificates for client certificates; empty = no mTLS
};

// The validated contents of TlsFiles.
struct TlsMaterial {
  std::string cert_chain;
  std::string private_key;
  std::string client_ca;  // empty without mTLS
  // For logs: the leaf's subject and expiry, e.g.
  // "CN=eddyd, valid until Dec 13 06:47:35 2027 GMT". Never key material.
  std::string summary;
};

// Reads and validates the files. INVALID_ARGUMENT (or the read error)
// naming the file and why: not PEM, no certificate, no key, an encrypted
// key, a key that does not match the certificate, a CA file with no
// certificate.
absl::StatusOr<TlsMaterial> LoadTlsMaterial(const TlsFiles& files);

// Thread-safe.
class ServerTls {
 public:
  // Loads and validates `files` (LoadTlsMaterial's errors).
  static absl::StatusOr<std::unique_ptr<ServerTls>> Create(const TlsFiles& files);

  ServerTls(const ServerTls&) = delete;
  ServerTls& operator=(const ServerTls&) = delete;

  // Credentials for one listening port, TLS only; with a client CA,
  // client certificates are required and verified. REQUIRES: this object
  // outlives every server the credentials are added to (gRPC's fetcher
  // calls back into it at each handshake).
  std::shared_ptr<grpc::ServerCredentials> Credentials();

  // Re-reads the files. OK: new handshakes use the new certificates. An
  // error (LoadTlsMaterial's): nothing changed.
  absl::Status Reload();

  const TlsFiles& files() const { return files_; }
  bool mutual() const { return !files_.client_ca.empty(); }
  // The summary of the certificate in use.
  std::string summary() const;

 private:
  // One per Credentials(): which generation its security connector has.
  struct Fetcher {
    ServerTls* tls;
    uint64_t served = 0;  // guarded by tls->mu_
  };

  ServerTls(TlsFiles files, TlsMaterial material);
  static grpc_ssl_certificate_config_reload_status Fetch(
      void* fetcher, grpc_ssl_server_certificate_config** config);

  const TlsFiles files_;
  mutable absl::Mutex mu_;
  TlsMaterial material_ ABSL_GUARDED_BY(mu_);
  uint64_t generation_ ABSL_GUARDED_BY(mu_) = 1;
  // Fetchers live as long as this object: gRPC keeps a raw pointer to
  // them in credentials that may outlive the C++ wrapper.
  std::vector<std::unique_ptr<Fetcher>> fetchers_ ABSL_GUARDED_BY(mu_);
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_TLS_H_
