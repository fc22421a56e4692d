// StudiesService: the eddy.v1.Studies RPC (integrator convergence studies)
// as a synchronous gRPC service over RunConvergenceStudy (analysis/study.h).
//
// The handler blocks while the study runs, so it belongs on the sync
// server's thread pool. The study polls the call between rows and every
// 65536 steps and stops with DEADLINE_EXCEEDED or CANCELLED. The total
// steps (the field problem's reference included) are capped by
// --max_study_steps (RESOURCE_EXHAUSTED, before any work).
//
// Request mapping (studies.proto has the contract): the field problem
// integrates a particle in `field_spec`, the 3D curl noise `field`, or the
// field of the session `session_id` names (read with SessionManager::Get, a
// copy taken between its steps; the session is not otherwise touched) from
// `field_start` (UseField). INTEGRATOR_UNSPECIFIED entries in
// `integrators` are rejected (an empty list means all that apply).
//
// Example:
//   StudiesService studies(limits);
//   grpc::ServerBuilder builder;
//   builder.RegisterService(&studies);

#ifndef EDDY_SERVER_SERVICE_STUDIES_SERVICE_H_
#define EDDY_SERVER_SERVICE_STUDIES_SERVICE_H_

#include "eddy/v1/studies.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/limits.h"
#include "server/service/session_manager.h"

namespace eddy::service {

// Every RPC needs the viewer role (auth.h). Thread-safe: handlers share only
// the immutable limits, the thread-safe Authorizer and SessionManager.
class StudiesService final : public eddy::v1::Studies::Service {
 public:
  // `auth` and `sessions` must outlive the service; null auth allows every
  // call, null sessions rejects session_id (FAILED_PRECONDITION).
  explicit StudiesService(const ServerLimits& limits, const Authorizer* auth = nullptr,
                          SessionManager* sessions = nullptr)
      : limits_(limits), auth_(auth), sessions_(sessions) {}

  grpc::Status RunConvergence(grpc::ServerContext* context,
                              const v1::RunConvergenceRequest* request,
                              v1::RunConvergenceResponse* response) override;

 private:
  const ServerLimits limits_;
  const Authorizer* const auth_;
  SessionManager* const sessions_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_STUDIES_SERVICE_H_
