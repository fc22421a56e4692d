// TLS and mTLS on an in-process EddyServer with certificates made by
// openssl at test time: handshakes that must work, handshakes that must
// fail (and leave the server serving), files that must stop the start, and
// rotation by ReloadSecurity (what SIGHUP calls).

#include "server/service/tls.h"

#include <chrono>
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/server.h"
#include "tests/support/test_pki.h"

namespace eddy::service {
namespace {

using eddy::testing::CopyFile;
using eddy::testing::MakeTestPki;
using eddy::testing::ReadFile;
using eddy::testing::TestPki;
using eddy::testing::WriteFile;

// How a test client connects.
struct ClientTls {
  bool tls = true;
  std::string ca;         // trusted CA file; empty = plaintext when !tls
  std::string cert, key;  // client certificate (mTLS)
};

ClientTls Plaintext() {
  ClientTls c;
  c.tls = false;
  return c;
}

ClientTls Trusting(const std::string& ca, const std::string& cert = "",
                   const std::string& key = "") {
  ClientTls c;
  c.ca = ca;
  c.cert = cert;
  c.key = key;
  return c;
}

// ListSessions on a new channel of its own (a new connection, so a new
// handshake), 20 s deadline: OK, or UNAVAILABLE when the handshake fails.
grpc::Status ListOnNewConnection(int port, const ClientTls& client) {
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (client.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = ReadFile(client.ca);
    if (!client.cert.empty()) {
      ssl.pem_cert_chain = ReadFile(client.cert);
      ssl.pem_private_key = ReadFile(client.key);
    }
    credentials = grpc::SslCredentials(ssl);
  }
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // never reuse another test's connection
  auto stub = v1::Sessions::NewStub(
      grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", port), credentials, args));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  v1::ListSessionsResponse out;
  return stub->ListSessions(&context, v1::ListSessionsRequest(), &out);
}

absl::StatusOr<std::unique_ptr<EddyServer>> StartWith(const TlsFiles& tls) {
  EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  options.tls = tls;
  return EddyServer::Start(options);
}

class TlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    pki_ = MakeTestPki();
    ASSERT_FALSE(pki_.dir.empty());
  }
  TestPki pki_;
};

TEST_F(TlsTest, AClientTrustingTheCaConnectsAndPlaintextFailsCleanly) {
  auto server = StartWith({pki_.server, pki_.server_key, ""});
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->port();
  EXPECT_TRUE(ListOnNewConnection(port, Trusting(pki_.ca)).ok());

  const grpc::Status plaintext = ListOnNewConnection(port, Plaintext());
  EXPECT_EQ(plaintext.error_code(), grpc::StatusCode::UNAVAILABLE) << plaintext.error_message();
  const grpc::Status wrong_ca = ListOnNewConnection(port, Trusting(pki_.other_ca));
  EXPECT_EQ(wrong_ca.error_code(), grpc::StatusCode::UNAVAILABLE) << wrong_ca.error_message();
  // The failed handshakes left the server serving.
  EXPECT_TRUE(ListOnNewConnection(port, Trusting(pki_.ca)).ok());
  (*server)->Shutdown(absl::Seconds(1));
}

TEST_F(TlsTest, MutualTlsRequiresAClientCertificateFromTheClientCa) {
  auto server = StartWith({pki_.server, pki_.server_key, pki_.ca});
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->port();
  const grpc::Status no_cert = ListOnNewConnection(port, Trusting(pki_.ca));
  EXPECT_EQ(no_cert.error_code(), grpc::StatusCode::UNAVAILABLE) << no_cert.error_message();
  const grpc::Status intruder =
      ListOnNewConnection(port, Trusting(pki_.ca, pki_.client_other, pki_.client_other_key));
  EXPECT_EQ(intruder.error_code(), grpc::StatusCode::UNAVAILABLE) << intruder.error_message();
  const grpc::Status plaintext = ListOnNewConnection(port, Plaintext());
  EXPECT_EQ(plaintext.error_code(), grpc::StatusCode::UNAVAILABLE);
  const grpc::Status client =
      ListOnNewConnection(port, Trusting(pki_.ca, pki_.client, pki_.client_key));
  EXPECT_TRUE(client.ok()) << client.error_message();
  (*server)->Shutdown(absl::Seconds(1));
}

TEST_F(TlsTest, BadFilesStopTheStartNamingTheFileAndTheReason) {
  struct Case {
    TlsFiles files;
    std::string message_start;
  };
  const Case cases[] = {
      {{pki_.server, pki_.server_other_key, ""},
       absl::StrCat("TLS key ", pki_.server_other_key, ": does not match the certificate in ",
                    pki_.server)},
      {{pki_.not_pem, pki_.server_key, ""},
       absl::StrCat("TLS certificate ", pki_.not_pem, ": no PEM certificate in it")},
      {{pki_.server, pki_.server, ""},
       absl::StrCat("TLS key ", pki_.server, ": no PEM private key in it")},
      {{pki_.server, pki_.encrypted_key, ""},
       absl::StrCat("TLS key ", pki_.encrypted_key,
                    ": an encrypted private key (eddyd needs it unencrypted)")},
      {{pki_.server, pki_.dir + "/missing.key", ""},
       absl::StrCat("TLS key: cannot read ", pki_.dir, "/missing.key: No such file or directory")},
      {{pki_.server, pki_.server_key, pki_.not_pem},
       absl::StrCat("TLS client CA ", pki_.not_pem, ": no PEM certificate in it")},
      {{pki_.server, "", ""}, "TLS needs both a certificate and its key"},
      {{"", "", pki_.ca}, "TLS needs both a certificate and its key"},
  };
  for (const Case& c : cases) {
    const auto server = StartWith(c.files);
    ASSERT_FALSE(server.ok()) << c.message_start;
    EXPECT_EQ(server.status().message().substr(0, c.message_start.size()), c.message_start)
        << server.status();
  }
}

TEST_F(TlsTest, ReloadServesTheNewCertificateAndABadFileKeepsTheOld) {
  // eddyd's own copies of the files, rotated in place as an operator would.
  const std::string cert = pki_.dir + "/live.pem", key = pki_.dir + "/live.key";
  CopyFile(pki_.server, cert);
  CopyFile(pki_.server_key, key);
  auto server = StartWith({cert, key, ""});
  ASSERT_TRUE(server.ok()) << server.status();
  const int port = (*server)->port();
  ASSERT_TRUE(ListOnNewConnection(port, Trusting(pki_.ca)).ok());
  EXPECT_FALSE(ListOnNewConnection(port, Trusting(pki_.other_ca)).ok());

  CopyFile(pki_.server_other, cert);
  CopyFile(pki_.server_other_key, key);
  ASSERT_TRUE((*server)->ReloadSecurity().ok());
  EXPECT_TRUE(ListOnNewConnection(port, Trusting(pki_.other_ca)).ok())
      << "a client trusting only the new CA connects after the reload";
  EXPECT_EQ(ListOnNewConnection(port, Trusting(pki_.ca)).error_code(),
            grpc::StatusCode::UNAVAILABLE)
      << "the old certificate is no longer served";

  // A half-done rotation: the new certificate with the old key.
  CopyFile(pki_.server, cert);
  const absl::Status mismatched = (*server)->ReloadSecurity();
  EXPECT_EQ(mismatched.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(mismatched.message().find("does not match the certificate"), std::string::npos);
  WriteFile(key, "garbage\n");
  EXPECT_FALSE((*server)->ReloadSecurity().ok());
  EXPECT_TRUE(ListOnNewConnection(port, Trusting(pki_.other_ca)).ok())
      << "after failed reloads the certificate in use still serves";
  (*server)->Shutdown(absl::Seconds(1));
}

TEST_F(TlsTest, LoadTlsMaterialSummarisesTheLeafWithoutKeyMaterial) {
  const absl::StatusOr<TlsMaterial> m = LoadTlsMaterial({pki_.server, pki_.server_key, ""});
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->summary.rfind("/CN=eddyd, valid until ", 0), 0u) << m->summary;
  EXPECT_EQ(m->summary.find("EXPIRED"), std::string::npos);
  EXPECT_EQ(m->summary.find("PRIVATE"), std::string::npos);
  EXPECT_EQ(m->private_key, ReadFile(pki_.server_key));
}

TEST(LoopbackAddress, OnlyThisMachinesAddressesAreLoopback) {
  EXPECT_TRUE(IsLoopbackListenAddress("127.0.0.1:50051"));
  EXPECT_TRUE(IsLoopbackListenAddress("127.1.2.3:0"));
  EXPECT_TRUE(IsLoopbackListenAddress("localhost:50051"));
  EXPECT_TRUE(IsLoopbackListenAddress("[::1]:50051"));
  EXPECT_TRUE(IsLoopbackListenAddress("unix:/tmp/eddyd.sock"));
  EXPECT_FALSE(IsLoopbackListenAddress("0.0.0.0:50051"));
  EXPECT_FALSE(IsLoopbackListenAddress("[::]:50051"));
  EXPECT_FALSE(IsLoopbackListenAddress("10.0.0.7:50051"));
  EXPECT_FALSE(IsLoopbackListenAddress("eddyd-0.eddyd:50051"));
}

}  // namespace
}  // namespace eddy::service
