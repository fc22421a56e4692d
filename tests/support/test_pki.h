// Test certificates made at test time with the openssl command: two CAs, a
// server certificate from each (SAN 127.0.0.1 and localhost), client
// certificates, and broken files, for the TLS and mTLS tests.

#ifndef EDDY_TESTS_SUPPORT_TEST_PKI_H_
#define EDDY_TESTS_SUPPORT_TEST_PKI_H_

#include <string>

namespace eddy::testing {

// Paths of PEM files in one fresh temp directory. Keys are EC P-256 and
// unencrypted; certificates are valid for two days from now.
struct TestPki {
  std::string dir;
  std::string ca, ca_key;                      // CA "eddy-test-ca"
  std::string other_ca;                        // CA "eddy-other-ca" (signs the *_other files)
  std::string server, server_key;              // CN=eddyd, SAN IP:127.0.0.1, DNS:localhost; by ca
  std::string server_other, server_other_key;  // the same names, by other_ca
  std::string client, client_key;              // CN=client, clientAuth; by ca
  std::string client_other, client_other_key;  // CN=intruder; by other_ca
  std::string not_pem;                         // text that is no PEM at all
  std::string encrypted_key;                   // server_key under a passphrase
};

// Makes the files; on failure fails the current test (ADD_FAILURE with
// openssl's output) and returns a TestPki whose dir is empty.
TestPki MakeTestPki();

// Copies `from` over `to` (a test rotating a file in place).
void CopyFile(const std::string& from, const std::string& to);
// Writes `text` to `path`, replacing it.
void WriteFile(const std::string& path, const std::string& text);
// The content of `path` ("" if unreadable).
std::string ReadFile(const std::string& path);

}  // namespace eddy::testing

#endif  // EDDY_TESTS_SUPPORT_TEST_PKI_H_
