// SessionsService: the eddy.v1.Sessions adapter. Unary methods are
// synchronous handlers (they run on gRPC's sync thread pool and may wait,
// e.g. StepSession); WatchSession uses the callback API with raw byte
// buffers so that one encoded snapshot body is shared by every viewer.
//
// Each handler first asks the Authorizer (auth.h): GetSession, ListSessions
// and WatchSession need the viewer role, CreateSession, UpdateSession,
// StepSession and DeleteSession the operator role. A refused call returns
// before the manager is touched, so it changes nothing.

#ifndef EDDY_SERVER_SERVICE_SESSIONS_SERVICE_H_
#define EDDY_SERVER_SERVICE_SESSIONS_SERVICE_H_

#include "eddy/v1/sessions.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/session_manager.h"

namespace eddy::service {

class SessionsService final
    : public v1::Sessions::WithRawCallbackMethod_WatchSession<v1::Sessions::Service> {
 public:
  // `manager` and `auth` must outlive the service; a null `auth` allows
  // every call.
  explicit SessionsService(SessionManager* manager, const Authorizer* auth = nullptr)
      : manager_(manager), auth_(auth) {}

  grpc::Status CreateSession(grpc::ServerContext* context, const v1::CreateSessionRequest* request,
                             v1::Session* response) override;
  grpc::Status GetSession(grpc::ServerContext* context, const v1::GetSessionRequest* request,
                          v1::Session* response) override;
  grpc::Status ListSessions(grpc::ServerContext* context, const v1::ListSessionsRequest* request,
                            v1::ListSessionsResponse* response) override;
  grpc::Status UpdateSession(grpc::ServerContext* context, const v1::UpdateSessionRequest* request,
                             v1::Session* response) override;
  grpc::Status StepSession(grpc::ServerContext* context, const v1::StepSessionRequest* request,
                           v1::Session* response) override;
  grpc::Status DeleteSession(grpc::ServerContext* context, const v1::DeleteSessionRequest* request,
                             v1::DeleteSessionResponse* response) override;
  grpc::ServerWriteReactor<grpc::ByteBuffer>* WatchSession(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) override;

 private:
  SessionManager* const manager_;
  const Authorizer* const auth_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_SESSIONS_SERVICE_H_
