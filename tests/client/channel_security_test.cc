// The clients' channel security: flags and environment merged (flags win),
// files read with errors that name their source, and channels that carry
// TLS and the bearer token to an in-process eddyd.

#include "client/common/channel_security.h"

#include <chrono>
#include <map>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/server.h"
#include "tests/support/child_process.h"
#include "tests/support/test_pki.h"

namespace eddy::client {
namespace {

using eddy::testing::MakeTempDir;
using eddy::testing::ReadFile;
using eddy::testing::WriteFile;

constexpr char kOperatorToken[] = "op-0123456789abcdef-operator";
constexpr char kViewerToken[] = "view-0123456789abcdef-viewer";

// An environment of its own, not the process's.
EnvLookup Env(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

class ChannelSecurityFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("eddy-client-security");
    ca_ = dir_ + "/ca.pem";
    other_ = dir_ + "/other.pem";
    token_ = dir_ + "/token";
    WriteFile(ca_, "CA ONE");
    WriteFile(other_, "CA TWO");
    WriteFile(token_, absl::StrCat("  ", kOperatorToken, "\n"));
  }
  std::string dir_, ca_, other_, token_;
};

TEST_F(ChannelSecurityFiles, PlaintextAndNoTokenByDefault) {
  const auto s = LoadChannelSecurity({}, Env({}));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE(s->tls);
  EXPECT_TRUE(s->token.empty());
}

TEST_F(ChannelSecurityFiles, TheEnvironmentFillsWhatTheFlagsLeaveOut) {
  const auto s = LoadChannelSecurity({}, Env({{"EDDY_TLS_CA", ca_},
                                              {"EDDY_TLS_SERVER_NAME", "eddyd.example"},
                                              {"EDDY_TOKEN", kViewerToken}}));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s->tls);
  EXPECT_EQ(s->root_certs, "CA ONE");
  EXPECT_EQ(s->server_name, "eddyd.example");
  EXPECT_EQ(s->token, kViewerToken);
  const auto from_file = LoadChannelSecurity({}, Env({{"EDDY_TOKEN_FILE", token_}}));
  ASSERT_TRUE(from_file.ok()) << from_file.status();
  EXPECT_EQ(from_file->token, kOperatorToken) << "one word, the newline dropped";
  EXPECT_FALSE(from_file->tls) << "a token alone does not turn TLS on";
}

TEST_F(ChannelSecurityFiles, FlagsWinOverTheEnvironment) {
  SecurityFlags flags;
  flags.tls_ca = other_;
  flags.token_file = token_;
  flags.tls_server_name = "flag.example";
  const auto s = LoadChannelSecurity(flags, Env({{"EDDY_TLS_CA", ca_},
                                                 {"EDDY_TOKEN", kViewerToken},
                                                 {"EDDY_TOKEN_FILE", "/nonexistent"},
                                                 {"EDDY_TLS_SERVER_NAME", "env.example"}}));
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->root_certs, "CA TWO");
  EXPECT_EQ(s->token, kOperatorToken);
  EXPECT_EQ(s->server_name, "flag.example");
}

TEST_F(ChannelSecurityFiles, ErrorsNameTheFlagOrVariableAndTheFile) {
  SecurityFlags cert_only;
  cert_only.tls_cert = ca_;
  EXPECT_EQ(LoadChannelSecurity(cert_only, Env({})).status().message(),
            "--tls-cert needs a key too (--tls-key or $EDDY_TLS_KEY)");
  EXPECT_EQ(LoadChannelSecurity({}, Env({{"EDDY_TLS_KEY", ca_}})).status().message(),
            "$EDDY_TLS_KEY needs a certificate too (--tls-cert or $EDDY_TLS_CERT)");
  const auto both =
      LoadChannelSecurity({}, Env({{"EDDY_TOKEN", kViewerToken}, {"EDDY_TOKEN_FILE", token_}}));
  EXPECT_EQ(both.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(both.status().message(),
            "both $EDDY_TOKEN and $EDDY_TOKEN_FILE are set; unset one (or pass --token-file)");
  SecurityFlags missing;
  missing.tls_ca = dir_ + "/missing.pem";
  const auto not_found = LoadChannelSecurity(missing, Env({}));
  EXPECT_EQ(not_found.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(not_found.status().message(), absl::StrCat("--tls-ca: cannot read ", dir_,
                                                       "/missing.pem: No such file or directory"));
  WriteFile(token_, "two words\n");
  const auto two = LoadChannelSecurity({}, Env({{"EDDY_TOKEN_FILE", token_}}));
  EXPECT_EQ(two.status().message(), absl::StrCat("$EDDY_TOKEN_FILE: the token file ", token_,
                                                 " must hold one word, the token"));
  WriteFile(token_, "\n");
  SecurityFlags empty;
  empty.token_file = token_;
  EXPECT_EQ(LoadChannelSecurity(empty, Env({})).status().message(),
            absl::StrCat("--token-file: the token file ", token_,
                         " must hold one word, the token (it is empty)"));
}

// ---- Channels against an in-process eddyd with TLS and tokens

class SecureServer : public ::testing::Test {
 protected:
  void SetUp() override {
    pki_ = eddy::testing::MakeTestPki();
    ASSERT_FALSE(pki_.dir.empty());
    const std::string tokens = pki_.dir + "/tokens";
    WriteFile(tokens, absl::StrCat(kOperatorToken, " operator\n", kViewerToken, " viewer\n"));
    service::EddyServer::Options options;
    options.listen = "127.0.0.1:0";
    options.workers = 1;
    options.tls = {pki_.server, pki_.server_key, pki_.ca};
    options.auth_tokens = tokens;
    auto started = service::EddyServer::Start(options);
    ASSERT_TRUE(started.ok()) << started.status();
    server_ = std::move(started).value();
  }
  void TearDown() override {
    if (server_ != nullptr) server_->Shutdown(absl::Seconds(1));
  }

  // mTLS with the test client certificate, trusting the test CA.
  ChannelSecurity Mutual(const std::string& token) const {
    ChannelSecurity s;
    s.tls = true;
    s.root_certs = ReadFile(pki_.ca);
    s.cert_chain = ReadFile(pki_.client);
    s.private_key = ReadFile(pki_.client_key);
    s.token = token;
    return s;
  }

  grpc::StatusCode CreateThrough(const std::string& target, const ChannelSecurity& security) {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    auto stub = v1::Sessions::NewStub(MakeChannel(target, security, args));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    v1::CreateSessionRequest request;
    request.mutable_config()->set_particle_count(10);
    request.mutable_config()->set_run_state(v1::RUN_STATE_PAUSED);
    v1::Session out;
    return stub->CreateSession(&context, request, &out).error_code();
  }

  std::string address() const { return absl::StrCat("127.0.0.1:", server_->port()); }

  eddy::testing::TestPki pki_;
  std::unique_ptr<service::EddyServer> server_;
};

TEST_F(SecureServer, MakeChannelCarriesTheClientCertificateAndTheToken) {
  EXPECT_EQ(CreateThrough(address(), Mutual(kOperatorToken)), grpc::StatusCode::OK);
  EXPECT_EQ(CreateThrough(address(), Mutual(kViewerToken)), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(CreateThrough(address(), Mutual("")), grpc::StatusCode::UNAUTHENTICATED);
  ChannelSecurity no_cert = Mutual(kOperatorToken);
  no_cert.cert_chain.clear();
  no_cert.private_key.clear();
  EXPECT_EQ(CreateThrough(address(), no_cert), grpc::StatusCode::UNAVAILABLE);
  ChannelSecurity plaintext;
  plaintext.token = kOperatorToken;
  EXPECT_EQ(CreateThrough(address(), plaintext), grpc::StatusCode::UNAVAILABLE);
}

TEST_F(SecureServer, TheServerNameOverrideIsWhatTheCertificateMustName) {
  // The certificate names 127.0.0.1 and localhost, not eddyd.example.
  ChannelSecurity wrong = Mutual(kOperatorToken);
  wrong.server_name = "eddyd.example";
  EXPECT_EQ(CreateThrough(address(), wrong), grpc::StatusCode::UNAVAILABLE);
  ChannelSecurity right = Mutual(kOperatorToken);
  right.server_name = "localhost";
  EXPECT_EQ(CreateThrough(address(), right), grpc::StatusCode::OK);
}

}  // namespace
}  // namespace eddy::client
