// StudiesService over a real loopback channel: observed orders against the
// maths, response mapping, edge validation, the step limit, deadlines and
// cancellation.

#include "server/service/studies_service.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eddy/v1/studies.grpc.pb.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/message.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/service/limits.h"
#include "tests/service/service_test_server.h"

namespace eddy::service {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kPi = 3.14159265358979323846;

// An in-process server of Studies on 127.0.0.1; Run() calls
// RunConvergence with an optional deadline (0 = none).
class StudiesServer : public ServiceTestServer<StudiesService, v1::Studies> {
 public:
  using ServiceTestServer::ServiceTestServer;
  grpc::Status Run(const v1::RunConvergenceRequest& request, v1::RunConvergenceResponse* response,
                   int deadline_ms = 0) {
    grpc::ClientContext context;
    if (deadline_ms > 0) {
      context.set_deadline(std::chrono::system_clock::now() +
                           std::chrono::milliseconds(deadline_ms));
    }
    return stub().RunConvergence(&context, request, response);
  }
};

const v1::IntegratorSummary* Summary(const v1::RunConvergenceResponse& response,
                                     v1::Integrator integrator) {
  for (const v1::IntegratorSummary& s : response.summaries()) {
    if (s.integrator() == integrator) return &s;
  }
  return nullptr;
}

// Halving h divides an order-p error by 2^p: RK4 ≈ 4, Euler ≈ 1.
TEST(RunConvergence, CircleObservesRk4OrderFourAndEulerOrderOne) {
  StudiesServer server;
  v1::RunConvergenceRequest request;  // problem unset = circle
  request.add_integrators(v1::INTEGRATOR_EULER);
  request.add_integrators(v1::INTEGRATOR_RK4);
  // Asymptotic for both: Euler's error is still non-linear in h at 16 steps
  // per lap; RK4's stays well above rounding at 1024 (~1e-9).
  const int steps[] = {64, 128, 256, 512, 1024};
  for (int n : steps) request.add_steps(n);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.problem(), v1::STUDY_PROBLEM_CIRCLE);
  EXPECT_NEAR(response.duration(), 2 * kPi, 1e-12);
  EXPECT_EQ(response.reference_steps(), 0);
  ASSERT_EQ(response.rows_size(), 10);
  ASSERT_EQ(response.summaries_size(), 2);
  for (int i = 0; i < 10; ++i) {
    const v1::StudyRow& row = response.rows(i);
    EXPECT_EQ(row.integrator(), i < 5 ? v1::INTEGRATOR_EULER : v1::INTEGRATOR_RK4);
    EXPECT_EQ(row.steps(), steps[i % 5]);
    EXPECT_NEAR(row.h(), 2 * kPi / steps[i % 5], 1e-15);
    EXPECT_EQ(row.force_evaluations(), (i < 5 ? 1 : 4) * steps[i % 5]);
    EXPECT_TRUE(std::isfinite(row.drift()));  // the circle's radius drift
    EXPECT_FALSE(row.unstable());
  }
  // Forward Euler's radius grows: (1 + h²)^(N/2) − 1 > 0.
  EXPECT_GT(response.rows(0).drift(), 0);
  const v1::IntegratorSummary* euler = Summary(response, v1::INTEGRATOR_EULER);
  const v1::IntegratorSummary* rk4 = Summary(response, v1::INTEGRATOR_RK4);
  ASSERT_NE(euler, nullptr);
  ASSERT_NE(rk4, nullptr);
  EXPECT_NEAR(rk4->observed_order(), 4, 0.15);
  EXPECT_NEAR(euler->observed_order(), 1, 0.15);
  EXPECT_EQ(rk4->nominal_order(), 4);
  EXPECT_EQ(euler->nominal_order(), 1);
  EXPECT_EQ(rk4->rows_used(), 5);
  EXPECT_FALSE(rk4->has_largest_unstable_h());
}

TEST(RunConvergence, FieldProblemObservesRk4OrderFour) {
  StudiesServer server;
  v1::RunConvergenceRequest request;
  request.set_problem(v1::STUDY_PROBLEM_FIELD);
  request.add_integrators(v1::INTEGRATOR_RK4);
  for (int n : {16, 32, 64, 128}) request.add_steps(n);
  // Smooth and slow (2 octaves from f_0 = 0.5): a path of ~1 unit that stays
  // asymptotic before lattice-face crossings (the noise is only C2) lower
  // RK4's order; as in tests/analysis/field_study_test.cc.
  request.mutable_field()->set_seed(11);
  request.mutable_field()->mutable_fbm()->set_octaves(2);
  request.mutable_field()->mutable_fbm()->set_frequency(0.5);
  request.mutable_field_start()->set_x(0.1);
  request.mutable_field_start()->set_y(0.2);
  request.mutable_field_start()->set_z(0.3);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.problem(), v1::STUDY_PROBLEM_FIELD);
  EXPECT_EQ(response.duration(), 1);
  EXPECT_EQ(response.reference_steps(), 16 * 128);
  ASSERT_EQ(response.rows_size(), 4);
  for (const v1::StudyRow& row : response.rows()) {
    EXPECT_FALSE(row.has_drift());  // no invariant: unset, never NaN
    EXPECT_FALSE(row.has_max_drift());
    EXPECT_GT(row.final_error(), 0);
  }
  ASSERT_EQ(response.summaries_size(), 1);
  EXPECT_NEAR(response.summaries(0).observed_order(), 4, 0.3);
}

// field_spec: any FieldSpec. The 2D rotation v = ω (−y, x) from (1, 0) is
// a circle of radius 1; the response echoes the field with its defaults.
TEST(RunConvergence, FieldSpecStudiesA2DFieldInItsPlane) {
  StudiesServer server;
  v1::RunConvergenceRequest request;
  request.set_problem(v1::STUDY_PROBLEM_FIELD);
  request.add_integrators(v1::INTEGRATOR_MIDPOINT);
  request.add_integrators(v1::INTEGRATOR_RK4);
  for (int n : {32, 64, 128, 256}) request.add_steps(n);
  request.set_duration(2);
  v1::FieldSpec* field = request.mutable_field_spec();
  field->set_dimension(2);
  v1::FieldTerm* term = field->add_terms();
  term->set_kind(v1::FIELD_KIND_ROTATION);
  term->set_rate(1.5);
  request.mutable_field_start()->set_x(1);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.field_spec().dimension(), 2);
  ASSERT_EQ(response.field_spec().terms_size(), 1);
  EXPECT_EQ(response.field_spec().terms(0).kind(), v1::FIELD_KIND_ROTATION);
  EXPECT_EQ(response.field_spec().terms(0).rate(), 1.5);
  EXPECT_EQ(response.field_start().x(), 1);
  EXPECT_EQ(response.field_time(), 0);
  EXPECT_NEAR(Summary(response, v1::INTEGRATOR_MIDPOINT)->observed_order(), 2, 0.1);
  EXPECT_NEAR(Summary(response, v1::INTEGRATOR_RK4)->observed_order(), 4, 0.1);
  for (const v1::StudyRow& row : response.rows()) {
    // Midpoint's one-step map on a rotation: det = 1 + (ωh)⁴/4 (|R(iωh)|²
    // with R(z) = 1 + z + z²/2), so after N steps (1 + (ωh)⁴/4)^N − 1.
    if (row.integrator() != v1::INTEGRATOR_MIDPOINT) continue;
    const double x = 1.5 * row.h();
    const double expected = std::pow(1 + std::pow(x, 4) / 4, row.steps()) - 1;
    EXPECT_NEAR(row.volume_error(), expected, 1e-13 + 1e-9 * expected) << row.steps();
  }
}

// record_paths: the rows' states reach the client; RK4's circle path stays
// on the unit circle to its O(h^4) error, its last point is where its error
// is measured, and the state cap is an INVALID_ARGUMENT naming the field.
TEST(RunConvergence, RecordPathsReturnsEveryRowsStates) {
  StudiesServer server;
  v1::RunConvergenceRequest request;
  request.add_integrators(v1::INTEGRATOR_RK4);
  request.add_steps(32);
  request.set_record_paths(true);
  v1::RunConvergenceResponse response;
  grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::StudyRow& row = response.rows(0);
  ASSERT_EQ(row.path_size(), 2 * 33);
  EXPECT_EQ(row.path(0), 1);
  EXPECT_EQ(row.path(1), 0);
  for (int k = 0; k <= 32; ++k) {
    // RK4's step scales the radius by |R(ih)| ≈ 1 − h⁶/144: 32 steps of
    // h = 2π/32 lose 1.3e-5.
    EXPECT_NEAR(std::hypot(row.path(2 * k), row.path(2 * k + 1)), 1, 2e-5) << k;
  }
  const double t = response.duration();
  EXPECT_DOUBLE_EQ(std::hypot(row.path(64) - std::cos(t), row.path(65) - std::sin(t)),
                   row.final_error());
  request.clear_steps();
  request.add_steps(200'000);
  status = server.Run(request, &response);
  ExpectError(status, grpc::StatusCode::INVALID_ARGUMENT, "record_paths");
}

// The old 3D curl-noise `field` is echoed as a one-term FieldSpec.
TEST(RunConvergence, CurlNoiseFieldIsEchoedAsAFieldSpec) {
  StudiesServer server;
  v1::RunConvergenceRequest request;
  request.set_problem(v1::STUDY_PROBLEM_FIELD);
  request.add_integrators(v1::INTEGRATOR_RK4);
  request.add_steps(8);
  request.add_steps(16);
  request.mutable_field()->set_seed(11);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.field_spec().dimension(), 3);
  ASSERT_EQ(response.field_spec().terms_size(), 1);
  EXPECT_EQ(response.field_spec().terms(0).kind(), v1::FIELD_KIND_CURL_NOISE);
  EXPECT_EQ(response.field_spec().terms(0).curl().seed(), 11u);
}

// Curl noise with a sphere obstacle plus a wind, in 3D: the study runs, and
// the field is still divergence-free, so every row has a volume error.
TEST(RunConvergence, FieldSpecWithObstaclesAndAnalyticTermsRuns) {
  StudiesServer server;
  v1::RunConvergenceRequest request;
  request.set_problem(v1::STUDY_PROBLEM_FIELD);
  request.add_integrators(v1::INTEGRATOR_RK4);
  request.set_reference(v1::REFERENCE_SELF);
  for (int n : {16, 32, 64}) request.add_steps(n);
  v1::FieldSpec* field = request.mutable_field_spec();
  v1::FieldTerm* curl = field->add_terms();
  curl->set_kind(v1::FIELD_KIND_CURL_NOISE);
  v1::Shape* sphere = curl->mutable_curl()->mutable_obstacles()->add_shapes();
  sphere->set_kind(v1::SHAPE_KIND_SPHERE);
  sphere->mutable_center()->set_x(0.8);
  sphere->set_radius(0.3);
  v1::FieldTerm* wind = field->add_terms();
  wind->set_kind(v1::FIELD_KIND_UNIFORM);
  wind->mutable_velocity()->set_x(0.5);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(response.rows_size(), 3);
  for (const v1::StudyRow& row : response.rows()) {
    EXPECT_TRUE(row.has_volume_error()) << row.steps();
  }
  EXPECT_LT(response.rows(2).volume_error(), response.rows(0).volume_error());  // falls with h
  EXPECT_EQ(response.field_spec().terms_size(), 2);
}

TEST(RunConvergence, DecayMapsInstabilitySkipsAndUnsetOrders) {
  StudiesServer server;
  v1::RunConvergenceRequest request;  // all integrators that apply
  request.set_problem(v1::STUDY_PROBLEM_DECAY);
  for (int n : {16, 32, 64, 128}) request.add_steps(n);  // h λ = 3.1, 1.6, 0.8, 0.4
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const v1::IntegratorSummary* euler = Summary(response, v1::INTEGRATOR_EULER);
  const v1::IntegratorSummary* backward = Summary(response, v1::INTEGRATOR_BACKWARD_EULER);
  const v1::IntegratorSummary* leapfrog = Summary(response, v1::INTEGRATOR_LEAPFROG);
  ASSERT_NE(euler, nullptr);
  ASSERT_NE(backward, nullptr);
  ASSERT_NE(leapfrog, nullptr);
  ASSERT_TRUE(euler->has_largest_unstable_h());
  EXPECT_DOUBLE_EQ(euler->largest_unstable_h(), 1.0 / 16);
  EXPECT_FALSE(backward->has_largest_unstable_h());
  EXPECT_TRUE(leapfrog->skipped());
  EXPECT_FALSE(leapfrog->note().empty());
  EXPECT_FALSE(leapfrog->has_observed_order());
  EXPECT_EQ(leapfrog->nominal_order(), 2);  // known even when skipped
  EXPECT_EQ(response.rows(0).integrator(), v1::INTEGRATOR_EULER);
  EXPECT_TRUE(response.rows(0).unstable());
}

// Every double and float anywhere in `message` is finite (the rule for every
// RPC: an accepted request never yields NaN or inf).
void ExpectAllFinite(const google::protobuf::Message& message, const std::string& path = "") {
  const google::protobuf::Descriptor* descriptor = message.GetDescriptor();
  const google::protobuf::Reflection* reflection = message.GetReflection();
  using FD = google::protobuf::FieldDescriptor;
  for (int f = 0; f < descriptor->field_count(); ++f) {
    const FD* field = descriptor->field(f);
    const int n = field->is_repeated() ? reflection->FieldSize(message, field) : 1;
    for (int i = 0; i < n; ++i) {
      const std::string where = absl::StrCat(path, field->name(), field->is_repeated() ? "[" : "",
                                             field->is_repeated() ? absl::StrCat(i, "]") : "");
      switch (field->cpp_type()) {
        case FD::CPPTYPE_DOUBLE: {
          const double v = field->is_repeated() ? reflection->GetRepeatedDouble(message, field, i)
                                                : reflection->GetDouble(message, field);
          EXPECT_TRUE(std::isfinite(v)) << where << " = " << v;
          break;
        }
        case FD::CPPTYPE_FLOAT: {
          const float v = field->is_repeated() ? reflection->GetRepeatedFloat(message, field, i)
                                               : reflection->GetFloat(message, field);
          EXPECT_TRUE(std::isfinite(v)) << where << " = " << v;
          break;
        }
        case FD::CPPTYPE_MESSAGE:
          ExpectAllFinite(field->is_repeated() ? reflection->GetRepeatedMessage(message, field, i)
                                               : reflection->GetMessage(message, field),
                          where + ".");
          break;
        default:
          break;
      }
    }
  }
}

// Issue 9, defect 6: steps 16, 32 over 10^4 laps gave midpoint rows
// final_error = inf and 6.5e25 with unstable = false. Exploding rows are
// unstable, say where they blew up, and every number is finite.
TEST(RunConvergence, CircleOverTenThousandLapsMarksBlowUpsWithFiniteNumbers) {
  StudiesServer server;
  v1::RunConvergenceRequest request;  // circle, all integrators
  request.add_steps(16);
  request.add_steps(32);
  request.set_laps(1e4);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ExpectAllFinite(response);
  ASSERT_EQ(response.rows_size(), 14);  // 7 integrators x 2
  int blown = 0;
  for (const v1::StudyRow& row : response.rows()) {
    const bool explodes =
        row.integrator() == v1::INTEGRATOR_MIDPOINT || row.integrator() == v1::INTEGRATOR_EULER;
    EXPECT_EQ(row.unstable(), explodes) << row.integrator() << " " << row.steps();
    EXPECT_EQ(row.has_blow_up_step(), explodes) << row.integrator() << " " << row.steps();
    EXPECT_EQ(row.steps(), row.h() > 0.3 ? 160'000 : 320'000);  // per lap × laps
    if (explodes) {
      ++blown;
      EXPECT_GT(row.blow_up_step(), 0);
      EXPECT_LT(row.blow_up_step(), row.steps());
      EXPECT_GT(row.final_error(), 9);  // radius past 10, not inf
      EXPECT_LT(row.final_error(), 1e3);
    }
  }
  EXPECT_EQ(blown, 4);
  const v1::IntegratorSummary* midpoint = Summary(response, v1::INTEGRATOR_MIDPOINT);
  ASSERT_NE(midpoint, nullptr);
  EXPECT_FALSE(midpoint->has_observed_order());
  EXPECT_TRUE(midpoint->has_largest_unstable_h());
}

// The other problems at their extremes: the oscillator with one step of
// 10^6 s, decay with λh = 10^11, and a particle in curl noise with huge
// steps, every integrator: finite numbers throughout.
TEST(RunConvergence, ExtremeStepsOnEveryProblemGiveFiniteNumbers) {
  StudiesServer server;
  std::vector<v1::RunConvergenceRequest> requests(3);
  requests[0].set_problem(v1::STUDY_PROBLEM_OSCILLATOR);
  requests[0].set_duration(1e6);
  requests[1].set_problem(v1::STUDY_PROBLEM_DECAY);
  requests[1].set_duration(1e6);
  requests[1].set_decay_rate(1e6);
  requests[2].set_problem(v1::STUDY_PROBLEM_FIELD);
  requests[2].set_duration(1e6);
  requests[2].mutable_field()->mutable_fbm()->set_frequency(4);
  for (v1::RunConvergenceRequest& request : requests) {
    request.add_steps(1);
    request.add_steps(10);
    v1::RunConvergenceResponse response;
    const grpc::Status status = server.Run(request, &response);
    ASSERT_TRUE(status.ok()) << request.problem() << ": " << status.error_message();
    ExpectAllFinite(response, absl::StrCat("problem ", request.problem(), ": "));
    EXPECT_GT(response.rows_size(), 0);
  }
}

// nominal_order is the table's: 1, 1, 2, 4, 1, 2, 2.
TEST(RunConvergence, SummariesCarryTheNominalOrder) {
  StudiesServer server;
  v1::RunConvergenceRequest request;
  request.set_problem(v1::STUDY_PROBLEM_OSCILLATOR);
  request.add_steps(16);
  v1::RunConvergenceResponse response;
  const grpc::Status status = server.Run(request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const std::pair<v1::Integrator, int> expected[] = {
      {v1::INTEGRATOR_EULER, 1},
      {v1::INTEGRATOR_BACKWARD_EULER, 1},
      {v1::INTEGRATOR_MIDPOINT, 2},
      {v1::INTEGRATOR_RK4, 4},
      {v1::INTEGRATOR_SYMPLECTIC_EULER, 1},
      {v1::INTEGRATOR_LEAPFROG, 2},
      {v1::INTEGRATOR_IMPLICIT_MIDPOINT, 2},
  };
  // Every integrator applies to the oscillator: one summary each, every
  // value of the enum but UNSPECIFIED listed above.
  ASSERT_EQ(response.summaries_size(), static_cast<int>(std::size(expected)));
  ASSERT_EQ(v1::Integrator_descriptor()->value_count(), response.summaries_size() + 1);
  for (const auto& [integrator, order] : expected) {
    const v1::IntegratorSummary* s = Summary(response, integrator);
    ASSERT_NE(s, nullptr) << integrator;
    EXPECT_EQ(s->nominal_order(), order) << integrator;
  }
}

TEST(RunConvergenceValidation, BadInputsNameTheirField) {
  StudiesServer server;
  v1::RunConvergenceResponse response;
  const auto kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
  {
    v1::RunConvergenceRequest r;
    r.add_integrators(v1::INTEGRATOR_RK4);
    r.add_integrators(v1::INTEGRATOR_UNSPECIFIED);
    ExpectError(server.Run(r, &response), kInvalid, "integrators[1]");
  }
  {
    v1::RunConvergenceRequest r;
    r.add_integrators(static_cast<v1::Integrator>(42));
    ExpectError(server.Run(r, &response), kInvalid, "integrators[0]");
  }
  {
    v1::RunConvergenceRequest r;
    r.add_integrators(v1::INTEGRATOR_RK4);
    r.add_integrators(v1::INTEGRATOR_RK4);
    ExpectError(server.Run(r, &response), kInvalid, "integrators[1]");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(static_cast<v1::StudyProblem>(9));
    ExpectError(server.Run(r, &response), kInvalid, "problem");
  }
  {
    v1::RunConvergenceRequest r;
    r.add_steps(16);
    r.add_steps(0);
    ExpectError(server.Run(r, &response), kInvalid, "steps[1]");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_laps(NAN);
    ExpectError(server.Run(r, &response), kInvalid, "laps");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_DECAY);
    r.set_duration(0);  // set explicitly: (0, 1e6]
    ExpectError(server.Run(r, &response), kInvalid, "duration");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_DECAY);
    r.set_decay_rate(-1);
    ExpectError(server.Run(r, &response), kInvalid, "decay_rate");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_newton_tolerance(2);
    ExpectError(server.Run(r, &response), kInvalid, "newton_tolerance");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_newton_max_iterations(0);
    ExpectError(server.Run(r, &response), kInvalid, "newton_max_iterations");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.mutable_field_start()->set_y(INFINITY);
    ExpectError(server.Run(r, &response), kInvalid, "field_start.y");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.mutable_field()->mutable_fbm()->set_octaves(50);
    ExpectError(server.Run(r, &response), kInvalid, "field.fbm.octaves");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.mutable_field()->set_seed(1);
    r.mutable_field_spec()->set_dimension(3);
    ExpectError(server.Run(r, &response), kInvalid, "field, field_spec and session_id");
  }
  {
    v1::RunConvergenceRequest r;  // the new field forms need the field problem
    r.mutable_field_spec()->set_dimension(3);
    ExpectError(server.Run(r, &response), kInvalid, "field_spec applies to problem");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_OSCILLATOR);
    r.set_field_time(1);
    ExpectError(server.Run(r, &response), kInvalid, "field_time applies to problem");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.mutable_field_spec()->set_dimension(4);
    ExpectError(server.Run(r, &response), kInvalid, "field_spec.dimension");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.mutable_field_spec()->add_terms()->set_kind(v1::FIELD_KIND_POINT_VORTEX);
    r.mutable_field_spec()->mutable_terms(0)->set_core_radius(-1);
    ExpectError(server.Run(r, &response), kInvalid, "field_spec.terms[0].core_radius");
  }
  {
    v1::RunConvergenceRequest r;  // a 2D field is studied in its plane
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.mutable_field_spec()->set_dimension(2);
    r.mutable_field_start()->set_z(0.5);
    ExpectError(server.Run(r, &response), kInvalid, "field_start.z = 0.5 must be 0");
  }
  {
    v1::RunConvergenceRequest r;
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.set_field_time(-2e9);
    ExpectError(server.Run(r, &response), kInvalid, "field_time");
  }
  {
    v1::RunConvergenceRequest r;  // this StudiesService hosts no sessions
    r.set_problem(v1::STUDY_PROBLEM_FIELD);
    r.set_session_id("s-0123456789ab");
    ExpectError(server.Run(r, &response), grpc::StatusCode::FAILED_PRECONDITION, "no sessions");
  }
  {
    v1::RunConvergenceRequest r;  // leapfrog needs x'' = a; decay is first-order
    r.set_problem(v1::STUDY_PROBLEM_DECAY);
    r.add_integrators(v1::INTEGRATOR_LEAPFROG);
    ExpectError(server.Run(r, &response), grpc::StatusCode::FAILED_PRECONDITION, "leapfrog");
  }
}

TEST(RunConvergenceLimits, OverMaxStudyStepsIsResourceExhausted) {
  ServerLimits limits;
  limits.max_study_steps = 10000;
  StudiesServer server(limits);
  v1::RunConvergenceRequest request;
  request.add_integrators(v1::INTEGRATOR_RK4);
  request.add_steps(20000);
  v1::RunConvergenceResponse response;
  ExpectError(server.Run(request, &response), grpc::StatusCode::RESOURCE_EXHAUSTED,
              "max_study_steps");
  // The field problem's reference counts: 16 · 1000 = 16000 > 10000.
  request.set_problem(v1::STUDY_PROBLEM_FIELD);
  request.set_steps(0, 1000);
  ExpectError(server.Run(request, &response), grpc::StatusCode::RESOURCE_EXHAUSTED,
              "max_study_steps");
  request.set_problem(v1::STUDY_PROBLEM_CIRCLE);
  request.set_steps(0, 2000);  // at the limit: forward, back, timed, 2 for the volume
  EXPECT_TRUE(server.Run(request, &response).ok());
  request.set_steps(0, 2001);
  ExpectError(server.Run(request, &response), grpc::StatusCode::RESOURCE_EXHAUSTED,
              "max_study_steps");
}

constexpr double kPromptSeconds = 3;

// 10^9 RK4 steps (about half a minute) on a server that allows them; the
// deadline or cancellation stops the study at its next poll (every 65536
// steps).
v1::RunConvergenceRequest LongStudy() {
  v1::RunConvergenceRequest request;
  request.add_integrators(v1::INTEGRATOR_RK4);
  request.add_steps(10'000'000);
  request.set_laps(100);
  return request;
}

ServerLimits GenerousLimits() {
  ServerLimits limits;
  limits.max_study_steps = 1'000'000'000'000;
  return limits;
}

TEST(RunConvergenceDeadline, LongStudyStopsAtTheDeadline) {
  StudiesServer server(GenerousLimits());
  v1::RunConvergenceResponse response;
  const auto start = Clock::now();
  const grpc::Status status = server.Run(LongStudy(), &response, /*deadline_ms=*/10);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), kPromptSeconds);
  EXPECT_LT(server.Shutdown(), kPromptSeconds);
}

TEST(RunConvergenceDeadline, CancelledStudyStops) {
  StudiesServer server(GenerousLimits());
  v1::RunConvergenceResponse response;
  grpc::ClientContext context;
  std::thread canceller = CancelOnceTheHandlerWorks(&context);
  const grpc::Status status = server.stub().RunConvergence(&context, LongStudy(), &response);
  canceller.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_LT(server.Shutdown(), kPromptSeconds);
}

}  // namespace
}  // namespace eddy::service
