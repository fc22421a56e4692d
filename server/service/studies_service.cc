#include "server/service/studies_service.h"

#include <optional>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/analysis/study.h"
#include "server/service/call_watch.h"
#include "server/service/convert_studies.h"
#include "server/service/grpc_status.h"
#include "server/service/request_checks.h"

namespace eddy::service {

grpc::Status StudiesService::RunConvergence(grpc::ServerContext* context,
                                            const v1::RunConvergenceRequest* request,
                                            v1::RunConvergenceResponse* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "RunConvergence"); !s.ok())
    return s;
  // A live session's field: its description now (a copy; the session runs on).
  std::optional<v1::Session> session;
  if (!request->session_id().empty()) {
    if (sessions_ == nullptr) {
      return ToGrpcStatus(absl::FailedPreconditionError("this server hosts no sessions"));
    }
    if (absl::Status s = CheckSessionId(request->session_id(), "session_id"); !s.ok()) {
      return ToGrpcStatus(s);
    }
    absl::StatusOr<v1::Session> s = sessions_->Get(request->session_id());
    if (!s.ok()) return ToGrpcStatus(s.status());
    session = *std::move(s);
  }
  const absl::StatusOr<StudyRequest> study =
      StudyRequestFromProto(*request, limits_, session.has_value() ? &*session : nullptr);
  if (!study.ok()) return ToGrpcStatus(study.status());
  CallWatch watch(*context);
  const absl::StatusOr<StudyResult> result =
      RunConvergenceStudy(study->config, watch.ShouldCancel());
  if (!result.ok()) {
    return ToGrpcStatus(watch.Explain(NameStudyStepsFlag(result.status()), "RunConvergence"));
  }
  StudyResultToProto(*result, *study, response);
  return grpc::Status::OK;
}

}  // namespace eddy::service
