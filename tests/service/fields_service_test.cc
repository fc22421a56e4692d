// FieldsService over a real loopback channel: every RPC against the core,
// edge validation, limits, deadlines and cancellation.

#include "server/service/fields_service.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eddy/v1/fields.grpc.pb.h"
#include "glm/glm.hpp"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "server/analysis/lic.h"
#include "server/field/curl.h"
#include "server/field/fbm.h"
#include "server/field/field_params.h"
#include "server/field/jet.h"
#include "server/field/noise.h"
#include "server/field/noise_vector.h"
#include "server/field/permutation.h"
#include "server/service/convert_fields.h"
#include "server/service/limits.h"
#include "tests/service/service_test_server.h"

namespace eddy::service {
namespace {

using Clock = std::chrono::steady_clock;

// An in-process server of Fields on 127.0.0.1 (a free port).
using FieldsServer = ServiceTestServer<FieldsService, v1::Fields>;

void SetPoints(int dimension, const std::vector<double>& coords, v1::PointList* points) {
  points->set_dimension(dimension);
  for (double c : coords) points->add_coords(c);
}

void SetGrid(const std::vector<uint32_t>& counts, const std::vector<double>& min,
             const std::vector<double>& max, v1::Grid* grid) {
  for (uint32_t c : counts) grid->add_counts(c);
  for (double m : min) grid->add_min(m);
  for (double m : max) grid->add_max(m);
}

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// A steady 3D curl-noise term (seed 5, 3 octaves at frequency 0.7) and the
// same field as core params.
void SetCurlTerm(v1::FieldTerm* term) {
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  term->mutable_curl()->set_seed(5);
  term->mutable_curl()->mutable_fbm()->set_octaves(3);
  term->mutable_curl()->mutable_fbm()->set_frequency(0.7);
}
CurlNoiseParams CurlParams() {
  CurlNoiseParams p;
  p.seed = 5;
  p.fbm.octaves = 3;
  p.fbm.frequency = 0.7;
  return p;
}

// An fBm with band weights and a turbulence region, as proto and as core params.
void SetFbm(v1::FbmSpec* spec) {
  spec->set_octaves(3);
  spec->set_frequency(1.3);
  spec->set_lacunarity(2.1);
  spec->set_gain(0.6);
  for (double w : {1.0, 0.5, 2.0}) spec->add_band_weights(w);
  v1::TurbulenceRegion* r = spec->mutable_region();
  r->set_enabled(true);
  r->mutable_center()->set_x(0.2);
  r->mutable_center()->set_y(0.1);
  r->set_radius(0.8);
  r->set_falloff(0.4);
  r->set_gain_inside(3);
}
FbmParams FbmCoreParams() {
  FbmParams p;
  p.octaves = 3;
  p.frequency = 1.3;
  p.lacunarity = 2.1;
  p.gain = 0.6;
  p.band_weights = {1.0, 0.5, 2.0};
  p.region.enabled = true;
  p.region.center = {0.2, 0.1, 0};
  p.region.radius = 0.8;
  p.region.falloff = 0.4;
  p.region.gain_inside = 3;
  return p;
}

const std::vector<double> kPoints3 = {3.14, 42, 7, 0.1, 0.2, 0.3, -1.7, 5.25, 0.5, 0.75, -0.5, 12};

// ---------------------------------------------------------------------------
// SampleNoise.

TEST(SampleNoise, PerlinSeed0AtPointsEqualsNoise3) {
  FieldsServer server;
  v1::SampleNoiseRequest request;
  request.set_gradient(true);  // kind, dimension and seed unset: Perlin, 3D, seed 0
  SetPoints(3, kPoints3, request.mutable_points());
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
  ASSERT_EQ(response.count(), 4u);
  EXPECT_EQ(response.dimension(), 3u);
  EXPECT_EQ(response.grid_counts_size(), 0);
  ASSERT_EQ(response.values_size(), 4);
  ASSERT_EQ(response.gradients_size(), 12);
  const Permutation perm(0);
  for (int i = 0; i < 4; ++i) {
    const glm::dvec3 x(kPoints3[3 * i], kPoints3[3 * i + 1], kPoints3[3 * i + 2]);
    glm::dvec3 g;
    EXPECT_EQ(response.values(i), Noise3(perm, x, &g)) << "point " << i;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(response.gradients(3 * i + k), g[k]);
  }
  // Perlin's reference implementation: noise(3.14, 42, 7).
  EXPECT_NEAR(response.values(0), 0.13691995878400012, 1e-15);
}

TEST(SampleNoise, PerlinGridIsAxisZeroFastestWithInclusiveBounds) {
  FieldsServer server;
  v1::SampleNoiseRequest request;
  request.set_kind(v1::NOISE_KIND_PERLIN);
  SetGrid({3, 4, 2}, {-1, 0.5, 2}, {1, 2, 3}, request.mutable_grid());
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
  ASSERT_EQ(response.count(), 24u);
  ASSERT_EQ(response.grid_counts_size(), 3);
  EXPECT_EQ(response.grid_counts(0), 3u);
  EXPECT_EQ(response.grid_counts(1), 4u);
  EXPECT_EQ(response.grid_counts(2), 2u);
  EXPECT_EQ(response.gradients_size(), 0);
  const Permutation perm(0);
  for (int c = 0; c < 2; ++c) {
    for (int b = 0; b < 4; ++b) {
      for (int a = 0; a < 3; ++a) {
        const glm::dvec3 x(-1 + a * (2.0 / 2), 0.5 + b * (1.5 / 3), 2 + c * (1.0 / 1));
        EXPECT_EQ(response.values(a + 3 * (b + 4 * c)), Noise3(perm, x)) << a << b << c;
      }
    }
  }
}

TEST(SampleNoise, NearestGradientMatchesTheCoreIn2D) {
  FieldsServer server;
  v1::SampleNoiseRequest request;
  request.set_kind(v1::NOISE_KIND_NEAREST_GRADIENT);
  request.set_dimension(2);
  request.set_seed(3);
  request.set_gradient(true);
  SetPoints(2, {0.3, 0.7, -2.5, 1.25, 4.0, 9.0}, request.mutable_points());
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  const grpc::Status status = server.stub().SampleNoise(&context, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const Permutation perm(3);
  const double points[3][2] = {{0.3, 0.7}, {-2.5, 1.25}, {4.0, 9.0}};
  for (int i = 0; i < 3; ++i) {
    std::array<double, 2> g;
    EXPECT_EQ(response.values(i),
              NearestGradientNoise<2>(perm, {points[i][0], points[i][1]}, &g))
        << i;
    EXPECT_EQ(response.gradients(2 * i), g[0]);
    EXPECT_EQ(response.gradients(2 * i + 1), g[1]);
  }
  EXPECT_EQ(response.values(2), 0);  // a lattice point
}

TEST(SampleNoise, GridCountOneSamplesMinOnly) {
  FieldsServer server;
  v1::SampleNoiseRequest request;
  SetGrid({1, 1, 1}, {0.3, 0.4, 0.55}, {9, 9, 9}, request.mutable_grid());
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
  ASSERT_EQ(response.values_size(), 1);
  EXPECT_EQ(response.values(0), Noise3(Permutation(0), glm::dvec3(0.3, 0.4, 0.55)));
}

TEST(SampleNoise, Perlin2And4MatchCoreWithGradients) {
  FieldsServer server;
  const Permutation perm(7);
  {
    v1::SampleNoiseRequest request;
    request.set_dimension(2);
    request.set_seed(7);
    request.set_gradient(true);
    SetPoints(2, {0.3, 0.7, -2.5, 1.25}, request.mutable_points());
    v1::SampleNoiseResponse response;
    grpc::ClientContext context;
    ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
    ASSERT_EQ(response.gradients_size(), 4);
    for (int i = 0; i < 2; ++i) {
      glm::dvec2 g;
      const double v = Noise2(
          perm, glm::dvec2(request.points().coords(2 * i), request.points().coords(2 * i + 1)), &g);
      // Values bit for bit; gradients are the SIMD kernel's, which
      // associates the product rule differently: equal to rounding.
      EXPECT_EQ(response.values(i), v);
      EXPECT_NEAR(response.gradients(2 * i), g.x, 1e-14);
      EXPECT_NEAR(response.gradients(2 * i + 1), g.y, 1e-14);
    }
  }
  {
    v1::SampleNoiseRequest request;
    request.set_dimension(4);
    request.set_seed(7);
    request.set_gradient(true);
    SetPoints(4, {0.3, 0.7, -2.5, 1.25}, request.mutable_points());
    v1::SampleNoiseResponse response;
    grpc::ClientContext context;
    ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
    glm::dvec4 g;
    EXPECT_EQ(response.values(0), Noise4(perm, glm::dvec4(0.3, 0.7, -2.5, 1.25), &g));
    ASSERT_EQ(response.gradients_size(), 4);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(response.gradients(k), g[k]);
  }
}

TEST(SampleNoise, FbmMatchesFbmNoiseIn2DAnd3D) {
  FieldsServer server;
  const FbmBands<double> bands(FbmCoreParams());
  const Permutation perm(11);
  for (int d : {2, 3}) {
    v1::SampleNoiseRequest request;
    request.set_kind(v1::NOISE_KIND_FBM);
    request.set_dimension(d);
    request.set_seed(11);
    request.set_gradient(true);
    SetFbm(request.mutable_fbm());
    std::vector<double> coords(kPoints3.begin(), kPoints3.begin() + 3 * d);  // 3 points
    for (double& c : coords) c *= 0.1;                                       // around the region
    SetPoints(d, coords, request.mutable_points());
    v1::SampleNoiseResponse response;
    grpc::ClientContext context;
    ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
    ASSERT_EQ(response.values_size(), 3);
    ASSERT_EQ(response.gradients_size(), 3 * d);
    for (int i = 0; i < 3; ++i) {
      const double* x = coords.data() + i * d;
      if (d == 2) {
        using J = Jet1<double, 2>;
        const J v = FbmNoise<2>(
            bands, perm, std::array<J, 2>{J::Variable(x[0], 0), J::Variable(x[1], 1)}, false, 0.0);
        EXPECT_EQ(response.values(i), v.v);  // values bit for bit, gradients to rounding
        for (int k = 0; k < 2; ++k) EXPECT_NEAR(response.gradients(2 * i + k), v.d[k], 1e-12);
      } else {
        using J = Jet1<double, 3>;
        const J v = FbmNoise<3>(
            bands, perm,
            std::array<J, 3>{J::Variable(x[0], 0), J::Variable(x[1], 1), J::Variable(x[2], 2)},
            false, 0.0);
        EXPECT_EQ(response.values(i), v.v);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(response.gradients(3 * i + k), v.d[k], 1e-12);
      }
    }
  }
}

// 4D fBm has no core counterpart: its analytic gradient must match central
// differences of its values (O(δ²) ≈ 1e-10 with δ = 1e-5).
TEST(SampleNoise, Fbm4GradientMatchesFiniteDifferences) {
  FieldsServer server;
  const double x0[4] = {0.15, -0.3, 0.05, 0.4};
  const double delta = 1e-5;
  std::vector<double> coords(x0, x0 + 4);
  for (int k = 0; k < 4; ++k) {
    for (double s : {1.0, -1.0}) {
      for (int j = 0; j < 4; ++j) coords.push_back(x0[j] + (j == k ? s * delta : 0));
    }
  }
  v1::SampleNoiseRequest request;
  request.set_kind(v1::NOISE_KIND_FBM);
  request.set_dimension(4);
  request.set_gradient(true);
  SetFbm(request.mutable_fbm());
  SetPoints(4, coords, request.mutable_points());
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleNoise(&context, request, &response).ok());
  ASSERT_EQ(response.values_size(), 9);
  double norm = 0;
  for (int k = 0; k < 4; ++k) norm += std::fabs(response.gradients(k));
  ASSERT_GT(norm, 0.1);
  for (int k = 0; k < 4; ++k) {
    const double fd = (response.values(1 + 2 * k) - response.values(2 + 2 * k)) / (2 * delta);
    EXPECT_NEAR(response.gradients(k), fd, 1e-7 * norm) << "axis " << k;
  }
}

// ---------------------------------------------------------------------------
// SampleVelocity.

TEST(SampleVelocity, CurlNoiseEqualsCurlNoise3WithRowMajorJacobian) {
  FieldsServer server;
  const CurlNoise3<double> core(CurlParams());
  v1::SampleVelocityRequest request;
  SetCurlTerm(request.mutable_field()->add_terms());
  SetPoints(3, kPoints3, request.mutable_points());
  {
    v1::SampleVelocityResponse response;
    grpc::ClientContext context;
    ASSERT_TRUE(server.stub().SampleVelocity(&context, request, &response).ok());
    ASSERT_EQ(response.velocities_size(), 12);
    EXPECT_EQ(response.jacobians_size(), 0);
    EXPECT_EQ(response.divergence_size(), 0);
    for (int i = 0; i < 4; ++i) {
      const glm::dvec3 v =
          core.Velocity(glm::dvec3(kPoints3[3 * i], kPoints3[3 * i + 1], kPoints3[3 * i + 2]), 0);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(response.velocities(3 * i + k), v[k]);
    }
  }
  request.set_jacobian(true);
  request.set_divergence(true);
  v1::SampleVelocityResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleVelocity(&context, request, &response).ok());
  EXPECT_EQ(response.dimension(), 3u);
  ASSERT_EQ(response.jacobians_size(), 36);
  ASSERT_EQ(response.divergence_size(), 4);
  for (int i = 0; i < 4; ++i) {
    glm::dmat3 jac;  // column-major: jac[j][r] = ∂v_r/∂x_j
    const glm::dvec3 v = core.VelocityJacobian(
        glm::dvec3(kPoints3[3 * i], kPoints3[3 * i + 1], kPoints3[3 * i + 2]), 0, &jac);
    double scale = 0;
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(response.velocities(3 * i + r), v[r], 1e-12 * (1 + std::fabs(v[r])));
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(response.jacobians(9 * i + 3 * r + c), jac[c][r])
            << "J[" << r << "][" << c << "]";
        scale = std::max(scale, std::fabs(jac[c][r]));
      }
    }
    // The curl-noise Jacobian is not symmetric, so a transposed layout fails above.
    EXPECT_NE(jac[0][1], jac[1][0]);
    ASSERT_GT(scale, 0);
    EXPECT_LT(std::fabs(response.divergence(i)), 1e-12 * scale);
  }
}

TEST(SampleVelocity, NoiseVectorFieldReportsItsNonZeroDivergence) {
  // FIELD_KIND_NOISE_VECTOR with the curl term's parameters: the velocity is
  // curl noise's potential, bit for bit, and the divergence is the
  // Jacobian's trace, of order |∇ψ| (curl noise's is rounding, above).
  FieldsServer server;
  const NoiseVectorField<double, 3> core(CurlParams());
  v1::SampleVelocityRequest request;
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  SetCurlTerm(term);
  term->set_kind(v1::FIELD_KIND_NOISE_VECTOR);
  SetPoints(3, kPoints3, request.mutable_points());
  request.set_jacobian(true);
  request.set_divergence(true);
  v1::SampleVelocityResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleVelocity(&context, request, &response).ok());
  ASSERT_EQ(response.velocities_size(), 12);
  ASSERT_EQ(response.jacobians_size(), 36);
  ASSERT_EQ(response.divergence_size(), 4);
  double sum_div2 = 0;
  for (int i = 0; i < 4; ++i) {
    glm::dmat3 jac;
    const glm::dvec3 x(kPoints3[3 * i], kPoints3[3 * i + 1], kPoints3[3 * i + 2]);
    const glm::dvec3 v = core.VelocityJacobian(x, 0, &jac);
    for (int r = 0; r < 3; ++r) {
      EXPECT_EQ(response.velocities(3 * i + r), v[r]);
      for (int c = 0; c < 3; ++c) EXPECT_EQ(response.jacobians(9 * i + 3 * r + c), jac[c][r]);
    }
    const double trace = jac[0][0] + jac[1][1] + jac[2][2];
    EXPECT_NEAR(response.divergence(i), trace, 1e-15 * (1 + std::fabs(trace)));
    sum_div2 += response.divergence(i) * response.divergence(i);
  }
  // 4 points: RMS 0.05 is far above rounding (1e-15) and below the ~0.5
  // expected of f |∇n| with f = 0.7.
  EXPECT_GT(std::sqrt(sum_div2 / 4), 0.05);
  // Its parameters are validated as curl noise's, under the same names.
  term->mutable_curl()->mutable_fbm()->set_octaves(13);
  v1::SampleVelocityResponse bad;
  grpc::ClientContext bad_context;
  const grpc::Status status = server.stub().SampleVelocity(&bad_context, request, &bad);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("terms[0].curl.fbm.octaves = 13"), std::string::npos)
      << status.error_message();
}

TEST(SampleVelocity, RotationFieldIsExactOnAGridAxisZeroFastest) {
  FieldsServer server;
  v1::SampleVelocityRequest request;
  request.mutable_field()->set_dimension(2);
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_ROTATION);
  term->set_rate(2);
  term->mutable_center()->set_x(1);
  request.set_jacobian(true);
  request.set_divergence(true);
  SetGrid({3, 2}, {0, -1}, {2, 1}, request.mutable_grid());
  v1::SampleVelocityResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleVelocity(&context, request, &response).ok());
  ASSERT_EQ(response.count(), 6u);
  EXPECT_EQ(response.dimension(), 2u);
  ASSERT_EQ(response.velocities_size(), 12);
  ASSERT_EQ(response.jacobians_size(), 24);
  for (int b = 0; b < 2; ++b) {
    for (int a = 0; a < 3; ++a) {
      const int i = a + 3 * b;
      const double x = a * 1.0, y = -1 + b * 2.0;
      // v = rate ẑ × (x − c) = rate (−(y − c_y), x − c_x).
      EXPECT_NEAR(response.velocities(2 * i), -2 * y, 1e-15) << i;
      EXPECT_NEAR(response.velocities(2 * i + 1), 2 * (x - 1), 1e-15) << i;
      // Row-major: J[0][1] = ∂v_x/∂y = −rate, J[1][0] = ∂v_y/∂x = +rate.
      EXPECT_NEAR(response.jacobians(4 * i + 0), 0, 1e-15);
      EXPECT_NEAR(response.jacobians(4 * i + 1), -2, 1e-15);
      EXPECT_NEAR(response.jacobians(4 * i + 2), 2, 1e-15);
      EXPECT_NEAR(response.jacobians(4 * i + 3), 0, 1e-15);
      EXPECT_NEAR(response.divergence(i), 0, 1e-15);
    }
  }
}

TEST(SampleVelocity, Rotation3DAboutXAxisIsExact) {
  FieldsServer server;
  v1::SampleVelocityRequest request;
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_ROTATION);
  term->set_rate(0.5);
  term->mutable_axis()->set_x(1);
  SetPoints(3, {0.3, 1, 2}, request.mutable_points());
  v1::SampleVelocityResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().SampleVelocity(&context, request, &response).ok());
  ASSERT_EQ(response.velocities_size(), 3);
  // 0.5 x̂ × (0.3, 1, 2) = 0.5 (0, −2, 1).
  EXPECT_NEAR(response.velocities(0), 0, 1e-15);
  EXPECT_NEAR(response.velocities(1), -1, 1e-15);
  EXPECT_NEAR(response.velocities(2), 0.5, 1e-15);
}

// ---------------------------------------------------------------------------
// RenderLic.

std::vector<float> DecodeSpeed(const std::string& bytes) {
  std::vector<float> speed(bytes.size() / 4);
  for (size_t i = 0; i < speed.size(); ++i) {
    uint32_t bits = 0;
    for (int b = 0; b < 4; ++b) bits |= uint32_t{static_cast<uint8_t>(bytes[4 * i + b])} << (8 * b);
    std::memcpy(&speed[i], &bits, 4);
  }
  return speed;
}

double Variance(const std::string& gray) {
  double mean = 0, sq = 0;
  for (char c : gray) mean += static_cast<uint8_t>(c);
  mean /= gray.size();
  for (char c : gray) sq += (static_cast<uint8_t>(c) - mean) * (static_cast<uint8_t>(c) - mean);
  return sq / gray.size();
}

TEST(RenderLic, CurlNoise2DHasTheRightSizeIsNotBlankAndIsDeterministic) {
  FieldsServer server;
  v1::RenderLicRequest request;
  request.mutable_field()->set_dimension(2);
  request.mutable_field()->add_terms()->set_kind(v1::FIELD_KIND_CURL_NOISE);
  request.set_width(64);
  request.set_height(48);
  request.set_length(8);
  request.set_seed(3);
  request.set_contrast(true);
  v1::RenderLicResponse first, second;
  grpc::ClientContext c1, c2;
  ASSERT_TRUE(server.stub().RenderLic(&c1, request, &first).ok());
  ASSERT_TRUE(server.stub().RenderLic(&c2, request, &second).ok());
  EXPECT_EQ(first.width(), 64u);
  EXPECT_EQ(first.height(), 48u);
  ASSERT_EQ(first.gray().size(), 64u * 48u);
  ASSERT_EQ(first.speed().size(), 4u * 64u * 48u);
  // contrast: std 0.15 · 255 ≈ 38 gray levels.
  EXPECT_GT(Variance(first.gray()), 400);
  EXPECT_EQ(first.gray(), second.gray());
  EXPECT_EQ(first.speed(), second.speed());
  const std::vector<float> speed = DecodeSpeed(first.speed());
  float max_speed = 0;
  for (float s : speed) max_speed = std::max(max_speed, s);
  EXPECT_GT(max_speed, 0);
  EXPECT_EQ(first.max_speed(), max_speed);
}

TEST(RenderLic, NoiseVectorField2DRendersAPicture) {
  FieldsServer server;
  v1::RenderLicRequest request;
  request.mutable_field()->set_dimension(2);
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_NOISE_VECTOR);
  term->mutable_curl()->mutable_fbm()->set_frequency(0.5);
  request.set_width(32);
  request.set_height(24);
  request.set_length(8);
  request.set_seed(3);
  request.set_contrast(true);
  v1::RenderLicResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().RenderLic(&context, request, &response).ok());
  ASSERT_EQ(response.gray().size(), 32u * 24u);
  EXPECT_GT(Variance(response.gray()), 400);  // contrast stretched: not blank
  EXPECT_GT(response.max_speed(), 0);
}

TEST(RenderLic, RowZeroIsTheTopOfTheBounds) {
  FieldsServer server;
  v1::RenderLicRequest request;
  request.mutable_field()->set_dimension(2);
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_ROTATION);
  term->mutable_center()->set_y(2);  // the top edge of the default bounds [-2, 2]²
  request.set_width(8);
  request.set_height(8);
  v1::RenderLicResponse response;
  grpc::ClientContext context;
  ASSERT_TRUE(server.stub().RenderLic(&context, request, &response).ok());
  const std::vector<float> speed = DecodeSpeed(response.speed());
  ASSERT_EQ(speed.size(), 64u);
  // Column 4 (x = 0.25): |v| = distance to (0, 2); row j has y = 2 − (j + ½)/2.
  for (int j : {0, 7}) {
    const double y = 2 - (j + 0.5) * 0.5;
    EXPECT_NEAR(speed[j * 8 + 4], std::hypot(0.25, y - 2), 1e-6) << "row " << j;
  }
  EXPECT_LT(speed[4], speed[7 * 8 + 4]);
}

TEST(RenderLic, SliceOfA3DFieldByDefaultIsTheZPlane) {
  FieldsServer server;
  v1::RenderLicRequest request;  // default field: 3D curl noise
  request.set_width(16);
  request.set_height(16);
  v1::RenderLicResponse plane, explicit_plane;
  grpc::ClientContext c1, c2;
  ASSERT_TRUE(server.stub().RenderLic(&c1, request, &plane).ok());
  request.mutable_slice_u()->set_x(2);  // normalised by the server
  request.mutable_slice_v()->set_y(1);
  ASSERT_TRUE(server.stub().RenderLic(&c2, request, &explicit_plane).ok());
  EXPECT_EQ(plane.gray().size(), 256u);
  EXPECT_GT(Variance(plane.gray()), 1);
  EXPECT_EQ(plane.gray(), explicit_plane.gray());
}

// The service splits a LIC's rows over threads; the picture is the core's
// single-threaded one (eddy::RenderLic, RenderLicSlice) bit for bit.
TEST(RenderLic, RowsOnThreadsGiveTheCoresPictureBitForBit) {
  FieldsServer server;
  for (int dimension : {2, 3}) {
    SCOPED_TRACE(dimension);
    v1::RenderLicRequest request;
    request.mutable_field()->set_dimension(dimension);
    SetCurlTerm(request.mutable_field()->add_terms());
    request.set_width(72);
    request.set_height(53);
    request.set_contrast(true);
    if (dimension == 3) request.mutable_slice_v()->set_z(1);  // the xz plane
    v1::RenderLicResponse response;
    grpc::ClientContext context;
    ASSERT_TRUE(server.stub().RenderLic(&context, request, &response).ok());

    const absl::StatusOr<LicQuery> query = LicQueryFromProto(request, ServerLimits());
    ASSERT_TRUE(query.ok()) << query.status();
    const absl::StatusOr<LicImage> core =
        dimension == 2
            ? eddy::RenderLic(*MakeField<double, 2>(query->field), query->params)
            : RenderLicSlice(*MakeField<double, 3>(query->field), query->slice, query->params);
    ASSERT_TRUE(core.ok()) << core.status();
    v1::RenderLicResponse expected;
    LicToProto(*core, &expected);
    EXPECT_EQ(response.gray(), expected.gray());
    EXPECT_EQ(response.speed(), expected.speed());
    EXPECT_EQ(response.max_speed(), expected.max_speed());
    EXPECT_GT(Variance(response.gray()), 400);
  }
}

// ---------------------------------------------------------------------------
// Validation at the edge.

grpc::Status Noise(FieldsServer& server, const v1::SampleNoiseRequest& request) {
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  return server.stub().SampleNoise(&context, request, &response);
}
grpc::Status Velocity(FieldsServer& server, const v1::SampleVelocityRequest& request) {
  v1::SampleVelocityResponse response;
  grpc::ClientContext context;
  return server.stub().SampleVelocity(&context, request, &response);
}
grpc::Status Lic(FieldsServer& server, const v1::RenderLicRequest& request) {
  v1::RenderLicResponse response;
  grpc::ClientContext context;
  return server.stub().RenderLic(&context, request, &response);
}

constexpr auto kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
constexpr auto kExhausted = grpc::StatusCode::RESOURCE_EXHAUSTED;

TEST(FieldsValidation, NonFiniteCoordinatesBoundsAndTimes) {
  FieldsServer server;
  {
    v1::SampleNoiseRequest request;
    SetPoints(3, {0, 0, 0, 1, NAN, 2}, request.mutable_points());
    ExpectError(Noise(server, request), kInvalid, "points.coords[4]");
  }
  {
    v1::SampleNoiseRequest request;
    SetGrid({2, 2, 2}, {0, -INFINITY, 0}, {1, 1, 1}, request.mutable_grid());
    ExpectError(Noise(server, request), kInvalid, "grid.min[1]");
  }
  {
    v1::SampleVelocityRequest request;
    SetGrid({2, 2, 2}, {0, 0, 0}, {1, 1, NAN}, request.mutable_grid());
    ExpectError(Velocity(server, request), kInvalid, "grid.max[2]");
  }
  {
    v1::SampleVelocityRequest request;
    request.set_time(INFINITY);
    SetPoints(3, {0, 0, 0}, request.mutable_points());
    ExpectError(Velocity(server, request), kInvalid, "time");
  }
  {
    v1::RenderLicRequest request;
    request.mutable_bounds()->mutable_min()->set_x(NAN);
    request.mutable_bounds()->mutable_max()->set_x(1);
    ExpectError(Lic(server, request), kInvalid, "bounds.min.x");
  }
  {
    v1::RenderLicRequest request;
    request.set_time(NAN);
    ExpectError(Lic(server, request), kInvalid, "time");
  }
}

TEST(FieldsValidation, MalformedPointListsAndGrids) {
  FieldsServer server;
  v1::SampleNoiseRequest request;
  request.mutable_points()->set_dimension(3);
  ExpectError(Noise(server, request), kInvalid, "points.coords");  // empty
  SetPoints(3, {1, 2, 3, 4}, request.mutable_points());
  ExpectError(Noise(server, request), kInvalid, "points.coords");  // not a multiple of 3
  request.mutable_points()->set_dimension(2);
  ExpectError(Noise(server, request), kInvalid, "points.dimension");  // sampled dimension is 3
  request.clear_points();
  ExpectError(Noise(server, request), kInvalid, "points or grid");

  SetGrid({2, 2}, {0, 0}, {1, 1}, request.mutable_grid());
  ExpectError(Noise(server, request), kInvalid, "grid.counts");  // 2 axes for 3D
  request.clear_grid();
  SetGrid({2, 0, 2}, {0, 0, 0}, {1, 1, 1}, request.mutable_grid());
  ExpectError(Noise(server, request), kInvalid, "grid.counts[1]");
  request.clear_grid();
  SetGrid({2, 2, 2}, {0, 0}, {1, 1, 1}, request.mutable_grid());
  ExpectError(Noise(server, request), kInvalid, "grid.min");
  request.clear_grid();
  SetGrid({4294967295u, 4294967295u, 4294967295u}, {0, 0, 0}, {1, 1, 1}, request.mutable_grid());
  // (2^32 - 1)^3 is past 2^64: said as such, and as over --max_samples.
  ExpectError(Noise(server, request), grpc::StatusCode::RESOURCE_EXHAUSTED,
              "product of grid.counts) = more than 2^64");
  request.clear_grid();
  // (2^32 - 1)^2 fits 64 bits unsigned but not int64: the exact count.
  SetGrid({4294967295u, 4294967295u, 1}, {0, 0, 0}, {1, 1, 1}, request.mutable_grid());
  ExpectError(Noise(server, request), grpc::StatusCode::RESOURCE_EXHAUSTED,
              "= 18446744065119617025 exceeds the limit 4194304 (eddyd --max_samples)");

  v1::SampleVelocityRequest velocity;
  velocity.mutable_field()->set_dimension(2);
  SetPoints(3, {0, 0, 0}, velocity.mutable_points());
  ExpectError(Velocity(server, velocity), kInvalid, "points.dimension");
}

TEST(FieldsValidation, UnknownEnumsAndOutOfRangeValues) {
  FieldsServer server;
  v1::SampleNoiseRequest noise;
  SetPoints(3, {0, 0, 0}, noise.mutable_points());
  noise.set_kind(static_cast<v1::NoiseKind>(7));
  ExpectError(Noise(server, noise), kInvalid, "kind");
  noise.set_kind(v1::NOISE_KIND_FBM);
  noise.mutable_fbm()->set_octaves(40);
  ExpectError(Noise(server, noise), kInvalid, "fbm.octaves");
  noise.clear_fbm();
  noise.set_dimension(5);
  ExpectError(Noise(server, noise), kInvalid, "dimension");

  v1::SampleVelocityRequest velocity;
  SetPoints(3, {0, 0, 0}, velocity.mutable_points());
  velocity.mutable_field()->add_terms()->set_kind(static_cast<v1::FieldKind>(99));
  ExpectError(Velocity(server, velocity), kInvalid, "field.terms[0].kind");

  v1::RenderLicRequest lic;
  lic.set_kernel(static_cast<v1::LicKernel>(9));
  ExpectError(Lic(server, lic), kInvalid, "kernel");
  lic.clear_kernel();
  lic.set_width(5000);
  ExpectError(Lic(server, lic), kInvalid, "width");
  lic.clear_width();
  lic.set_length(4);
  lic.set_step(5);
  ExpectError(Lic(server, lic), kInvalid, "step");
  lic.clear_step();
  lic.mutable_slice_u()->set_x(1);
  lic.mutable_slice_v()->set_x(-3);
  ExpectError(Lic(server, lic), kInvalid, "slice_v");
}

TEST(FieldsLimits, OverMaxSamplesIsResourceExhausted) {
  ServerLimits limits;
  limits.max_samples = 1000;
  limits.max_message_bytes = 32768;
  FieldsServer server(limits);
  v1::SampleNoiseRequest grid;
  SetGrid({40, 40, 1}, {0, 0, 0}, {1, 1, 1}, grid.mutable_grid());
  ExpectError(Noise(server, grid), kExhausted, "max_samples");

  v1::SampleNoiseRequest points;
  points.set_dimension(2);
  SetPoints(2, std::vector<double>(2 * 1001, 0.5), points.mutable_points());
  ExpectError(Noise(server, points), kExhausted, "max_samples");

  v1::RenderLicRequest lic;
  lic.set_width(40);
  lic.set_height(40);
  ExpectError(Lic(server, lic), kExhausted, "max_samples");

  // At the limit is fine.
  v1::SampleNoiseRequest ok;
  SetGrid({10, 10, 10}, {0, 0, 0}, {1, 1, 1}, ok.mutable_grid());
  EXPECT_TRUE(Noise(server, ok).ok());
}

TEST(FieldsLimits, OverMaxMessageBytesIsResourceExhausted) {
  ServerLimits limits;
  limits.max_samples = 1000;
  limits.max_message_bytes = 32768;
  FieldsServer server(limits);
  // 1000 samples · (3 + 9 + 1) doubles · 8 bytes = 104000 > 32768.
  v1::SampleVelocityRequest velocity;
  velocity.set_jacobian(true);
  velocity.set_divergence(true);
  SetGrid({10, 10, 10}, {0, 0, 0}, {1, 1, 1}, velocity.mutable_grid());
  ExpectError(Velocity(server, velocity), kExhausted, "max_message_bytes");
  // 4D noise with gradients: 1000 · 5 · 8 = 40000 > 32768.
  v1::SampleNoiseRequest noise;
  noise.set_dimension(4);
  noise.set_gradient(true);
  SetGrid({10, 10, 10, 1}, {0, 0, 0, 0}, {1, 1, 1, 1}, noise.mutable_grid());
  ExpectError(Noise(server, noise), kExhausted, "max_message_bytes");

  ServerLimits lic_limits;
  lic_limits.max_message_bytes = 4096;
  FieldsServer lic_server(lic_limits);
  v1::RenderLicRequest lic;  // 32 · 32 · 5 bytes = 5120 > 4096
  lic.set_width(32);
  lic.set_height(32);
  ExpectError(Lic(lic_server, lic), kExhausted, "max_message_bytes");
}

// ---------------------------------------------------------------------------
// Deadlines and cancellation: the call ends on time and the handler stops
// (shutting the server down waits for running handlers). Each request is
// ten or more CPU-seconds of work, several times kPromptSeconds, while the
// handler polls for cancellation every row or 1024 samples.

constexpr double kPromptSeconds = 3;

// 1024² pixels of 3D curl noise with streaks of 100 px each way: 210 M
// steps, about 15 CPU-seconds (within max_lic_steps = 2^28).
v1::RenderLicRequest HugeLicRequest() {
  v1::RenderLicRequest request;
  request.set_width(1024);
  request.set_height(1024);
  request.set_length(100);
  return request;
}

TEST(FieldsDeadline, HugeLicStopsAtTheDeadline) {
  ServerLimits limits;
  limits.max_lic_steps = 1 << 28;
  FieldsServer server(limits);
  v1::RenderLicRequest request = HugeLicRequest();
  v1::RenderLicResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(20));
  const auto start = Clock::now();
  const grpc::Status status = server.stub().RenderLic(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_LT(Seconds(start), kPromptSeconds);
  EXPECT_LT(server.Shutdown(), kPromptSeconds);
}

TEST(FieldsDeadline, CancelledLicStopsEveryThread) {
  ServerLimits limits;
  limits.max_lic_steps = 1 << 28;
  FieldsServer server(limits);
  v1::RenderLicResponse response;
  grpc::ClientContext context;
  std::thread canceller = CancelOnceTheHandlerWorks(&context);
  const grpc::Status status = server.stub().RenderLic(&context, HugeLicRequest(), &response);
  canceller.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_LT(server.Shutdown(), kPromptSeconds);
}

TEST(FieldsDeadline, HugeNoiseGridStopsAtTheDeadline) {
  FieldsServer server;
  v1::SampleNoiseRequest request;  // 4M samples of 12-octave 4D fBm: seconds of work
  request.set_kind(v1::NOISE_KIND_FBM);
  request.set_dimension(4);
  request.mutable_fbm()->set_octaves(12);
  SetGrid({2048, 2048, 1, 1}, {0, 0, 0, 0}, {100, 100, 0, 0}, request.mutable_grid());
  v1::SampleNoiseResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(20));
  const auto start = Clock::now();
  const grpc::Status status = server.stub().SampleNoise(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  EXPECT_LT(Seconds(start), kPromptSeconds);
  EXPECT_LT(server.Shutdown(), kPromptSeconds);
}

TEST(FieldsDeadline, CancelledVelocityGridStops) {
  FieldsServer server;
  v1::SampleVelocityRequest request;  // 512K Jacobians of 12-octave 3D curl noise
  v1::FieldTerm* term = request.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  term->mutable_curl()->mutable_fbm()->set_octaves(12);
  request.set_jacobian(true);
  SetGrid({1024, 512, 1}, {0, 0, 0}, {10, 10, 0}, request.mutable_grid());
  v1::SampleVelocityResponse response;
  grpc::ClientContext context;
  std::thread canceller = CancelOnceTheHandlerWorks(&context);
  const grpc::Status status = server.stub().SampleVelocity(&context, request, &response);
  canceller.join();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_LT(server.Shutdown(), kPromptSeconds);
}

}  // namespace
}  // namespace eddy::service
