// FieldsService: the eddy.v1.Fields RPCs (sample noise, sample velocity,
// render LIC) as a synchronous gRPC service. Each handler converts and
// validates the request once (convert_fields.h), calls the numerical core
// (server/analysis/sampling.h, lic.h) and converts the result back.
//
// The handlers block while they compute, so they belong on the sync
// server's thread pool (never on a callback reactor). Long work polls the
// call every few thousand samples (every row for LIC) and stops with
// DEADLINE_EXCEEDED or CANCELLED. RenderLic splits its rows over one thread
// per hardware thread (its own, joined before it returns); the picture is
// bit-identical to the core's single-threaded eddy::RenderLic.
//
// Sampling semantics (fields.proto has the contract):
//   - Grid sample i has, with i = i_0 + counts[0] (i_1 + counts[1] (i_2 + ...))
//     (axis 0 fastest), coordinate k
//       x_k = min[k] + i_k * ((max[k] - min[k]) / (counts[k] - 1)),
//     or min[k] when counts[k] = 1.
//   - Coordinates (points, grid bounds) must be finite with |x| <= 1e9.
//   - Noise: NOISE_KIND_PERLIN is one octave of Perlin noise of
//     Permutation(seed); NOISE_KIND_FBM is FbmNoise<D> (steady) of the
//     FbmSpec's bands, and FbmNoise4 in 4D (sampling.h).
//   - Limits: convert_fields.h (samples, LIC steps, response bytes).
//
// Example:
//   FieldsService fields(limits);
//   grpc::ServerBuilder builder;
//   builder.RegisterService(&fields);

#ifndef EDDY_SERVER_SERVICE_FIELDS_SERVICE_H_
#define EDDY_SERVER_SERVICE_FIELDS_SERVICE_H_

#include "eddy/v1/fields.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/limits.h"

namespace eddy::service {

// Every RPC needs the viewer role (auth.h). Thread-safe: handlers share only
// the immutable limits and the thread-safe Authorizer.
class FieldsService final : public eddy::v1::Fields::Service {
 public:
  // `auth` must outlive the service; null allows every call.
  explicit FieldsService(const ServerLimits& limits, const Authorizer* auth = nullptr)
      : limits_(limits), auth_(auth) {}

  grpc::Status SampleNoise(grpc::ServerContext* context, const v1::SampleNoiseRequest* request,
                           v1::SampleNoiseResponse* response) override;
  grpc::Status SampleVelocity(grpc::ServerContext* context,
                              const v1::SampleVelocityRequest* request,
                              v1::SampleVelocityResponse* response) override;
  grpc::Status RenderLic(grpc::ServerContext* context, const v1::RenderLicRequest* request,
                         v1::RenderLicResponse* response) override;

 private:
  const ServerLimits limits_;
  const Authorizer* const auth_;
};

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_FIELDS_SERVICE_H_
