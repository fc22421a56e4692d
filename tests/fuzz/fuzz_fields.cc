// The Fields service's requests, one target each (FUZZ_FIELDS_RPC picks
// which at compile time): bytes -> parse -> the request's conversion
// (validation, --max_samples and --max_lic_steps under CheapLimits) -> when
// valid, the core call the RPC makes, which must then succeed:
//   fuzz_sample_noise     SampleNoiseRequest    -> eddy::SampleNoise
//   fuzz_sample_velocity  SampleVelocityRequest -> eddy::SampleVelocity
//   fuzz_render_lic       RenderLicRequest      -> eddy::RenderLic(Slice)
// Noise values are finite (fBm noise is bounded), LIC intensities in [0, 1].

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "eddy/v1/fields.pb.h"
#include "server/analysis/lic.h"
#include "server/analysis/sampling.h"
#include "server/field/field_params.h"
#include "server/service/convert_fields.h"
#include "tests/fuzz/fuzz_support.h"

namespace eddy::fuzz {
namespace {

void SampleNoiseOne(const v1::SampleNoiseRequest& request) {
  const absl::StatusOr<service::NoiseQuery> q = service::NoiseQueryFromProto(request, CheapLimits());
  if (!q.ok()) return;
  const int64_t n = q->where.count;
  std::vector<double> values(n), gradients(q->gradient ? n * q->where.dimension : 0);
  FUZZ_CHECK(SampleNoise(q->noise, q->where, values.data(),
                         q->gradient ? gradients.data() : nullptr)
                 .ok());
  for (double v : values) FUZZ_CHECK(std::isfinite(v));
}

void SampleVelocityOne(const v1::SampleVelocityRequest& request) {
  const absl::StatusOr<service::VelocityQuery> q =
      service::VelocityQueryFromProto(request, CheapLimits());
  if (!q.ok()) return;
  const int64_t n = q->where.count;
  const int d = q->field.dimension;
  std::vector<double> velocity(n * d), jacobian(q->jacobian ? n * d * d : 0),
      divergence(q->divergence ? n : 0);
  VelocityOutputs out;
  out.velocity = velocity.data();
  if (q->jacobian) out.jacobian = jacobian.data();
  if (q->divergence) out.divergence = divergence.data();
  FUZZ_CHECK(SampleVelocity(q->field, q->time, q->where, out).ok());
}

void RenderLicOne(const v1::RenderLicRequest& request) {
  const absl::StatusOr<service::LicQuery> q = service::LicQueryFromProto(request, CheapLimits());
  if (!q.ok()) return;
  absl::StatusOr<LicImage> image;
  if (q->field.dimension == 2) {
    image = RenderLic(*MakeField<double, 2>(q->field), q->params);
  } else {
    image = RenderLicSlice(*MakeField<double, 3>(q->field), q->slice, q->params);
  }
  FUZZ_CHECK(image.ok());
  FUZZ_CHECK(static_cast<int64_t>(image->intensity.size()) ==
             static_cast<int64_t>(image->width) * image->height);
  for (float v : image->intensity) FUZZ_CHECK(v >= 0 && v <= 1);
}

}  // namespace
}  // namespace eddy::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
#if FUZZ_FIELDS_RPC == 1
  eddy::v1::SampleNoiseRequest request;
  if (request.ParseFromArray(data, static_cast<int>(size))) eddy::fuzz::SampleNoiseOne(request);
#elif FUZZ_FIELDS_RPC == 2
  eddy::v1::SampleVelocityRequest request;
  if (request.ParseFromArray(data, static_cast<int>(size))) eddy::fuzz::SampleVelocityOne(request);
#elif FUZZ_FIELDS_RPC == 3
  eddy::v1::RenderLicRequest request;
  if (request.ParseFromArray(data, static_cast<int>(size))) eddy::fuzz::RenderLicOne(request);
#else
#error "FUZZ_FIELDS_RPC must be 1, 2 or 3"
#endif
  return 0;
}
