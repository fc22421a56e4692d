// Conversions between the wire contract (eddy.v1 messages) and the core's
// typed configs. Every *FromProto function validates what it converts — the
// one place where requests are checked — and returns INVALID_ARGUMENT (or
// FAILED_PRECONDITION / RESOURCE_EXHAUSTED) with a message that names the
// request field, its value and the allowed range. Unset optional fields get
// the documented defaults.

#ifndef EDDY_SERVER_SERVICE_CONVERT_H_
#define EDDY_SERVER_SERVICE_CONVERT_H_

#include <array>
#include <functional>
#include <string>

#include "absl/status/statusor.h"
#include "eddy/v1/sessions.pb.h"
#include "eddy/v1/types.pb.h"
#include "grpcpp/server_context.h"
#include "server/field/curl.h"
#include "server/field/field_params.h"
#include "server/integrate/integrators.h"
#include "server/service/limits.h"
#include "server/sim/simulation.h"

namespace eddy::service {

std::array<double, 3> FromProto(const v1::Vec3& v);
void ToProto(const std::array<double, 3>& a, v1::Vec3* v);

// `name` is the request field for messages (e.g. "config.integrator").
// INTEGRATOR_UNSPECIFIED gives `unspecified`.
absl::StatusOr<Integrator> IntegratorFromProto(int value, const std::string& name,
                                               Integrator unspecified);
v1::Integrator IntegratorToProto(Integrator integrator);

absl::StatusOr<FbmParams> FbmFromProto(const v1::FbmSpec& spec, const std::string& prefix);
absl::StatusOr<CurlNoiseParams> CurlNoiseFromProto(const v1::CurlNoiseSpec& spec, int dimension,
                                                   const std::string& prefix);
// An empty spec is one default curl-noise term in 3D.
absl::StatusOr<FieldParams> FieldFromProto(const v1::FieldSpec& spec, const std::string& prefix);
void ToProto(const FieldParams& params, v1::FieldSpec* spec);

// The run settings of a session, next to its SimulationConfig.
struct RunSettings {
  v1::RunState run_state = v1::RUN_STATE_RUNNING;
  double target_rate = 60;  // steps/s
  int snapshot_every = 1;
};

// Validates the whole config, including --max_particles.
absl::StatusOr<SimulationConfig> SimulationConfigFromProto(const v1::SessionConfig& config,
                                                           const ServerLimits& limits,
                                                           RunSettings* run);
// The config with every default filled in.
void ToProto(const SimulationConfig& config, const RunSettings& run, v1::SessionConfig* out);

// RUN_STATE_UNSPECIFIED is rejected here (callers decide what unset means).
absl::Status CheckRunState(int value, const std::string& name);

// CallWatch: whether a server call should stop early, because its client
// cancelled it or its deadline passed. Long handlers poll it every few
// thousand samples (or per row) and return its status. Not thread-safe: one
// per handler invocation, used on the handler's thread.
//
//   CallWatch watch(*context);
//   if (watch.Interrupted()) return ToGrpcStatus(watch.status("RunConvergence"));
//   RunConvergenceStudy(config, watch.ShouldCancel());
class CallWatch {
 public:
  // REQUIRES: `context` outlives the watch.
  explicit CallWatch(const grpc::ServerContextBase& context) : context_(context) {}

  // True once the deadline has passed or the call was cancelled (sticky:
  // the first reason seen is kept).
  bool Interrupted();
  // DEADLINE_EXCEEDED or CANCELLED (naming `what`, e.g. "SampleNoise"),
  // or OK while not interrupted.
  absl::Status status(const std::string& what) const;
  // Interrupted() as a should_cancel callback for the core; the callback
  // borrows this watch.
  std::function<bool()> ShouldCancel() {
    return [this] { return Interrupted(); };
  }

 private:
  const grpc::ServerContextBase& context_;
  absl::StatusCode reason_ = absl::StatusCode::kOk;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_CONVERT_H_
