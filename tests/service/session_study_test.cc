// RunConvergence with session_id: the study takes a live session's field
// (a copy of its description, its time, its domain's centre) and leaves the
// session as it was. An in-process EddyServer on loopback.

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "eddy/v1/sessions.grpc.pb.h"
#include "eddy/v1/studies.grpc.pb.h"
#include "google/protobuf/util/message_differencer.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/server.h"

namespace eddy::service {
namespace {

std::unique_ptr<grpc::ClientContext> Context() {
  auto c = std::make_unique<grpc::ClientContext>();
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  return c;
}

class SessionStudy : public ::testing::Test {
 protected:
  void SetUp() override {
    EddyServer::Options options;
    options.listen = "127.0.0.1:0";
    options.workers = 1;
    auto started = EddyServer::Start(options);
    ASSERT_TRUE(started.ok()) << started.status();
    server_ = std::move(started).value();
    auto channel = grpc::CreateChannel(absl::StrCat("127.0.0.1:", server_->port()),
                                       grpc::InsecureChannelCredentials());
    sessions_ = v1::Sessions::NewStub(channel);
    studies_ = v1::Studies::NewStub(channel);
  }
  void TearDown() override {
    if (server_ != nullptr) server_->Shutdown(absl::Seconds(1));
  }

  // A paused 2D session in time-dependent curl noise (nonic fade), stepped
  // 25 times so its clock is not at 0; domain [−1, 3] × [0, 2].
  v1::Session CreateSteppedSession() {
    v1::CreateSessionRequest create;
    v1::SessionConfig* c = create.mutable_config();
    c->mutable_field()->set_dimension(2);
    v1::FieldTerm* term = c->mutable_field()->add_terms();
    term->set_kind(v1::FIELD_KIND_CURL_NOISE);
    term->mutable_curl()->set_seed(5);
    term->mutable_curl()->set_time_scale(2);
    term->mutable_curl()->mutable_fbm()->set_octaves(2);
    term->mutable_curl()->mutable_fbm()->set_frequency(0.5);
    term->mutable_curl()->mutable_fbm()->set_fade(v1::NOISE_FADE_NONIC);
    c->set_particle_count(64);
    c->mutable_domain_box()->mutable_min()->set_x(-1);
    c->mutable_domain_box()->mutable_max()->set_x(3);
    c->mutable_domain_box()->mutable_max()->set_y(2);
    c->set_run_state(v1::RUN_STATE_PAUSED);
    v1::Session session;
    grpc::Status s = sessions_->CreateSession(Context().get(), create, &session);
    EXPECT_TRUE(s.ok()) << s.error_message();
    v1::StepSessionRequest step;
    step.set_id(session.id());
    step.set_steps(25);
    s = sessions_->StepSession(Context().get(), step, &session);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return session;
  }

  v1::Session Get(const std::string& id) {
    v1::GetSessionRequest get;
    get.set_id(id);
    v1::Session session;
    const grpc::Status s = sessions_->GetSession(Context().get(), get, &session);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return session;
  }

  grpc::Status Study(const v1::RunConvergenceRequest& r, v1::RunConvergenceResponse* out) {
    return studies_->RunConvergence(Context().get(), r, out);
  }

  std::unique_ptr<EddyServer> server_;
  std::unique_ptr<v1::Sessions::Stub> sessions_;
  std::unique_ptr<v1::Studies::Stub> studies_;
};

v1::RunConvergenceRequest FieldStudy() {
  v1::RunConvergenceRequest r;
  r.set_problem(v1::STUDY_PROBLEM_FIELD);
  r.add_integrators(v1::INTEGRATOR_MIDPOINT);
  r.add_integrators(v1::INTEGRATOR_RK4);
  r.set_reference(v1::REFERENCE_SELF);
  for (int n : {16, 32, 64, 128}) r.add_steps(n);
  return r;
}

TEST_F(SessionStudy, StudiesTheSessionsFieldAtItsTimeAndLeavesItAlone) {
  const v1::Session before = CreateSteppedSession();
  ASSERT_EQ(before.step(), 25);
  ASSERT_GT(before.time(), 0);
  v1::RunConvergenceRequest request = FieldStudy();
  request.set_session_id(before.id());
  v1::RunConvergenceResponse by_session;
  grpc::Status s = Study(request, &by_session);
  ASSERT_TRUE(s.ok()) << s.error_message();

  // What was studied: the session's field, its clock, its domain's centre.
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(by_session.field_spec(),
                                                                 before.config().field()))
      << by_session.field_spec().DebugString() << " vs " << before.config().field().DebugString();
  EXPECT_EQ(by_session.field_time(), before.time());
  EXPECT_EQ(by_session.field_start().x(), 1);
  EXPECT_EQ(by_session.field_start().y(), 1);
  EXPECT_EQ(by_session.field_start().z(), 0);  // 2D: in the plane
  for (const v1::IntegratorSummary& summary : by_session.summaries()) {
    // Nonic fade: C3 velocity, so both keep their orders (self-convergence).
    EXPECT_NEAR(summary.observed_order(), summary.nominal_order(), 0.3)
        << v1::Integrator_Name(summary.integrator());
  }

  // The same study given as field_spec + field_start + field_time gives
  // the same numbers: the session contributed exactly its description.
  request.clear_session_id();
  *request.mutable_field_spec() = before.config().field();
  request.mutable_field_start()->set_x(1);
  request.mutable_field_start()->set_y(1);
  request.set_field_time(before.time());
  v1::RunConvergenceResponse by_spec;
  s = Study(request, &by_spec);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(by_spec.rows_size(), by_session.rows_size());
  for (int i = 0; i < by_spec.rows_size(); ++i) {
    EXPECT_EQ(by_spec.rows(i).final_error(), by_session.rows(i).final_error()) << i;
    EXPECT_EQ(by_spec.rows(i).volume_error(), by_session.rows(i).volume_error()) << i;
  }
  // ... and the clock matters: from t = 0 the time-dependent field differs.
  request.set_field_time(0);
  v1::RunConvergenceResponse at_zero;
  ASSERT_TRUE(Study(request, &at_zero).ok());
  EXPECT_NE(at_zero.rows(0).final_error(), by_session.rows(0).final_error());

  // The session did not move.
  const v1::Session after = Get(before.id());
  EXPECT_EQ(after.step(), before.step());
  EXPECT_EQ(after.time(), before.time());
  EXPECT_EQ(after.state_hash(), before.state_hash());
  EXPECT_EQ(after.run_state(), v1::RUN_STATE_PAUSED);
}

TEST_F(SessionStudy, TakesTheFieldAfterAnUpdateAndAnExplicitStart) {
  const v1::Session session = CreateSteppedSession();
  v1::UpdateSessionRequest update;
  update.set_id(session.id());
  update.mutable_field()->set_dimension(2);
  v1::FieldTerm* term = update.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_ROTATION);
  term->set_rate(2);
  v1::Session updated;
  ASSERT_TRUE(sessions_->UpdateSession(Context().get(), update, &updated).ok());
  v1::RunConvergenceRequest request = FieldStudy();
  request.set_session_id(session.id());
  request.mutable_field_start()->set_x(0.5);  // overrides the domain's centre
  v1::RunConvergenceResponse response;
  const grpc::Status s = Study(request, &response);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(response.field_spec().terms_size(), 1);
  EXPECT_EQ(response.field_spec().terms(0).kind(), v1::FIELD_KIND_ROTATION);
  EXPECT_EQ(response.field_start().x(), 0.5);
  EXPECT_EQ(response.field_start().y(), 0);
}

TEST_F(SessionStudy, BadSessionIdsAreClearErrors) {
  const v1::Session session = CreateSteppedSession();
  v1::RunConvergenceResponse response;
  {
    v1::RunConvergenceRequest r = FieldStudy();
    r.set_session_id("s-ffffffffffff");
    const grpc::Status s = Study(r, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << s.error_message();
  }
  {
    v1::RunConvergenceRequest r = FieldStudy();
    r.set_session_id(std::string(300, 'x'));
    const grpc::Status s = Study(r, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("session_id"), std::string::npos) << s.error_message();
  }
  {
    v1::RunConvergenceRequest r = FieldStudy();  // two ways at once
    r.set_session_id(session.id());
    r.mutable_field_spec()->set_dimension(2);
    const grpc::Status s = Study(r, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("use one"), std::string::npos) << s.error_message();
  }
  {
    v1::RunConvergenceRequest r = FieldStudy();  // a 2D session's plane is z = 0
    r.set_session_id(session.id());
    r.mutable_field_start()->set_z(1);
    const grpc::Status s = Study(r, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("field_start.z"), std::string::npos) << s.error_message();
  }
  {
    v1::RunConvergenceRequest r;  // session_id belongs to the field problem
    r.set_session_id(session.id());
    const grpc::Status s = Study(r, &response);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("session_id applies"), std::string::npos)
        << s.error_message();
  }
  EXPECT_EQ(Get(session.id()).step(), 25);  // none of it touched the session
}

}  // namespace
}  // namespace eddy::service
