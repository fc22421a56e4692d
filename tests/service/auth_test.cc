// Bearer tokens and roles: the token table's format, and every RPC of
// Sessions, Fields and Studies against an in-process EddyServer with
// --auth_tokens, for a call without a token, with an unknown one, with a
// viewer's and with an operator's.

#include "server/service/auth.h"

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eddy/v1/fields.grpc.pb.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "eddy/v1/studies.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/generic/generic_stub.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/server.h"
#include "tests/support/child_process.h"
#include "tests/support/test_pki.h"

namespace eddy::service {
namespace {

using eddy::testing::MakeTempDir;
using eddy::testing::WriteFile;

constexpr char kOperatorToken[] = "op-0123456789abcdef-operator";
constexpr char kViewerToken[] = "view-0123456789abcdef-viewer";
constexpr char kUnknownToken[] = "nobody-0123456789abcdef-none";

// ---- The token table

TEST(TokenTable, ParsesTokensRolesNamesCommentsAndBlankLines) {
  const absl::StatusOr<TokenTable> table = ParseTokenTable(
      "# eddy tokens\n"
      "\n"
      "op-0123456789abcdef-operator operator ci   # the pipeline\n"
      "\tview-0123456789abcdef-viewer\tviewer\r\n"
      "   \n",
      "tokens");
  ASSERT_TRUE(table.ok()) << table.status();
  ASSERT_EQ(table->entries.size(), 2u);
  EXPECT_EQ(table->entries[0].role, Role::kOperator);
  EXPECT_EQ(table->entries[0].name, "ci");
  EXPECT_EQ(table->entries[0].digest, TokenDigest(kOperatorToken));
  EXPECT_EQ(table->entries[1].role, Role::kViewer);
  EXPECT_EQ(table->entries[1].name, "line 4");  // no NAME: the line
  EXPECT_EQ(table->entries[1].digest, TokenDigest(kViewerToken));
  EXPECT_EQ(table->CountOf(Role::kOperator), 1);
  EXPECT_EQ(table->CountOf(Role::kViewer), 1);
}

TEST(TokenTable, ErrorsNameTheFileAndTheLineAndNeverQuoteTheToken) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"# ok\nop-0123456789abcdef-operator admin\n",
       "tokens:2: unknown role 'admin' (want viewer or operator)"},
      {"op-0123456789abcdef-operator operator a\nop-0123456789abcdef-operator viewer b\n",
       "tokens:2: duplicate token (the same as 'a')"},
      {"\nop-0123456789abcdef-operator\n",
       "tokens:2: missing the ROLE after the token (TOKEN ROLE [NAME])"},
      {"op-0123456789abcdef-operator operator a b\n", "tokens:1: 4 fields; want TOKEN ROLE [NAME]"},
      {"short operator\n", "tokens:1: the token has 5 characters; want 16 to 512"},
      {"", "tokens: no tokens (want lines of TOKEN ROLE [NAME])"},
      {"# only a comment\n\n", "tokens: no tokens (want lines of TOKEN ROLE [NAME])"},
  };
  for (const Case& c : cases) {
    const absl::StatusOr<TokenTable> table = ParseTokenTable(c.text, "tokens");
    ASSERT_FALSE(table.ok()) << c.text;
    EXPECT_EQ(table.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(table.status().message(), c.message);
    EXPECT_EQ(table.status().message().find("0123456789abcdef"), absl::string_view::npos);
  }
}

TEST(TokenTable, AMissingFileIsNotFoundNamingIt) {
  const absl::StatusOr<TokenTable> table = LoadTokenTable("/nonexistent/eddy-tokens");
  ASSERT_FALSE(table.ok());
  EXPECT_EQ(table.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(table.status().message(),
            "auth tokens: cannot read /nonexistent/eddy-tokens: No such file or directory");
}

// ---- Every RPC against a server with tokens

std::string WriteTokens(const std::string& text) {
  const std::string path = MakeTempDir("eddy-auth") + "/tokens";
  WriteFile(path, text);
  return path;
}

std::string StandardTokens() {
  return absl::StrCat("# test tokens\n", kOperatorToken, " operator ci\n", kViewerToken,
                      " viewer class\n");
}

class AuthServer {
 public:
  explicit AuthServer(const std::string& tokens_path) {
    EddyServer::Options options;
    options.listen = "127.0.0.1:0";
    options.workers = 1;
    options.auth_tokens = tokens_path;
    auto started = EddyServer::Start(options);
    EXPECT_TRUE(started.ok()) << started.status();
    server_ = std::move(started).value();
    channel_ = grpc::CreateChannel(absl::StrCat("127.0.0.1:", server_->port()),
                                   grpc::InsecureChannelCredentials());
    sessions_ = v1::Sessions::NewStub(channel_);
    fields_ = v1::Fields::NewStub(channel_);
    studies_ = v1::Studies::NewStub(channel_);
  }
  ~AuthServer() { server_->Shutdown(absl::Seconds(1)); }

  EddyServer& eddyd() { return *server_; }
  std::shared_ptr<grpc::Channel> channel() { return channel_; }
  v1::Sessions::Stub& sessions() { return *sessions_; }
  v1::Fields::Stub& fields() { return *fields_; }
  v1::Studies::Stub& studies() { return *studies_; }

 private:
  std::unique_ptr<EddyServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Sessions::Stub> sessions_;
  std::unique_ptr<v1::Fields::Stub> fields_;
  std::unique_ptr<v1::Studies::Stub> studies_;
};

// A context with a 30 s deadline and, unless `token` is null, the bearer
// token.
std::unique_ptr<grpc::ClientContext> As(const char* token) {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  if (token != nullptr) c->AddMetadata("authorization", absl::StrCat("Bearer ", token));
  return c;
}

// A paused session of 10 tracers in a uniform wind (steps cost nothing).
v1::CreateSessionRequest SmallSession(v1::RunState state = v1::RUN_STATE_PAUSED) {
  v1::CreateSessionRequest r;
  v1::SessionConfig* c = r.mutable_config();
  c->set_particle_count(10);
  c->set_run_state(state);
  c->set_integrator(v1::INTEGRATOR_EULER);
  v1::FieldTerm* term = c->mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_UNIFORM);
  term->mutable_velocity()->set_x(0.1);
  return r;
}

v1::Session CreateAsOperator(AuthServer& s, v1::RunState state = v1::RUN_STATE_PAUSED) {
  v1::Session session;
  const grpc::Status st =
      s.sessions().CreateSession(As(kOperatorToken).get(), SmallSession(state), &session);
  EXPECT_TRUE(st.ok()) << st.error_message();
  return session;
}

v1::Session GetAsOperator(AuthServer& s, const std::string& id, grpc::Status* status) {
  v1::GetSessionRequest r;
  r.set_id(id);
  v1::Session session;
  *status = s.sessions().GetSession(As(kOperatorToken).get(), r, &session);
  return session;
}

struct Rpc {
  std::string name;
  Role needs;
  // Makes the call with the given token (null: none) and returns its status.
  std::function<grpc::Status(const char* token)> call;
};

std::vector<Rpc> EveryRpc(AuthServer& s, const std::string& paused, const std::string& running) {
  std::vector<Rpc> rpcs;
  rpcs.push_back({"CreateSession", Role::kOperator, [&s](const char* token) {
                    v1::Session out;
                    return s.sessions().CreateSession(As(token).get(), SmallSession(), &out);
                  }});
  rpcs.push_back({"GetSession", Role::kViewer, [&s, paused](const char* token) {
                    v1::GetSessionRequest r;
                    r.set_id(paused);
                    v1::Session out;
                    return s.sessions().GetSession(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"ListSessions", Role::kViewer, [&s](const char* token) {
                    v1::ListSessionsResponse out;
                    return s.sessions().ListSessions(As(token).get(), v1::ListSessionsRequest(),
                                                     &out);
                  }});
  rpcs.push_back({"UpdateSession", Role::kOperator, [&s, paused](const char* token) {
                    v1::UpdateSessionRequest r;
                    r.set_id(paused);
                    r.set_target_rate(30);
                    v1::Session out;
                    return s.sessions().UpdateSession(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"StepSession", Role::kOperator, [&s, paused](const char* token) {
                    v1::StepSessionRequest r;
                    r.set_id(paused);
                    r.set_steps(1);
                    v1::Session out;
                    return s.sessions().StepSession(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"DeleteSession", Role::kOperator, [&s](const char* token) {
                    // A victim of its own, so an operator's delete leaves the others.
                    const std::string victim = CreateAsOperator(s).id();
                    v1::DeleteSessionRequest r;
                    r.set_id(victim);
                    v1::DeleteSessionResponse out;
                    return s.sessions().DeleteSession(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"WatchSession", Role::kViewer, [&s, running](const char* token) {
                    v1::WatchSessionRequest r;
                    r.set_id(running);
                    auto context = As(token);
                    auto reader = s.sessions().WatchSession(context.get(), r);
                    v1::Snapshot snapshot;
                    if (reader->Read(&snapshot)) {
                      context->TryCancel();  // allowed: one snapshot is enough
                      while (reader->Read(&snapshot)) {
                      }
                      reader->Finish().IgnoreError();
                      return grpc::Status::OK;
                    }
                    return reader->Finish();
                  }});
  rpcs.push_back({"SampleNoise", Role::kViewer, [&s](const char* token) {
                    v1::SampleNoiseRequest r;
                    r.set_kind(v1::NOISE_KIND_PERLIN);
                    r.mutable_points()->set_dimension(3);
                    for (double c : {0.1, 0.2, 0.3}) r.mutable_points()->add_coords(c);
                    v1::SampleNoiseResponse out;
                    return s.fields().SampleNoise(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"SampleVelocity", Role::kViewer, [&s](const char* token) {
                    v1::SampleVelocityRequest r;
                    r.mutable_field()->add_terms()->set_kind(v1::FIELD_KIND_CURL_NOISE);
                    r.mutable_points()->set_dimension(3);
                    for (double c : {0.1, 0.2, 0.3}) r.mutable_points()->add_coords(c);
                    v1::SampleVelocityResponse out;
                    return s.fields().SampleVelocity(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"RenderLic", Role::kViewer, [&s](const char* token) {
                    v1::RenderLicRequest r;
                    r.mutable_field()->set_dimension(2);
                    r.mutable_field()->add_terms()->set_kind(v1::FIELD_KIND_CURL_NOISE);
                    r.set_width(8);
                    r.set_height(8);
                    v1::RenderLicResponse out;
                    return s.fields().RenderLic(As(token).get(), r, &out);
                  }});
  rpcs.push_back({"RunConvergence", Role::kViewer, [&s](const char* token) {
                    v1::RunConvergenceRequest r;  // the circle
                    r.add_integrators(v1::INTEGRATOR_RK4);
                    for (int n : {16, 32}) r.add_steps(n);
                    v1::RunConvergenceResponse out;
                    return s.studies().RunConvergence(As(token).get(), r, &out);
                  }});
  return rpcs;
}

TEST(Auth, EveryRpcWithoutATokenWithAnUnknownOneAsViewerAndAsOperator) {
  AuthServer s(WriteTokens(StandardTokens()));
  const std::string paused = CreateAsOperator(s).id();
  const std::string running = CreateAsOperator(s, v1::RUN_STATE_RUNNING).id();
  const std::vector<Rpc> rpcs = EveryRpc(s, paused, running);
  ASSERT_EQ(rpcs.size(), 11u);  // 7 Sessions + 3 Fields + 1 Studies
  for (const Rpc& rpc : rpcs) {
    SCOPED_TRACE(rpc.name);
    const grpc::Status none = rpc.call(nullptr);
    EXPECT_EQ(none.error_code(), grpc::StatusCode::UNAUTHENTICATED) << none.error_message();
    EXPECT_EQ(none.error_message(),
              absl::StrCat(rpc.name,
                           " needs a token: send 'authorization: Bearer TOKEN' "
                           "(eddy --token-file FILE or $EDDY_TOKEN)"));
    const grpc::Status unknown = rpc.call(kUnknownToken);
    EXPECT_EQ(unknown.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(unknown.error_message(), "unknown token");
    const grpc::Status viewer = rpc.call(kViewerToken);
    if (rpc.needs == Role::kOperator) {
      EXPECT_EQ(viewer.error_code(), grpc::StatusCode::PERMISSION_DENIED);
      EXPECT_EQ(
          viewer.error_message(),
          absl::StrCat(rpc.name, " needs the operator role; token 'class' has the viewer role"));
    } else {
      EXPECT_TRUE(viewer.ok()) << viewer.error_message();
    }
    const grpc::Status op = rpc.call(kOperatorToken);
    EXPECT_TRUE(op.ok()) << op.error_message();
  }
}

TEST(Auth, AMalformedAuthorizationHeaderIsUnauthenticated) {
  AuthServer s(WriteTokens(StandardTokens()));
  for (const std::string& header : {std::string("Basic ") + kOperatorToken,
                                    std::string(kOperatorToken), std::string("Bearer")}) {
    grpc::ClientContext context;
    context.AddMetadata("authorization", header);
    v1::ListSessionsResponse out;
    const grpc::Status st = s.sessions().ListSessions(&context, v1::ListSessionsRequest(), &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED) << header;
  }
  // The scheme is case-insensitive (RFC 6750 follows RFC 7235 there).
  grpc::ClientContext context;
  context.AddMetadata("authorization", absl::StrCat("bearer ", kOperatorToken));
  v1::ListSessionsResponse out;
  EXPECT_TRUE(s.sessions().ListSessions(&context, v1::ListSessionsRequest(), &out).ok());
}

TEST(Auth, RefusedCallsChangeNothing) {
  AuthServer s(WriteTokens(StandardTokens()));
  const v1::Session before = CreateAsOperator(s);
  const std::string& id = before.id();
  for (const char* token : {static_cast<const char*>(nullptr), kUnknownToken, kViewerToken}) {
    SCOPED_TRACE(token == nullptr ? "no token" : token);
    v1::Session out;
    v1::UpdateSessionRequest update;
    update.set_id(id);
    update.set_run_state(v1::RUN_STATE_RUNNING);
    update.set_target_rate(7);
    update.set_dt(0.5);
    EXPECT_FALSE(s.sessions().UpdateSession(As(token).get(), update, &out).ok());
    v1::StepSessionRequest step;
    step.set_id(id);
    step.set_steps(5);
    EXPECT_FALSE(s.sessions().StepSession(As(token).get(), step, &out).ok());
    v1::DeleteSessionRequest del;
    del.set_id(id);
    v1::DeleteSessionResponse deleted;
    EXPECT_FALSE(s.sessions().DeleteSession(As(token).get(), del, &deleted).ok());
    EXPECT_FALSE(s.sessions().CreateSession(As(token).get(), SmallSession(), &out).ok());
  }
  grpc::Status status;
  const v1::Session after = GetAsOperator(s, id, &status);
  ASSERT_TRUE(status.ok()) << "the refused deletes left the session: " << status.error_message();
  EXPECT_EQ(after.config().SerializeAsString(), before.config().SerializeAsString())
      << "the refused updates left its config";
  EXPECT_EQ(after.run_state(), v1::RUN_STATE_PAUSED);
  EXPECT_EQ(after.target_rate(), before.target_rate());
  EXPECT_EQ(after.step(), before.step()) << "the refused steps ran none";
  EXPECT_EQ(after.state_hash(), before.state_hash());
  v1::ListSessionsResponse list;
  ASSERT_TRUE(s.sessions().ListSessions(As(kOperatorToken).get(), {}, &list).ok());
  EXPECT_EQ(list.sessions_size(), 1) << "the refused creates made none";
}

// Sends a ServerReflectionRequest{list_services: ""} and returns the raw
// response bytes (empty on failure) and the call's status.
grpc::Status ListServicesByReflection(const std::shared_ptr<grpc::Channel>& channel,
                                      std::string* response) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  auto call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  auto next = [&] { return cq.Next(&tag, &ok) && ok; };
  call->StartCall(nullptr);
  bool fine = next();
  grpc::Slice slice(std::string("\x3a\x00", 2));  // field 7 (list_services), empty
  grpc::ByteBuffer request(&slice, 1);
  if (fine) {
    call->Write(request, nullptr);
    fine = next();
  }
  grpc::ByteBuffer reply;
  if (fine) {
    call->Read(&reply, nullptr);
    if (next()) {
      std::vector<grpc::Slice> slices;
      if (reply.Dump(&slices).ok()) {
        for (const grpc::Slice& s : slices) {
          response->append(reinterpret_cast<const char*>(s.begin()), s.size());
        }
      }
    }
  }
  call->WritesDone(nullptr);
  next();
  grpc::Status status;
  call->Finish(&status, nullptr);
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

TEST(Auth, HealthAndReflectionNeedNoToken) {
  AuthServer s(WriteTokens(StandardTokens()));
  auto health = grpc::health::v1::Health::NewStub(s.channel());
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status checked =
      health->Check(As(nullptr).get(), grpc::health::v1::HealthCheckRequest(), &response);
  ASSERT_TRUE(checked.ok()) << checked.error_message();
  EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  std::string services;
  const grpc::Status reflected = ListServicesByReflection(s.channel(), &services);
  EXPECT_TRUE(reflected.ok()) << reflected.error_message();
  EXPECT_NE(services.find("eddy.v1.Sessions"), std::string::npos) << services;
  EXPECT_NE(services.find("eddy.v1.Fields"), std::string::npos);
}

TEST(Auth, ReloadSwapsTheTableAndABadFileKeepsTheOldOne) {
  const std::string path = WriteTokens(StandardTokens());
  AuthServer s(path);
  auto list = [&](const char* token) {
    v1::ListSessionsResponse out;
    return s.sessions().ListSessions(As(token).get(), {}, &out).error_code();
  };
  const char kNewToken[] = "new-0123456789abcdef-operator";
  WriteFile(path, absl::StrCat(kNewToken, " operator rotated\n"));
  ASSERT_TRUE(s.eddyd().ReloadSecurity().ok());
  EXPECT_EQ(list(kNewToken), grpc::StatusCode::OK);
  EXPECT_EQ(list(kOperatorToken), grpc::StatusCode::UNAUTHENTICATED) << "the old token is gone";

  WriteFile(path, absl::StrCat(kOperatorToken, " superuser\n"));
  const absl::Status bad = s.eddyd().ReloadSecurity();
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.message(),
            absl::StrCat(path, ":1: unknown role 'superuser' (want viewer or operator)"));
  EXPECT_EQ(list(kNewToken), grpc::StatusCode::OK) << "the table in use stays";
  EXPECT_EQ(list(kOperatorToken), grpc::StatusCode::UNAUTHENTICATED);
}

TEST(Auth, ABadTokenFileStopsTheStart) {
  EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  options.auth_tokens = WriteTokens(absl::StrCat("\n", kOperatorToken, " root\n"));
  const auto started = EddyServer::Start(options);
  ASSERT_FALSE(started.ok());
  EXPECT_EQ(started.status().message(),
            absl::StrCat(options.auth_tokens, ":2: unknown role 'root' (want viewer or operator)"));
}

TEST(Auth, WithoutATableEveryCallIsAllowed) {
  EddyServer::Options options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  auto started = EddyServer::Start(options);
  ASSERT_TRUE(started.ok());
  auto stub = v1::Sessions::NewStub(grpc::CreateChannel(
      absl::StrCat("127.0.0.1:", (*started)->port()), grpc::InsecureChannelCredentials()));
  v1::Session out;
  EXPECT_TRUE(stub->CreateSession(As(nullptr).get(), SmallSession(), &out).ok());
  EXPECT_TRUE(stub->CreateSession(As(kUnknownToken).get(), SmallSession(), &out).ok());
  (*started)->Shutdown(absl::Seconds(1));
}

}  // namespace
}  // namespace eddy::service
