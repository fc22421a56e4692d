#include "server/service/tls.h"

#include <grpc/grpc.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <utility>

#include "absl/strings/str_cat.h"
#include "server/service/read_file.h"

namespace eddy::service {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct PkeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using BioPtr = std::unique_ptr<BIO, BioFree>;
using X509Ptr = std::unique_ptr<X509, X509Free>;
using PkeyPtr = std::unique_ptr<EVP_PKEY, PkeyFree>;

// OpenSSL's last queued error as text ("" if none); clears the queue, so one
// failure never leaks into the message of the next.
std::string OpenSslError() {
  std::string text;
  if (const unsigned long code = ERR_peek_last_error(); code != 0) {
    char buffer[256];
    ERR_error_string_n(code, buffer, sizeof buffer);
    text = absl::StrCat(" (", buffer, ")");
  }
  ERR_clear_error();
  return text;
}

BioPtr MemoryBio(const std::string& text) {
  return BioPtr(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

// Refuses to prompt for a passphrase: an encrypted key fails to load.
int NoPassphrase(char*, int, int, void*) { return 0; }

absl::Status Bad(const std::string& what, const std::string& path, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat(what, " ", path, ": ", why));
}

// The certificates of a PEM file, at least one, the first returned.
absl::StatusOr<X509Ptr> FirstCertificate(const std::string& what, const std::string& path,
                                         const std::string& pem) {
  BioPtr bio = MemoryBio(pem);
  X509Ptr first(PEM_read_bio_X509(bio.get(), nullptr, &NoPassphrase, nullptr));
  if (first == nullptr) {
    return Bad(what, path, absl::StrCat("no PEM certificate in it", OpenSslError()));
  }
  // The rest of a chain or bundle must parse too.
  while (X509Ptr next{PEM_read_bio_X509(bio.get(), nullptr, &NoPassphrase, nullptr)}) {
  }
  const unsigned long end = ERR_peek_last_error();
  if (ERR_GET_REASON(end) != PEM_R_NO_START_LINE) {
    return Bad(what, path, absl::StrCat("a certificate after the first is broken", OpenSslError()));
  }
  ERR_clear_error();
  return first;
}

std::string Describe(X509* leaf) {
  std::string subject = "?";
  if (char* line = X509_NAME_oneline(X509_get_subject_name(leaf), nullptr, 0)) {
    subject = line;
    OPENSSL_free(line);
  }
  std::string until = "?";
  BioPtr out(BIO_new(BIO_s_mem()));
  if (out != nullptr && ASN1_TIME_print(out.get(), X509_get0_notAfter(leaf)) == 1) {
    char* data = nullptr;
    const long n = BIO_get_mem_data(out.get(), &data);
    until.assign(data, static_cast<size_t>(n));
  }
  ERR_clear_error();
  const bool expired = X509_cmp_current_time(X509_get0_notAfter(leaf)) < 0;
  return absl::StrCat(subject, ", valid until ", until, expired ? " (EXPIRED)" : "");
}

// grpc::ServerCredentials over a C-core credentials object (tls.h says why).
class CoreServerCredentials final : public grpc::ServerCredentials {
 public:
  CoreServerCredentials(grpc_ssl_client_certificate_request_type request,
                        grpc_ssl_server_certificate_config_callback fetch, void* fetcher) {
    // After the base class's grpc_init.
    creds_ = grpc_ssl_server_credentials_create_with_options(
        grpc_ssl_server_credentials_create_options_using_config_fetcher(request, fetch, fetcher));
  }
  ~CoreServerCredentials() override { grpc_server_credentials_release(creds_); }

  // eddy authorizes calls in its handlers (auth.h), not here.
  void SetAuthMetadataProcessor(const std::shared_ptr<grpc::AuthMetadataProcessor>&) override {}

 private:
  // The listener takes its own reference to creds_.
  int AddPortToServer(const std::string& address, grpc_server* server) override {
    return grpc_server_add_http2_port(server, address.c_str(), creds_);
  }

  grpc_server_credentials* creds_ = nullptr;
};

}  // namespace

absl::StatusOr<TlsMaterial> LoadTlsMaterial(const TlsFiles& files) {
  TlsMaterial m;
  absl::StatusOr<std::string> cert = ReadSmallFile("TLS certificate", files.cert);
  if (!cert.ok()) return cert.status();
  absl::StatusOr<std::string> key = ReadSmallFile("TLS key", files.key);
  if (!key.ok()) return key.status();
  absl::StatusOr<X509Ptr> leaf = FirstCertificate("TLS certificate", files.cert, *cert);
  if (!leaf.ok()) return leaf.status();

  BioPtr key_bio = MemoryBio(*key);
  PkeyPtr pkey(PEM_read_bio_PrivateKey(key_bio.get(), nullptr, &NoPassphrase, nullptr));
  if (pkey == nullptr) {
    const bool encrypted = key->find("ENCRYPTED") != std::string::npos;
    return Bad("TLS key", files.key,
               absl::StrCat(encrypted ? "an encrypted private key (eddyd needs it unencrypted)"
                                      : "no PEM private key in it",
                            OpenSslError()));
  }
  if (X509_check_private_key(leaf->get(), pkey.get()) != 1) {
    return Bad("TLS key", files.key,
               absl::StrCat("does not match the certificate in ", files.cert, OpenSslError()));
  }
  if (!files.client_ca.empty()) {
    absl::StatusOr<std::string> ca = ReadSmallFile("TLS client CA", files.client_ca);
    if (!ca.ok()) return ca.status();
    absl::StatusOr<X509Ptr> first = FirstCertificate("TLS client CA", files.client_ca, *ca);
    if (!first.ok()) return first.status();
    m.client_ca = std::move(*ca);
  }
  m.summary = Describe(leaf->get());
  m.cert_chain = std::move(*cert);
  m.private_key = std::move(*key);
  return m;
}

absl::StatusOr<std::unique_ptr<ServerTls>> ServerTls::Create(const TlsFiles& files) {
  absl::StatusOr<TlsMaterial> material = LoadTlsMaterial(files);
  if (!material.ok()) return material.status();
  return std::unique_ptr<ServerTls>(new ServerTls(files, std::move(*material)));
}

ServerTls::ServerTls(TlsFiles files, TlsMaterial material)
    : files_(std::move(files)), material_(std::move(material)) {}

std::shared_ptr<grpc::ServerCredentials> ServerTls::Credentials() {
  Fetcher* fetcher = nullptr;
  {
    absl::MutexLock lock(&mu_);
    fetchers_.push_back(std::make_unique<Fetcher>(Fetcher{this}));
    fetcher = fetchers_.back().get();
  }
  const grpc_ssl_client_certificate_request_type request =
      mutual() ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
               : GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE;
  return std::make_shared<CoreServerCredentials>(request, &ServerTls::Fetch, fetcher);
}

absl::Status ServerTls::Reload() {
  absl::StatusOr<TlsMaterial> material = LoadTlsMaterial(files_);
  if (!material.ok()) return material.status();
  absl::MutexLock lock(&mu_);
  material_ = std::move(*material);
  ++generation_;
  return absl::OkStatus();
}

std::string ServerTls::summary() const {
  absl::MutexLock lock(&mu_);
  return material_.summary;
}

// Called by gRPC when a security connector is created and at every
// handshake, on gRPC's threads.
grpc_ssl_certificate_config_reload_status ServerTls::Fetch(
    void* arg, grpc_ssl_server_certificate_config** config) {
  Fetcher* fetcher = static_cast<Fetcher*>(arg);
  ServerTls* tls = fetcher->tls;
  absl::MutexLock lock(&tls->mu_);
  if (fetcher->served == tls->generation_) return GRPC_SSL_CERTIFICATE_CONFIG_RELOAD_UNCHANGED;
  const TlsMaterial& m = tls->material_;
  grpc_ssl_pem_key_cert_pair pair = {m.private_key.c_str(), m.cert_chain.c_str()};
  // gRPC 1.51 asserts that a fetched config has root certificates, even
  // when no client certificate is requested (ssl_security_connector.cc,
  // try_replace_server_handshaker_factory). Without mTLS they are never
  // used, so the server's own chain stands in. Copies the strings.
  const std::string& roots = m.client_ca.empty() ? m.cert_chain : m.client_ca;
  *config = grpc_ssl_server_certificate_config_create(roots.c_str(), &pair, 1);
  if (*config == nullptr) return GRPC_SSL_CERTIFICATE_CONFIG_RELOAD_FAIL;
  fetcher->served = tls->generation_;
  return GRPC_SSL_CERTIFICATE_CONFIG_RELOAD_NEW;
}

}  // namespace eddy::service
