#include "server/service/studies_service.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/analysis/study.h"
#include "server/service/call_watch.h"
#include "server/service/convert_studies.h"
#include "server/service/grpc_status.h"

namespace eddy::service {

grpc::Status StudiesService::RunConvergence(grpc::ServerContext* context,
                                            const v1::RunConvergenceRequest* request,
                                            v1::RunConvergenceResponse* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "RunConvergence"); !s.ok())
    return s;
  const absl::StatusOr<StudyConfig> config = StudyConfigFromProto(*request, limits_);
  if (!config.ok()) return ToGrpcStatus(config.status());
  CallWatch watch(*context);
  const absl::StatusOr<StudyResult> result = RunConvergenceStudy(*config, watch.ShouldCancel());
  if (!result.ok()) {
    return ToGrpcStatus(watch.Explain(NameStudyStepsFlag(result.status()), "RunConvergence"));
  }
  StudyResultToProto(*result, response);
  return grpc::Status::OK;
}

}  // namespace eddy::service
