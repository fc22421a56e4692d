// RunConvergenceRequest bytes -> StudyRequestFromProto -> RunConvergenceStudy
// with --max_study_steps under CheapLimits: a valid request's study either
// runs (one row per integrator and step count, the response converts) or
// fails with a clear error (e.g. RESOURCE_EXHAUSTED over the step limit).
// A request naming a session_id gets a fixed session (the default 3D
// field, domain [-2, 2]^3, at t = 0.5), as a service's lookup would give.

#include <cstddef>
#include <cstdint>
#include <utility>

#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"
#include "eddy/v1/studies.pb.h"
#include "server/analysis/study.h"
#include "server/service/convert_studies.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eddy;
  v1::RunConvergenceRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  v1::Session session;
  session.set_id("s-000000000001");
  v1::Box* box = session.mutable_config()->mutable_domain_box();
  for (const auto& [corner, c] : {std::pair<v1::Vec3*, double>{box->mutable_min(), -2},
                                  {box->mutable_max(), 2}}) {
    corner->set_x(c);
    corner->set_y(c);
    corner->set_z(c);
  }
  session.set_time(0.5);
  const absl::StatusOr<service::StudyRequest> study = service::StudyRequestFromProto(
      request, fuzz::CheapLimits(), request.session_id().empty() ? nullptr : &session);
  if (!study.ok()) {
    FUZZ_CHECK(!study.status().message().empty());
    return 0;
  }
  const absl::StatusOr<StudyResult> result = RunConvergenceStudy(study->config);
  if (!result.ok()) {
    FUZZ_CHECK(result.status().code() != absl::StatusCode::kUnknown);
    FUZZ_CHECK(!service::NameStudyStepsFlag(result.status()).message().empty());
    return 0;
  }
  v1::RunConvergenceResponse response;
  service::StudyResultToProto(*result, *study, &response);
  FUZZ_CHECK(response.rows_size() > 0);
  FUZZ_CHECK(response.has_field_spec() == (result->problem == StudyProblem::kField));
  return 0;
}
