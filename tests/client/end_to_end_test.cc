// End to end on loopback: the real eddyd and eddy binaries (paths from
// CMake), as a user's shell would run them.

#include <chrono>
#include <regex>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/support/child_process.h"
#include "tests/support/eddyd_process.h"
#include "tests/support/test_pki.h"

namespace {

using eddy::testing::Child;
using eddy::testing::EddydProcess;
using eddy::testing::ExitCode;

struct Ran {
  int code;
  std::string out;
  std::string err;
};

// Runs `eddy args...` to completion (bounded by 60 s), with `env` added to
// its environment, and captures stdout and stderr.
Ran RunEddy(const std::string& server, std::vector<std::string> args,
            const std::vector<std::string>& env = {}) {
  args.insert(args.begin(), {EDDY_PATH, "--server", server});
  Child child(args, env);
  const int status = child.Wait(std::chrono::seconds(60));
  return {ExitCode(status), child.Stdout(), child.Stderr()};
}

TEST(EndToEnd, EddydAndEddyOnLoopback) {
  EddydProcess server(EDDYD_PATH, {"--threads=2"});
  ASSERT_FALSE(server.address().empty());
  const std::string& address = server.address();

  Ran health = RunEddy(address, {"health"});
  EXPECT_EQ(health.code, 0);
  EXPECT_EQ(health.out, "SERVING\n");

  // id=$(eddy session create)
  Ran created = RunEddy(address, {"session", "create"});
  ASSERT_EQ(created.code, 0);
  ASSERT_TRUE(std::regex_match(created.out, std::regex("s-[0-9a-f]{12}\n"))) << created.out;
  const std::string id = created.out.substr(0, created.out.size() - 1);

  Ran watched = RunEddy(address, {"watch", id, "--frames", "3"});
  EXPECT_EQ(watched.code, 0);
  EXPECT_NE(watched.out.find("3 snapshots"), std::string::npos) << watched.out;
  EXPECT_NE(watched.out.find("DENSITY_CV"), std::string::npos) << watched.out;

  Ran got = RunEddy(address, {"session", "get", id});
  EXPECT_EQ(got.code, 0);
  EXPECT_TRUE(std::regex_search(got.out, std::regex("\ndensity CV +[0-9]+\\.[0-9]{4} ")))
      << got.out;

  Ran missing = RunEddy(address, {"session", "get", "s-000000000000"});
  EXPECT_EQ(missing.code, 69);

  // A 10 kB id is INVALID_ARGUMENT (64 + 3); it used to come back as
  // RESOURCE_EXHAUSTED (72) because the status echoed it whole.
  Ran huge = RunEddy(address, {"session", "get", std::string(10000, 'x')});
  EXPECT_EQ(huge.code, 67);

  EXPECT_EQ(server.Terminate().second, 0) << "eddyd exits 0 on SIGTERM\n" << server.log();
}

// eddyd with TLS and tokens, and eddy with --tls-ca and --token-file (or
// their environment variables) as a user would run them.
TEST(EndToEnd, TlsAndTokensFromFlagsAndEnvironment) {
  const eddy::testing::TestPki pki = eddy::testing::MakeTestPki();
  ASSERT_FALSE(pki.dir.empty());
  const std::string tokens = pki.dir + "/tokens", op = pki.dir + "/op.token",
                    viewer = pki.dir + "/viewer.token";
  eddy::testing::WriteFile(tokens,
                           "# eddy tokens\n"
                           "op-0123456789abcdef-operator operator ci\n"
                           "view-0123456789abcdef-viewer viewer class\n");
  eddy::testing::WriteFile(op, "op-0123456789abcdef-operator\n");
  eddy::testing::WriteFile(viewer, "view-0123456789abcdef-viewer\n");
  EddydProcess server(EDDYD_PATH, {"--threads=1", "--tls_cert=" + pki.server,
                                   "--tls_key=" + pki.server_key, "--auth_tokens=" + tokens});
  ASSERT_FALSE(server.address().empty());
  const std::string& address = server.address();
  const std::string ca = "--tls-ca=" + pki.ca;

  // Health needs TLS but no token.
  Ran health = RunEddy(address, {ca, "health"});
  EXPECT_EQ(health.code, 0) << health.err;
  EXPECT_EQ(health.out, "SERVING\n");
  EXPECT_EQ(RunEddy(address, {"health"}).code, 64 + 14) << "plaintext: UNAVAILABLE";

  Ran created =
      RunEddy(address, {ca, "--token-file", op, "session", "create", "--particles", "50"});
  ASSERT_EQ(created.code, 0) << created.err;
  const std::string id = created.out.substr(0, created.out.size() - 1);

  Ran anonymous = RunEddy(address, {ca, "session", "get", id});
  EXPECT_EQ(anonymous.code, 64 + 16) << anonymous.err;  // UNAUTHENTICATED
  EXPECT_NE(anonymous.err.find("eddy: UNAUTHENTICATED: GetSession needs a token"),
            std::string::npos)
      << anonymous.err;

  Ran listed = RunEddy(address, {ca, "--token-file", viewer, "session", "list"});
  EXPECT_EQ(listed.code, 0) << listed.err;
  EXPECT_NE(listed.out.find(id), std::string::npos);

  // From the environment: EDDY_TLS_CA and EDDY_TOKEN (the token itself).
  const std::vector<std::string> viewer_env = {"EDDY_TLS_CA=" + pki.ca,
                                               "EDDY_TOKEN=view-0123456789abcdef-viewer"};
  Ran got = RunEddy(address, {"session", "get", id}, viewer_env);
  EXPECT_EQ(got.code, 0) << got.err;
  EXPECT_NE(got.out.find(id), std::string::npos);
  Ran watched = RunEddy(address, {"watch", id, "--frames", "2"}, viewer_env);
  EXPECT_EQ(watched.code, 0) << watched.err;
  Ran refused = RunEddy(address, {"session", "delete", id}, viewer_env);
  EXPECT_EQ(refused.code, 64 + 7) << refused.err;  // PERMISSION_DENIED
  EXPECT_NE(refused.err.find("DeleteSession needs the operator role; token 'class' has the "
                             "viewer role"),
            std::string::npos)
      << refused.err;

  // A flag wins over its variable: the operator's token file over EDDY_TOKEN.
  Ran deleted = RunEddy(address, {"--token-file", op, "session", "delete", id}, viewer_env);
  EXPECT_EQ(deleted.code, 0) << deleted.err;
  Ran unreadable = RunEddy(address, {ca, "--token-file", pki.dir + "/missing", "session", "list"});
  EXPECT_EQ(unreadable.code, 1);
  EXPECT_NE(unreadable.err.find("--token-file: cannot read"), std::string::npos) << unreadable.err;

  EXPECT_EQ(server.Terminate().second, 0) << server.log();
}

}  // namespace
