#include "tests/support/test_pki.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/support/child_process.h"

namespace eddy::testing {
namespace {

// Runs a shell command with its output appended to `log`; true on exit 0.
bool Run(const std::string& command, const std::string& log) {
  const std::string line = absl::StrCat(command, " >>", log, " 2>&1");
  return std::system(line.c_str()) == 0;
}

std::string NewKey(const std::string& key) {
  return absl::StrCat("openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out ", key);
}

}  // namespace

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void CopyFile(const std::string& from, const std::string& to) { WriteFile(to, ReadFile(from)); }

TestPki MakeTestPki() {
  TestPki p;
  const std::string dir = MakeTempDir("eddy-pki");
  const std::string log = dir + "/openssl.log";
  auto path = [&](const std::string& name) { return absl::StrCat(dir, "/", name); };
  p.ca = path("ca.pem");
  p.ca_key = path("ca.key");
  p.other_ca = path("other-ca.pem");
  p.server = path("server.pem");
  p.server_key = path("server.key");
  p.server_other = path("server-other.pem");
  p.server_other_key = path("server-other.key");
  p.client = path("client.pem");
  p.client_key = path("client.key");
  p.client_other = path("client-other.pem");
  p.client_other_key = path("client-other.key");
  p.not_pem = path("not-pem.txt");
  p.encrypted_key = path("encrypted.key");
  const std::string other_ca_key = path("other-ca.key");
  WriteFile(path("server.ext"),
            "subjectAltName=IP:127.0.0.1,DNS:localhost\nextendedKeyUsage=serverAuth\n");
  WriteFile(path("client.ext"), "extendedKeyUsage=clientAuth\n");
  WriteFile(p.not_pem, "this is not a certificate\n");

  auto make_ca = [&](const std::string& key, const std::string& cert, const std::string& cn) {
    return Run(NewKey(key), log) && Run(absl::StrCat("openssl req -x509 -new -key ", key, " -out ",
                                                     cert, " -days 2 -subj /CN=", cn),
                                        log);
  };
  int serial = 1;
  auto make_leaf = [&](const std::string& key, const std::string& cert, const std::string& cn,
                       const std::string& ca, const std::string& ca_key, const std::string& ext) {
    const std::string csr = cert + ".csr";
    return Run(NewKey(key), log) &&
           Run(absl::StrCat("openssl req -new -key ", key, " -out ", csr, " -subj /CN=", cn),
               log) &&
           Run(absl::StrCat("openssl x509 -req -in ", csr, " -CA ", ca, " -CAkey ", ca_key,
                            " -set_serial ", serial++, " -days 2 -out ", cert, " -extfile ",
                            path(ext)),
               log);
  };
  const bool ok = make_ca(p.ca_key, p.ca, "eddy-test-ca") &&
                  make_ca(other_ca_key, p.other_ca, "eddy-other-ca") &&
                  make_leaf(p.server_key, p.server, "eddyd", p.ca, p.ca_key, "server.ext") &&
                  make_leaf(p.server_other_key, p.server_other, "eddyd", p.other_ca, other_ca_key,
                            "server.ext") &&
                  make_leaf(p.client_key, p.client, "client", p.ca, p.ca_key, "client.ext") &&
                  make_leaf(p.client_other_key, p.client_other, "intruder", p.other_ca,
                            other_ca_key, "client.ext") &&
                  Run(absl::StrCat("openssl pkey -in ", p.server_key,
                                   " -aes256 -passout pass:secret -out ", p.encrypted_key),
                      log);
  if (!ok) {
    ADD_FAILURE() << "openssl failed:\n" << ReadFile(log);
    return TestPki();
  }
  p.dir = dir;
  return p;
}

}  // namespace eddy::testing
