#include "server/service/fields_service.h"

#include <algorithm>
#include <atomic>
#include <functional>
#include <memory>
#include <system_error>
#include <thread>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "server/analysis/lic.h"
#include "server/analysis/sampling.h"
#include "server/service/call_watch.h"
#include "server/service/convert_fields.h"
#include "server/service/grpc_status.h"

namespace eddy::service {
namespace {

// `n` zeroed doubles in `field`, returned for writing.
// REQUIRES: n fits an int (guaranteed by the response-size limit).
double* ResizeDoubles(google::protobuf::RepeatedField<double>* field, int64_t n) {
  field->Resize(static_cast<int>(n), 0.0);
  return field->mutable_data();
}

// Calls row(j) for every j in [0, rows) on up to `threads` threads (the
// calling one and threads - 1 more), each claiming the next unclaimed row,
// and returns once all have stopped. `watch` is polled (under a lock: it is
// not thread-safe) before each row; once it fires no further row starts,
// and RunRows returns false. REQUIRES: row(j) for distinct j may run at once.
bool RunRows(int rows, int threads, CallWatch& watch, const std::function<void(int)>& row) {
  std::atomic<int> next{0};
  std::atomic<bool> stopped{false};
  absl::Mutex mu;
  auto work = [&] {
    while (!stopped.load(std::memory_order_relaxed)) {
      {
        absl::MutexLock lock(&mu);
        if (watch.Interrupted()) {
          stopped = true;
          return;
        }
      }
      const int j = next.fetch_add(1);
      if (j >= rows) return;
      row(j);
    }
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < threads; ++t) {
    try {
      helpers.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // no thread to be had: fewer do the rows (the same image)
    }
  }
  work();
  for (std::thread& helper : helpers) helper.join();
  return !stopped;
}

// The LIC of `query`, its rows split over one thread per hardware thread:
// bit-identical to eddy::RenderLic (LicRenderer). CANCELLED once `watch`
// fires (the caller's watch.Explain names the reason).
absl::StatusOr<LicImage> RenderLicOnThreads(const LicQuery& query, CallWatch& watch) {
  std::unique_ptr<VelocityField<double, 2>> field2;
  std::unique_ptr<VelocityField<double, 3>> field3;
  absl::StatusOr<LicRenderer> renderer;
  if (query.field.dimension == 2) {
    field2 = MakeField<double, 2>(query.field);
    renderer = LicRenderer::Create(*field2, query.params);
  } else {
    field3 = MakeField<double, 3>(query.field);
    renderer = LicRenderer::CreateSlice(*field3, query.slice, query.params);
  }
  if (!renderer.ok()) return renderer.status();
  const int rows = renderer->height();
  const int threads = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, rows);
  if (renderer->samples_field() &&
      !RunRows(rows, threads, watch, [&](int j) { renderer->SampleRows(j, j + 1); })) {
    return absl::CancelledError("LIC cancelled while sampling the field");
  }
  if (!RunRows(rows, threads, watch, [&](int j) { renderer->TraceRows(j, j + 1); })) {
    return absl::CancelledError("LIC cancelled while tracing");
  }
  return std::move(*renderer).Finish();
}

}  // namespace

grpc::Status FieldsService::SampleNoise(grpc::ServerContext* context,
                                        const v1::SampleNoiseRequest* request,
                                        v1::SampleNoiseResponse* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "SampleNoise"); !s.ok()) return s;
  const absl::StatusOr<NoiseQuery> query = NoiseQueryFromProto(*request, limits_);
  if (!query.ok()) return ToGrpcStatus(query.status());
  CallWatch watch(*context);
  WriteSampleHeader(query->where, response);
  const int64_t n = query->where.count;
  double* values = ResizeDoubles(response->mutable_values(), n);
  double* gradients = query->gradient
                          ? ResizeDoubles(response->mutable_gradients(), n * query->where.dimension)
                          : nullptr;
  return ToGrpcStatus(watch.Explain(
      eddy::SampleNoise(query->noise, query->where, values, gradients, watch.ShouldCancel()),
      "SampleNoise"));
}

grpc::Status FieldsService::SampleVelocity(grpc::ServerContext* context,
                                           const v1::SampleVelocityRequest* request,
                                           v1::SampleVelocityResponse* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "SampleVelocity"); !s.ok())
    return s;
  const absl::StatusOr<VelocityQuery> query = VelocityQueryFromProto(*request, limits_);
  if (!query.ok()) return ToGrpcStatus(query.status());
  CallWatch watch(*context);
  WriteSampleHeader(query->where, response);
  const int64_t n = query->where.count;
  const int d = query->field.dimension;
  VelocityOutputs out;
  out.velocity = ResizeDoubles(response->mutable_velocities(), n * d);
  if (query->jacobian) out.jacobian = ResizeDoubles(response->mutable_jacobians(), n * d * d);
  if (query->divergence) out.divergence = ResizeDoubles(response->mutable_divergence(), n);
  return ToGrpcStatus(watch.Explain(
      eddy::SampleVelocity(query->field, query->time, query->where, out, watch.ShouldCancel()),
      "SampleVelocity"));
}

grpc::Status FieldsService::RenderLic(grpc::ServerContext* context,
                                      const v1::RenderLicRequest* request,
                                      v1::RenderLicResponse* response) {
  if (grpc::Status s = Authorize(auth_, *context, Role::kViewer, "RenderLic"); !s.ok()) return s;
  const absl::StatusOr<LicQuery> query = LicQueryFromProto(*request, limits_);
  if (!query.ok()) return ToGrpcStatus(query.status());
  CallWatch watch(*context);
  const absl::StatusOr<LicImage> image = RenderLicOnThreads(*query, watch);
  if (!image.ok()) return ToGrpcStatus(watch.Explain(image.status(), "RenderLic"));
  LicToProto(*image, response);
  return grpc::Status::OK;
}

}  // namespace eddy::service
