// Conversions for eddy/v1/fields.proto: each request becomes a validated
// query of the core's sampling and LIC functions (server/analysis), with the
// server's limits applied before any work; responses are written back.
//
// Limits (each RESOURCE_EXHAUSTED naming the eddyd flag):
//   - samples (points, grid cells; LIC pixels) <= --max_samples;
//   - LIC streamline steps, pixels * 2 * ceil(length / step), <=
//     --max_lic_steps (each step costs 4 field evaluations);
//   - the encoded response, estimated from above with protobuf's framing
//     (EncodedSampleResponseBytes), <= --max_message_bytes.

#ifndef EDDY_SERVER_SERVICE_CONVERT_FIELDS_H_
#define EDDY_SERVER_SERVICE_CONVERT_FIELDS_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "eddy/v1/fields.pb.h"
#include "server/analysis/lic.h"
#include "server/analysis/sampling.h"
#include "server/field/field_params.h"
#include "server/service/enum_table.h"
#include "server/service/limits.h"

namespace eddy::service {

inline constexpr EnumPair<v1::NoiseKind, NoiseKind> kNoiseKindTable[] = {
    {v1::NOISE_KIND_PERLIN, NoiseKind::kPerlin},
    {v1::NOISE_KIND_FBM, NoiseKind::kFbm},
    {v1::NOISE_KIND_NEAREST_GRADIENT, NoiseKind::kNearestGradient},
};
inline constexpr EnumPair<v1::LicKernel, LicKernel> kLicKernelTable[] = {
    {v1::LIC_KERNEL_BOX, LicKernel::kBox},
    {v1::LIC_KERNEL_HANN, LicKernel::kHann},
};

// An upper bound on the encoded size in bytes of a SampleNoiseResponse or
// SampleVelocityResponse that holds `count` samples with `doubles` doubles
// each, split over `fields` repeated double fields (each packed: tag, length
// varint, 8 bytes per value), plus its scalar fields and grid counts.
int64_t EncodedSampleResponseBytes(int64_t count, int fields, int64_t doubles);
// The same for a RenderLicResponse of `pixels` pixels.
int64_t EncodedLicResponseBytes(int64_t pixels);

struct NoiseQuery {
  NoiseParams noise;
  SampleSet where;  // borrows the request's coordinates
  bool gradient = false;
};
// REQUIRES: `request` outlives the query.
absl::StatusOr<NoiseQuery> NoiseQueryFromProto(const v1::SampleNoiseRequest& request,
                                               const ServerLimits& limits);

struct VelocityQuery {
  FieldParams field;
  double time = 0;
  SampleSet where;  // borrows the request's coordinates
  bool jacobian = false;
  bool divergence = false;
};
// REQUIRES: `request` outlives the query.
absl::StatusOr<VelocityQuery> VelocityQueryFromProto(const v1::SampleVelocityRequest& request,
                                                     const ServerLimits& limits);

struct LicQuery {
  FieldParams field;
  LicParams params;
  LicSlice slice;  // 3D fields only
};
absl::StatusOr<LicQuery> LicQueryFromProto(const v1::RenderLicRequest& request,
                                           const ServerLimits& limits);

// The header (dimension, count, grid counts) of a sampling response.
template <typename Response>
void WriteSampleHeader(const SampleSet& set, Response* response) {
  response->set_dimension(set.dimension);
  response->set_count(set.count);
  if (set.is_grid()) {
    for (int k = 0; k < set.dimension; ++k) response->add_grid_counts(set.counts[k]);
  }
}

void LicToProto(const LicImage& image, v1::RenderLicResponse* response);

}  // namespace eddy::service

#endif  // EDDY_SERVER_SERVICE_CONVERT_FIELDS_H_
