// The real eddyd with TLS and tokens: SIGHUP rotates the certificate and
// the token table (a bad file is logged and the old one kept), bad files
// stop the start with a message naming them, and no secret reaches the log.

#include <signal.h>

#include <chrono>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/test_pki.h"
#include "tests/support/wait_for.h"

namespace {

using eddy::testing::Child;
using eddy::testing::CopyFile;
using eddy::testing::EddydProcess;
using eddy::testing::ExitCode;
using eddy::testing::MakeTestPki;
using eddy::testing::ReadFile;
using eddy::testing::TestPki;
using eddy::testing::WaitFor;
using eddy::testing::WriteFile;

constexpr char kFirstToken[] = "first-0123456789abcdef-operator";
constexpr char kSecondToken[] = "second-0123456789abcdef-operator";

// ListSessions over a new connection trusting `ca`, with `token`.
grpc::StatusCode List(const std::string& address, const std::string& ca, const char* token) {
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadFile(ca);
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  auto stub = eddy::v1::Sessions::NewStub(
      grpc::CreateCustomChannel(address, grpc::SslCredentials(ssl), args));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  context.AddMetadata("authorization", absl::StrCat("Bearer ", token));
  eddy::v1::ListSessionsResponse out;
  return stub->ListSessions(&context, {}, &out).error_code();
}

// How many times `text` occurs in `log`.
int Count(const std::string& log, const std::string& text) {
  int n = 0;
  for (size_t at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
  return n;
}

TEST(EddydSecurity, SighupRotatesCertificateAndTokensAndBadFilesKeepTheOld) {
  const TestPki pki = MakeTestPki();
  ASSERT_FALSE(pki.dir.empty());
  const std::string cert = pki.dir + "/live.pem", key = pki.dir + "/live.key";
  const std::string tokens = pki.dir + "/tokens";
  CopyFile(pki.server, cert);
  CopyFile(pki.server_key, key);
  WriteFile(tokens, absl::StrCat(kFirstToken, " operator first\n"));
  EddydProcess eddyd(EDDYD_PATH, {"--threads=1", "--tls_cert=" + cert, "--tls_key=" + key,
                                  "--auth_tokens=" + tokens});
  ASSERT_FALSE(eddyd.address().empty());
  const std::string& address = eddyd.address();
  EXPECT_EQ(List(address, pki.ca, kFirstToken), grpc::StatusCode::OK);
  EXPECT_EQ(List(address, pki.other_ca, kFirstToken), grpc::StatusCode::UNAVAILABLE);

  // Rotation: a certificate from the other CA, a new token table.
  CopyFile(pki.server_other, cert);
  CopyFile(pki.server_other_key, key);
  WriteFile(tokens, absl::StrCat(kSecondToken, " operator second\n"));
  kill(eddyd.pid(), SIGHUP);
  ASSERT_TRUE(WaitFor([&] {
    const std::string log = eddyd.log();
    return Count(log, "tls: reloaded") == 1 && Count(log, "auth: reloaded") == 1;
  })) << eddyd.log();
  EXPECT_EQ(List(address, pki.other_ca, kSecondToken), grpc::StatusCode::OK)
      << "a client trusting only the new CA connects, with the new token";
  EXPECT_EQ(List(address, pki.ca, kSecondToken), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(List(address, pki.other_ca, kFirstToken), grpc::StatusCode::UNAUTHENTICATED);

  // Broken files: both reloads fail, and what is in use stays.
  WriteFile(key, "-----BEGIN PRIVATE KEY-----\ntruncated\n");
  WriteFile(tokens, absl::StrCat(kFirstToken, " operator ok\nno-role-0123456789abcdef\n"));
  kill(eddyd.pid(), SIGHUP);
  ASSERT_TRUE(WaitFor([&] {
    const std::string log = eddyd.log();
    return Count(log, "tls: reload failed") == 1 && Count(log, "auth: reload failed") == 1;
  })) << eddyd.log();
  const std::string log = eddyd.log();
  EXPECT_NE(log.find(absl::StrCat("TLS key ", key, ": no PEM private key in it")),
            std::string::npos)
      << log;
  EXPECT_NE(log.find(absl::StrCat(tokens, ":2: missing the ROLE after the token")),
            std::string::npos)
      << log;
  EXPECT_EQ(List(address, pki.other_ca, kSecondToken), grpc::StatusCode::OK);
  EXPECT_EQ(List(address, pki.other_ca, kFirstToken), grpc::StatusCode::UNAUTHENTICATED);

  // Secrets never reach the log; names and counts do.
  for (const char* secret : {kFirstToken, kSecondToken, "0123456789abcdef", "PRIVATE KEY"}) {
    EXPECT_EQ(log.find(secret), std::string::npos) << secret << " is in the log:\n" << log;
  }
  EXPECT_NE(log.find("auth: reloaded 1 tokens from"), std::string::npos);
  EXPECT_EQ(eddyd.Terminate().second, 0) << eddyd.log();
}

// Runs eddyd with `args` on loopback, expecting it to exit at start; its
// exit code and stderr.
std::pair<int, std::string> StartFails(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {EDDYD_PATH, "--listen=127.0.0.1:0", "--threads=1"};
  argv.insert(argv.end(), args.begin(), args.end());
  Child child(argv);
  const int status = child.Wait(std::chrono::seconds(60));
  return {ExitCode(status), child.Stderr()};
}

TEST(EddydSecurity, BadFilesStopTheStartWithExitCode2NamingTheFile) {
  const TestPki pki = MakeTestPki();
  ASSERT_FALSE(pki.dir.empty());
  const auto mismatched = StartFails({"--tls_cert=" + pki.server, "--tls_key=" + pki.client_key});
  EXPECT_EQ(mismatched.first, 2);
  EXPECT_NE(
      mismatched.second.find(absl::StrCat("eddyd: TLS key ", pki.client_key,
                                          ": does not match the certificate in ", pki.server)),
      std::string::npos)
      << mismatched.second;
  const auto no_key = StartFails({"--tls_cert=" + pki.server});
  EXPECT_EQ(no_key.first, 2);
  EXPECT_NE(no_key.second.find("TLS needs both a certificate and its key"), std::string::npos);
  const std::string tokens = pki.dir + "/tokens";
  WriteFile(tokens,
            absl::StrCat("# tokens\n", kFirstToken, " operator a\n", kFirstToken, " viewer b\n"));
  const auto duplicate = StartFails({"--auth_tokens=" + tokens});
  EXPECT_EQ(duplicate.first, 2);
  EXPECT_NE(duplicate.second.find(
                absl::StrCat("eddyd: ", tokens, ":3: duplicate token (the same as 'a')")),
            std::string::npos)
      << duplicate.second;
  EXPECT_EQ(duplicate.second.find(kFirstToken), std::string::npos);
}

}  // namespace
