#include "server/service/convert_fields.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "absl/numeric/int128.h"
#include "absl/strings/str_cat.h"
#include "glm/glm.hpp"
#include "google/protobuf/io/coded_stream.h"
#include "server/service/convert_types.h"
#include "server/service/request_checks.h"
#include "server/util/status.h"

namespace eddy::service {
namespace {

constexpr int kDefaultNoiseDimension = 3;
constexpr double kLicContrastStd = 0.15;  // `contrast`: LicParams::contrast_std

// Bytes of a varint holding v (protobuf's own count).
int64_t VarintBytes(uint64_t v) {
  return static_cast<int64_t>(google::protobuf::io::CodedOutputStream::VarintSize64(v));
}

// A length-delimited field of `length` bytes: tag (at most 2 bytes for
// field numbers below 2048), length varint, payload. Empty fields cost 0.
int64_t LengthDelimitedBytes(int64_t length) {
  if (length == 0) return 0;
  return 2 + VarintBytes(static_cast<uint64_t>(length)) + length;
}

// INVALID_ARGUMENT unless `value` is finite with |value| <= kMaxSampleCoordinate.
// The name is built only on failure (this runs once per coordinate).
template <typename NameFn>
absl::Status CheckCoordinate(double value, NameFn&& name) {
  if (std::fabs(value) <= kMaxSampleCoordinate) return absl::OkStatus();
  return CheckRange(name(), value, -kMaxSampleCoordinate, kMaxSampleCoordinate);
}

absl::Status CheckSampleLimit(const std::string& what, int64_t samples,
                              const ServerLimits& limits) {
  if (samples > limits.max_samples) {
    return LimitExceeded(what, samples, limits.max_samples, "max_samples");
  }
  return absl::OkStatus();
}

absl::Status CheckResponseBytes(int64_t bytes, const ServerLimits& limits) {
  if (bytes > limits.max_message_bytes) {
    return LimitExceeded("the response's encoded size in bytes (estimated from above)", bytes,
                         limits.max_message_bytes, "max_message_bytes");
  }
  return absl::OkStatus();
}

absl::StatusOr<SampleSet> PointsFromProto(const v1::PointList& points, int dimension,
                                          const ServerLimits& limits) {
  if (points.dimension() != dimension) {
    return absl::InvalidArgumentError(absl::StrCat("points.dimension = ", points.dimension(),
                                                   " must equal the sampled dimension ",
                                                   dimension));
  }
  const int n = points.coords_size();
  if (n == 0) {
    return absl::InvalidArgumentError("points.coords is empty; at least one point is required");
  }
  if (n % dimension != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "points.coords has ", n, " values, not a multiple of points.dimension = ", dimension));
  }
  EDDY_RETURN_IF_ERROR(CheckSampleLimit("the number of points", n / dimension, limits));
  for (int i = 0; i < n; ++i) {
    EDDY_RETURN_IF_ERROR(
        CheckCoordinate(points.coords(i), [i] { return absl::StrCat("points.coords[", i, "]"); }));
  }
  return SampleSet::Points(dimension, points.coords().data(), n / dimension);
}

absl::StatusOr<SampleSet> GridFromProto(const v1::Grid& grid, int dimension,
                                        const ServerLimits& limits) {
  const std::pair<const char*, int> axes[] = {{"grid.counts", grid.counts_size()},
                                              {"grid.min", grid.min_size()},
                                              {"grid.max", grid.max_size()}};
  for (const auto& [name, size] : axes) {
    if (size != dimension) {
      return absl::InvalidArgumentError(absl::StrCat(
          name, " has ", size, " axes; it must have one per sampled dimension (", dimension, ")"));
    }
  }
  std::array<uint32_t, kMaxSampleDimension> counts = {};
  std::array<double, kMaxSampleDimension> min = {}, max = {};
  // At most 4 factors below 2^32: the product is exact in 128 bits.
  absl::uint128 product = 1;
  for (int k = 0; k < dimension; ++k) {
    counts[k] = grid.counts(k);
    EDDY_RETURN_IF_ERROR(
        CheckIntRange(absl::StrCat("grid.counts[", k, "]"), counts[k], 1, UINT32_MAX));
    EDDY_RETURN_IF_ERROR(
        CheckCoordinate(grid.min(k), [k] { return absl::StrCat("grid.min[", k, "]"); }));
    EDDY_RETURN_IF_ERROR(
        CheckCoordinate(grid.max(k), [k] { return absl::StrCat("grid.max[", k, "]"); }));
    min[k] = grid.min(k);
    max[k] = grid.max(k);
    product *= counts[k];
  }
  if (product > static_cast<absl::uint128>(limits.max_samples)) {
    std::string samples;
    if (absl::Uint128High64(product) == 0) {
      samples = absl::StrCat(absl::Uint128Low64(product));
    } else {
      samples = absl::StrCat("more than 2^64 (", static_cast<double>(product), ")");
    }
    return absl::ResourceExhaustedError(
        absl::StrCat("the grid's samples (product of grid.counts) = ", samples,
                     " exceeds the limit ", limits.max_samples, " (eddyd --max_samples)"));
  }
  return SampleSet::Grid(dimension, counts, min, max);
}

// The samples of a sampling request's `where` oneof.
template <typename Request>
absl::StatusOr<SampleSet> SampleSetFromProto(const Request& request, int dimension,
                                             const ServerLimits& limits) {
  if (request.has_points()) return PointsFromProto(request.points(), dimension, limits);
  if (request.has_grid()) return GridFromProto(request.grid(), dimension, limits);
  return absl::InvalidArgumentError("points or grid is required (neither is set)");
}

absl::Status CheckTime(double time) { return CheckRange("time", time, -kMaxFieldTime, kMaxFieldTime); }

absl::Status CheckVec3(const std::string& name, const v1::Vec3& v) {
  EDDY_RETURN_IF_ERROR(CheckRange(name + ".x", v.x(), -kMaxLicCoordinate, kMaxLicCoordinate));
  EDDY_RETURN_IF_ERROR(CheckRange(name + ".y", v.y(), -kMaxLicCoordinate, kMaxLicCoordinate));
  return CheckRange(name + ".z", v.z(), -kMaxLicCoordinate, kMaxLicCoordinate);
}

bool IsZero(const v1::Vec3& v) { return v.x() == 0 && v.y() == 0 && v.z() == 0; }

// Unset slice axes default to the z = 0 plane.
absl::StatusOr<LicSlice> LicSliceFromProto(const v1::RenderLicRequest& request) {
  EDDY_RETURN_IF_ERROR(CheckVec3("slice_origin", request.slice_origin()));
  EDDY_RETURN_IF_ERROR(CheckVec3("slice_u", request.slice_u()));
  EDDY_RETURN_IF_ERROR(CheckVec3("slice_v", request.slice_v()));
  LicSlice slice;
  slice.origin = FromProto(request.slice_origin());
  if (!IsZero(request.slice_u())) slice.u_axis = FromProto(request.slice_u());
  if (!IsZero(request.slice_v())) slice.v_axis = FromProto(request.slice_v());
  const glm::dvec3 u(slice.u_axis[0], slice.u_axis[1], slice.u_axis[2]);
  const glm::dvec3 v(slice.v_axis[0], slice.v_axis[1], slice.v_axis[2]);
  const double lu = glm::length(u), lv = glm::length(v);
  if (!(lu > 1e-12) || !(lv > 1e-12)) {
    return absl::InvalidArgumentError(absl::StrCat(!(lu > 1e-12) ? "slice_u" : "slice_v",
                                                   " has length ", !(lu > 1e-12) ? lu : lv,
                                                   "; it must be > 1e-12"));
  }
  const double sine = glm::length(glm::cross(u, v)) / (lu * lv);
  if (!(sine > 1e-6)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "slice_v is parallel to slice_u (|sin angle| = ", sine, "; it must be > 1e-6)"));
  }
  return slice;
}

}  // namespace

int64_t EncodedSampleResponseBytes(int64_t count, int fields, int64_t doubles) {
  // dimension, count (tags and varints), and up to 4 packed grid counts.
  constexpr int64_t kHeader = (1 + 5) + (1 + 10) + (2 + 1 + 4 * 5);
  // Each of `fields` fields holds at most all the doubles; together they
  // hold `doubles` * count, each with its own tag and length.
  const int64_t payload = 8 * count * doubles;
  return kHeader + payload + fields * (2 + VarintBytes(static_cast<uint64_t>(payload)));
}

int64_t EncodedLicResponseBytes(int64_t pixels) {
  // width, height (varints), max_speed (double), gray (1 byte per pixel),
  // speed (4 bytes per pixel).
  constexpr int64_t kHeader = (1 + 5) + (1 + 5) + (1 + 8);
  return kHeader + LengthDelimitedBytes(pixels) + LengthDelimitedBytes(4 * pixels);
}

absl::StatusOr<NoiseQuery> NoiseQueryFromProto(const v1::SampleNoiseRequest& request,
                                               const ServerLimits& limits) {
  EDDY_RETURN_IF_ERROR(CheckFiniteNumbers(request, ""));
  NoiseQuery query;
  NoiseParams& noise = query.noise;
  EDDY_ASSIGN_OR_RETURN(noise.kind,
                        EnumFromProto(kNoiseKindTable, request.kind(), "kind", noise.kind));
  noise.dimension = request.has_dimension() ? request.dimension() : kDefaultNoiseDimension;
  noise.seed = request.seed();
  if (noise.kind == NoiseKind::kFbm) {
    EDDY_ASSIGN_OR_RETURN(noise.fbm, FbmFromProto(request.fbm(), "fbm."));
  }
  EDDY_RETURN_IF_ERROR(ValidateNoiseParams(noise));
  query.gradient = request.gradient();
  EDDY_ASSIGN_OR_RETURN(query.where, SampleSetFromProto(request, noise.dimension, limits));
  const int per_sample = query.gradient ? 1 + noise.dimension : 1;
  EDDY_RETURN_IF_ERROR(CheckResponseBytes(
      EncodedSampleResponseBytes(query.where.count, query.gradient ? 2 : 1, per_sample), limits));
  return query;
}

absl::StatusOr<VelocityQuery> VelocityQueryFromProto(const v1::SampleVelocityRequest& request,
                                                     const ServerLimits& limits) {
  EDDY_RETURN_IF_ERROR(CheckFiniteNumbers(request, ""));
  VelocityQuery query;
  EDDY_ASSIGN_OR_RETURN(query.field, FieldFromProto(request.field(), "field."));
  query.time = request.time();
  EDDY_RETURN_IF_ERROR(CheckTime(query.time));
  query.jacobian = request.jacobian();
  query.divergence = request.divergence();
  const int d = query.field.dimension;
  EDDY_ASSIGN_OR_RETURN(query.where, SampleSetFromProto(request, d, limits));
  const int per_sample = d + (query.jacobian ? d * d : 0) + (query.divergence ? 1 : 0);
  const int fields = 1 + (query.jacobian ? 1 : 0) + (query.divergence ? 1 : 0);
  EDDY_RETURN_IF_ERROR(CheckResponseBytes(
      EncodedSampleResponseBytes(query.where.count, fields, per_sample), limits));
  return query;
}

absl::StatusOr<LicQuery> LicQueryFromProto(const v1::RenderLicRequest& request,
                                           const ServerLimits& limits) {
  EDDY_RETURN_IF_ERROR(CheckFiniteNumbers(request, ""));
  LicQuery query;
  EDDY_ASSIGN_OR_RETURN(query.field, FieldFromProto(request.field(), "field."));
  LicParams& p = query.params;  // the defaults are LicParams'
  if (request.has_width()) {
    EDDY_RETURN_IF_ERROR(CheckIntRange("width", request.width(), 1, kMaxLicSize));
    p.width = static_cast<int>(request.width());
  }
  if (request.has_height()) {
    EDDY_RETURN_IF_ERROR(CheckIntRange("height", request.height(), 1, kMaxLicSize));
    p.height = static_cast<int>(request.height());
  }
  const int64_t pixels = int64_t{p.width} * p.height;
  EDDY_RETURN_IF_ERROR(CheckSampleLimit("width * height", pixels, limits));
  EDDY_RETURN_IF_ERROR(CheckResponseBytes(EncodedLicResponseBytes(pixels), limits));
  if (request.has_bounds()) {
    const v1::Box& b = request.bounds();
    p.min = {b.min().x(), b.min().y()};
    p.max = {b.max().x(), b.max().y()};
    const char* axis[2] = {"x", "y"};
    for (int k = 0; k < 2; ++k) {
      const std::string lo = absl::StrCat("bounds.min.", axis[k]);
      const std::string hi = absl::StrCat("bounds.max.", axis[k]);
      EDDY_RETURN_IF_ERROR(CheckRange(lo, p.min[k], -kMaxLicCoordinate, kMaxLicCoordinate));
      EDDY_RETURN_IF_ERROR(CheckRange(hi, p.max[k], -kMaxLicCoordinate, kMaxLicCoordinate));
      if (!(p.max[k] > p.min[k])) {
        return absl::InvalidArgumentError(
            absl::StrCat(hi, " = ", p.max[k], " must be > ", lo, " = ", p.min[k]));
      }
    }
  }
  p.time = request.time();
  EDDY_RETURN_IF_ERROR(CheckTime(p.time));
  if (request.has_length()) p.half_length = request.length();
  EDDY_RETURN_IF_ERROR(
      CheckRange("length", p.half_length, 0, kMaxLicHalfLength, Interval::kOpenClosed));
  // An unset step never exceeds the length: a short streak gets one step.
  p.step = request.has_step() ? request.step() : std::min(p.step, p.half_length);
  EDDY_RETURN_IF_ERROR(
      CheckRange("step", p.step, 0, std::min(p.half_length, kMaxLicStep), Interval::kOpenClosed));
  EDDY_RETURN_IF_ERROR(
      CheckRange("length / step", p.half_length / p.step, 0, kMaxLicStepsPerStreak));
  const int64_t steps = LicSteps(p);
  if (steps > limits.max_lic_steps) {
    return LimitExceeded("the streamline steps (width * height * 2 * floor(length / step))", steps,
                         limits.max_lic_steps, "max_lic_steps");
  }
  EDDY_ASSIGN_OR_RETURN(p.kernel,
                        EnumFromProto(kLicKernelTable, request.kernel(), "kernel", p.kernel));
  p.stepper = LicStepper::kRk4;
  p.seed = request.seed();
  p.contrast_std = request.contrast() ? kLicContrastStd : 0.0;
  if (query.field.dimension == 3) {
    EDDY_ASSIGN_OR_RETURN(query.slice, LicSliceFromProto(request));
  }
  return query;
}

void LicToProto(const LicImage& image, v1::RenderLicResponse* response) {
  response->set_width(image.width);
  response->set_height(image.height);
  const std::vector<uint8_t> gray = LicToGray8(image);
  response->set_gray(gray.data(), gray.size());
  std::string* speed = response->mutable_speed();
  speed->resize(4 * image.speed.size());
  float max_speed = 0;
  for (size_t i = 0; i < image.speed.size(); ++i) {
    uint32_t bits;
    std::memcpy(&bits, &image.speed[i], sizeof(bits));
    for (int b = 0; b < 4; ++b) (*speed)[4 * i + b] = static_cast<char>((bits >> (8 * b)) & 0xFF);
    max_speed = std::max(max_speed, image.speed[i]);
  }
  response->set_max_speed(max_speed);
}

}  // namespace eddy::service
