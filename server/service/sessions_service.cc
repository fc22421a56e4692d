#include "server/service/sessions_service.h"

#include <chrono>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "server/service/grpc_status.h"
#include "server/service/parse_errors.h"

namespace eddy::service {
namespace {

// Assigns a StatusOr's value to *out, or returns its status.
template <typename T>
grpc::Status Reply(absl::StatusOr<T> result, T* out) {
  if (!result.ok()) return ToGrpcStatus(result.status());
  *out = std::move(result).value();
  return grpc::Status::OK;
}

// A reactor that only finishes with an error (bad request, unknown session).
class RejectReactor final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  explicit RejectReactor(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

}  // namespace

grpc::Status SessionsService::CreateSession(grpc::ServerContext* context,
                                            const v1::CreateSessionRequest* request,
                                            v1::Session* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kOperator, "CreateSession"); !s.ok())
    return s;
  return Reply(manager_->Create(request->config()), response);
}

grpc::Status SessionsService::GetSession(grpc::ServerContext* context,
                                         const v1::GetSessionRequest* request,
                                         v1::Session* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "GetSession"); !s.ok()) return s;
  return Reply(manager_->Get(request->id()), response);
}

grpc::Status SessionsService::ListSessions(grpc::ServerContext* context,
                                           const v1::ListSessionsRequest*,
                                           v1::ListSessionsResponse* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "ListSessions"); !s.ok()) return s;
  for (v1::Session& s : manager_->List()) *response->add_sessions() = std::move(s);
  return grpc::Status::OK;
}

grpc::Status SessionsService::UpdateSession(grpc::ServerContext* context,
                                            const v1::UpdateSessionRequest* request,
                                            v1::Session* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kOperator, "UpdateSession"); !s.ok())
    return s;
  return Reply(manager_->Update(*request), response);
}

grpc::Status SessionsService::StepSession(grpc::ServerContext* context,
                                          const v1::StepSessionRequest* request,
                                          v1::Session* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kOperator, "StepSession"); !s.ok())
    return s;
  const absl::Time deadline = absl::FromChrono(context->deadline());
  return Reply(manager_->Step(request->id(), request->steps(), deadline,
                              [context] { return context->IsCancelled(); }),
               response);
}

grpc::Status SessionsService::DeleteSession(grpc::ServerContext* context,
                                            const v1::DeleteSessionRequest* request,
                                            v1::DeleteSessionResponse*) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kOperator, "DeleteSession"); !s.ok())
    return s;
  return ToGrpcStatus(manager_->Delete(request->id()));
}

grpc::ServerWriteReactor<grpc::ByteBuffer>* SessionsService::WatchSession(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "WatchSession"); !s.ok()) {
    return new RejectReactor(s);
  }
  v1::WatchSessionRequest req;
  std::vector<grpc::Slice> slices;
  std::string bytes;
  if (request->Dump(&slices).ok()) {
    for (const grpc::Slice& s : slices)
      bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  if (!req.ParseFromString(bytes)) {
    return new RejectReactor(
        grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                     MalformedRequestMessage("/eddy.v1.Sessions/WatchSession")));
  }
  absl::StatusOr<ViewerOptions> options =
      ViewerOptionsFromProto(req, manager_->limits().max_message_bytes);
  if (!options.ok()) return new RejectReactor(ToGrpcStatus(options.status()));
  absl::StatusOr<std::shared_ptr<Session>> session = manager_->Find(req.id());
  if (!session.ok()) return new RejectReactor(ToGrpcStatus(session.status()));
  // Applies to every message of this call; gRPC compresses each one as it
  // is written, per viewer (the shared bodies cannot be compressed once).
  if (options->gzip) context->set_compression_algorithm(GRPC_COMPRESS_GZIP);
  auto* reactor = new WatchReactor((*session)->hub(), *options);
  reactor->Start(manager_->limits().max_viewers, manager_->viewer_budget());
  return reactor;
}

}  // namespace eddy::service
