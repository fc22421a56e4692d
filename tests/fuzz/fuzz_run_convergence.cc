// RunConvergenceRequest bytes -> StudyConfigFromProto -> RunConvergenceStudy
// with --max_study_steps under CheapLimits: a valid request's study either
// runs (one row per integrator and step count, the response converts) or
// fails with a clear error (e.g. RESOURCE_EXHAUSTED over the step limit).

#include <cstddef>
#include <cstdint>

#include "absl/status/statusor.h"
#include "eddy/v1/studies.pb.h"
#include "server/analysis/study.h"
#include "server/service/convert_studies.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eddy;
  v1::RunConvergenceRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  const absl::StatusOr<StudyConfig> config =
      service::StudyConfigFromProto(request, fuzz::CheapLimits());
  if (!config.ok()) {
    FUZZ_CHECK(!config.status().message().empty());
    return 0;
  }
  const absl::StatusOr<StudyResult> result = RunConvergenceStudy(*config);
  if (!result.ok()) {
    FUZZ_CHECK(result.status().code() != absl::StatusCode::kUnknown);
    FUZZ_CHECK(!service::NameStudyStepsFlag(result.status()).message().empty());
    return 0;
  }
  v1::RunConvergenceResponse response;
  service::StudyResultToProto(*result, &response);
  FUZZ_CHECK(response.rows_size() > 0);
  return 0;
}
