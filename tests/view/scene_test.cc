// The viewer's pure parts: flags, snapshot decoding, trails, the camera,
// scene geometry (points, trails, obstacle outlines) and the overlay text.

#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "client/view/camera.h"
#include "client/view/frame.h"
#include "client/view/options.h"
#include "client/view/scene_geometry.h"
#include "client/view/trails.h"
#include "glm/glm.hpp"
#include "gtest/gtest.h"

namespace eddy::view {
namespace {

v1::Snapshot MakeSnapshot(v1::Encoding encoding, const std::vector<float>& xyz,
                          const std::vector<float>& speed, double max_speed) {
  v1::Snapshot s;
  s.set_session_id("s-1");
  s.set_sequence(7);
  s.set_step(70);
  s.set_dimension(3);
  s.set_encoding(encoding);
  s.set_particle_count(static_cast<uint32_t>(xyz.size() / 3));
  s.set_total_particles(xyz.size() / 3 * 2);
  s.set_stride(2);
  s.mutable_bounds()->mutable_min()->set_x(-2);
  s.mutable_bounds()->mutable_min()->set_y(-2);
  s.mutable_bounds()->mutable_min()->set_z(-2);
  s.mutable_bounds()->mutable_max()->set_x(2);
  s.mutable_bounds()->mutable_max()->set_y(2);
  s.mutable_bounds()->mutable_max()->set_z(2);
  s.set_max_speed(max_speed);
  s.set_density_cv(0.75);
  auto put = [&](float v, double lo, double hi, std::string* out) {
    if (encoding == v1::ENCODING_QUANTIZED16) {
      const uint16_t q = static_cast<uint16_t>((v - lo) / (hi - lo) * 65535.0 + 0.5);
      out->append(reinterpret_cast<const char*>(&q), 2);
    } else {
      out->append(reinterpret_cast<const char*>(&v), 4);
    }
  };
  for (float v : xyz) put(v, -2, 2, s.mutable_positions());
  for (float v : speed) put(v, 0, max_speed, s.mutable_speed());
  return s;
}

TEST(ViewOptions, DefaultsAndFlags) {
  ViewOptions o;
  ASSERT_TRUE(ParseViewOptions({"--server", "h:1", "--width=640", "--height", "480", "--no-trails",
                                "--rate", "30", "s-abc"},
                               &o)
                  .ok());
  EXPECT_EQ(o.server, "h:1");
  EXPECT_EQ(o.session, "s-abc");
  EXPECT_EQ(o.width, 640);
  EXPECT_EQ(o.height, 480);
  EXPECT_FALSE(o.trails);
  EXPECT_EQ(o.rate, 30);
  EXPECT_EQ(o.encoding, "quantized16");
  EXPECT_EQ(ParticleBudget(o), 640 * 480 / 20);
  o.width = 8000;
  o.height = 8000;
  EXPECT_EQ(ParticleBudget(o), 200000);
}

TEST(ViewOptions, SecurityFlagsAreKeptForLoadChannelSecurity) {
  ViewOptions o;
  ASSERT_TRUE(ParseViewOptions({"--tls-ca", "ca.pem", "--tls-cert=c.pem", "--tls-key", "c.key",
                                "--tls-server-name", "eddyd.example", "--token-file", "t", "s-1"},
                               &o)
                  .ok());
  EXPECT_EQ(o.security_flags.tls_ca, "ca.pem");
  EXPECT_EQ(o.security_flags.tls_cert, "c.pem");
  EXPECT_EQ(o.security_flags.tls_key, "c.key");
  EXPECT_EQ(o.security_flags.tls_server_name, "eddyd.example");
  EXPECT_EQ(o.security_flags.token_file, "t");
  EXPECT_FALSE(o.security.tls) << "parsing reads no file";
  EXPECT_FALSE(ParseViewOptions({"--tls-ca=", "s-1"}, &o).ok());
  EXPECT_NE(ViewHelp().find("--token-file FILE"), std::string::npos);
  EXPECT_NE(ViewHelp().find("$EDDY_TOKEN"), std::string::npos);
}

TEST(ViewOptions, RejectsBadInputNamingTheFlag) {
  ViewOptions o;
  absl::Status s = ParseViewOptions({"--width", "5", "s-1"}, &o);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(absl::StrContains(s.message(), "--width=5")) << s;
  EXPECT_FALSE(ParseViewOptions({"--encoding", "jpeg", "s-1"}, &o).ok());
  EXPECT_FALSE(ParseViewOptions({"--bogus", "s-1"}, &o).ok());
  EXPECT_FALSE(ParseViewOptions({}, &o).ok());                      // no session
  EXPECT_FALSE(ParseViewOptions({"--offscreen", "s-1"}, &o).ok());  // no --frames
  EXPECT_TRUE(ParseViewOptions({"--help"}, &o).ok());
  EXPECT_TRUE(o.help);
  EXPECT_TRUE(absl::StrContains(ViewHelp(), "space"));
  EXPECT_TRUE(absl::StrContains(ViewHelp(), "--offscreen"));
}

TEST(DecodeSnapshot, Float32RoundTrips) {
  const std::vector<float> xyz = {0.5f, -1.25f, 1.75f, -2, 2, 0};
  auto f = DecodeSnapshot(MakeSnapshot(v1::ENCODING_FLOAT32, xyz, {0.5f, 2.0f}, 2.0));
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->count(), 2u);
  EXPECT_EQ(f->positions, xyz);
  EXPECT_EQ(f->speed, (std::vector<float>{0.5f, 2.0f}));
  EXPECT_EQ(f->max_speed, 2.0);
  EXPECT_EQ(f->stride, 2u);
  EXPECT_EQ(f->total_particles, 4u);
  EXPECT_EQ(f->step, 70);
  EXPECT_EQ(f->density_cv, 0.75);
}

TEST(DecodeSnapshot, Quantized16ScalesToTheBounds) {
  const std::vector<float> xyz = {0.5f, -1.25f, 1.75f, -2, 2, 0};
  auto f = DecodeSnapshot(MakeSnapshot(v1::ENCODING_QUANTIZED16, xyz, {0.5f, 2.0f}, 2.0));
  ASSERT_TRUE(f.ok()) << f.status();
  // One quantisation step is 4 / 65535 world units (2 / 65535 for speed).
  for (size_t i = 0; i < xyz.size(); ++i) EXPECT_NEAR(f->positions[i], xyz[i], 4.0 / 65535);
  EXPECT_NEAR(f->speed[0], 0.5, 2.0 / 65535);
  EXPECT_NEAR(f->speed[1], 2.0, 2.0 / 65535);
}

TEST(DecodeSnapshot, TruncatedBytesAreDataLoss) {
  v1::Snapshot s = MakeSnapshot(v1::ENCODING_FLOAT32, {1, 2, 3}, {}, 0);
  s.mutable_positions()->resize(8);
  EXPECT_EQ(DecodeSnapshot(s).status().code(), absl::StatusCode::kDataLoss);
}

Frame LineFrame(size_t n, float x, uint64_t stride = 1) {
  Frame f;
  f.stride = stride;
  for (size_t i = 0; i < n; ++i) {
    f.positions.push_back(x);
    f.positions.push_back(static_cast<float>(i) * 0.1f);
    f.positions.push_back(0);
    f.speed.push_back(1);
  }
  return f;
}

TEST(TrailHistory, KeepsTheLastKPositionsNewestFirst) {
  TrailHistory h(3);
  for (int k = 0; k < 5; ++k) h.Push(LineFrame(2, 0.1f * k));
  EXPECT_EQ(h.filled(), 3);
  EXPECT_FLOAT_EQ(h.Position(1, 0)[0], 0.4f);
  EXPECT_FLOAT_EQ(h.Position(1, 1)[0], 0.3f);
  EXPECT_FLOAT_EQ(h.Position(1, 2)[0], 0.2f);
  EXPECT_FLOAT_EQ(h.Position(1, 0)[1], 0.1f);
}

TEST(TrailHistory, RestartsWhenTheParticlesChange) {
  TrailHistory h(4);
  h.Push(LineFrame(2, 0));
  h.Push(LineFrame(2, 0.1f));
  h.Push(LineFrame(2, 0.2f, /*stride=*/2));  // other particles
  EXPECT_EQ(h.filled(), 1);
  h.Push(LineFrame(3, 0.3f, 2));
  EXPECT_EQ(h.filled(), 1);
  EXPECT_EQ(h.particles(), 3u);
}

TEST(TrailVertices, FadeAndSkipPeriodicWraps) {
  TrailHistory h(4);
  Frame f = LineFrame(1, 1.9f);
  h.Push(f);
  f.positions[0] = 1.95f;
  h.Push(f);
  f.positions[0] = -1.95f;  // wrapped through the periodic box [-2, 2]
  h.Push(f);
  const std::vector<SceneVertex> v = TrailVertices(h, f, 1.0);
  // Only the newest segment is continuous ... and it is the wrap, so nothing.
  EXPECT_TRUE(v.empty());
  f.positions[0] = -1.9f;
  h.Push(f);
  const std::vector<SceneVertex> w = TrailVertices(h, f, 1.0);
  ASSERT_EQ(w.size(), 2u);  // one segment: -1.95 -> -1.9
  EXPECT_FLOAT_EQ(w[0].x, -1.9f);
  EXPECT_FLOAT_EQ(w[1].x, -1.95f);
  EXPECT_GT(w[0].a, w[1].a);  // older end fainter
}

TEST(SpeedColor, SlowIsDarkFastIsBright) {
  const render::Rgb slow = SpeedColor(0, 1), fast = SpeedColor(1, 1);
  EXPECT_LT(slow.r + slow.g + slow.b, fast.r + fast.g + fast.b);
  EXPECT_EQ(SpeedColor(5, 1), fast);  // clamped
  Frame f = LineFrame(100, 0);
  for (int i = 0; i < 100; ++i) f.speed[i] = static_cast<float>(i);
  EXPECT_NEAR(SpeedPercentile(f), 98, 1);
}

TEST(OutlineVertices, BoundsAndObstacles) {
  Frame f = LineFrame(1, 0);
  const size_t box_only = OutlineVertices(nullptr, f).size();
  EXPECT_EQ(box_only, 24u);  // 12 edges

  v1::SessionConfig c;
  v1::FieldTerm* term = c.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  v1::Shape* box = term->mutable_curl()->mutable_obstacles()->add_shapes();
  box->set_kind(v1::SHAPE_KIND_BOX);
  box->mutable_half_extents()->set_x(0.5);
  box->mutable_half_extents()->set_y(0.5);
  box->mutable_half_extents()->set_z(0.5);
  EXPECT_EQ(OutlineVertices(&c, f).size(), box_only + 24);

  v1::Shape* plane = term->mutable_curl()->mutable_obstacles()->add_shapes();
  plane->set_kind(v1::SHAPE_KIND_PLANE);
  plane->mutable_normal()->set_z(2);  // z = -1 after normalising
  plane->set_offset(-1);
  const std::vector<SceneVertex> v = OutlineVertices(&c, f);
  ASSERT_EQ(v.size(), box_only + 24 + 8);  // the plane's square in the box
  for (size_t i = box_only + 24; i < v.size(); ++i) EXPECT_FLOAT_EQ(v[i].z, -1);

  v1::Shape* sphere = term->mutable_curl()->mutable_obstacles()->add_shapes();
  sphere->set_kind(v1::SHAPE_KIND_SPHERE);
  sphere->set_radius(0.75);
  const std::vector<SceneVertex> s = OutlineVertices(&c, f);
  for (size_t i = v.size(); i < s.size(); ++i) {
    EXPECT_NEAR(glm::length(glm::vec3(s[i].x, s[i].y, s[i].z)), 0.75, 1e-5);
  }
}

TEST(OutlineVertices, FlatIn2D) {
  Frame f = LineFrame(1, 0);
  f.dimension = 2;
  v1::SessionConfig c;
  v1::FieldTerm* term = c.mutable_field()->add_terms();
  term->set_kind(v1::FIELD_KIND_CURL_NOISE);
  v1::Shape* plane = term->mutable_curl()->mutable_obstacles()->add_shapes();
  plane->set_kind(v1::SHAPE_KIND_PLANE);
  plane->mutable_normal()->set_y(1);
  plane->set_offset(0.5);
  const std::vector<SceneVertex> v = OutlineVertices(&c, f);
  ASSERT_EQ(v.size(), 8u + 2u);  // the rectangle, then one segment y = 0.5
  EXPECT_FLOAT_EQ(v[8].y, 0.5f);
  EXPECT_FLOAT_EQ(std::abs(v[8].x - v[9].x), 4.0f);
  for (const SceneVertex& p : v) EXPECT_EQ(p.z, 0);
}

TEST(Camera, FitKeepsTheBoundsOnScreen) {
  for (int dimension : {2, 3}) {
    Camera c;
    c.Fit(glm::vec3(-2, -1, -3), glm::vec3(2, 3, 1), dimension);
    for (double aspect : {0.5, 16.0 / 9}) {
      const glm::mat4 m = c.ViewProjection(aspect);
      for (int i = 0; i < 8; ++i) {
        const glm::vec4 p(i & 1 ? 2 : -2, i & 2 ? 3 : -1, dimension == 2 ? 0 : (i & 4 ? 1 : -3), 1);
        const glm::vec4 q = m * p;
        EXPECT_LE(std::abs(q.x / q.w), 1.0f) << dimension << " " << aspect << " " << i;
        EXPECT_LE(std::abs(q.y / q.w), 1.0f) << dimension << " " << aspect << " " << i;
      }
    }
  }
}

TEST(Camera, ZoomAndPanMoveTheCentre) {
  Camera c;
  c.Fit(glm::vec3(-1, -1, 0), glm::vec3(1, 1, 0), 2);
  const glm::vec4 corner(1, 1, 0, 1);
  const float before = (c.ViewProjection(1) * corner).x;
  c.Zoom(2);
  EXPECT_GT((c.ViewProjection(1) * corner).x, before);  // zoomed in: the corner moves out
  c.Pan(100, 0, 800, 800);                              // drag right: the scene follows the cursor
  EXPECT_GT((c.ViewProjection(1) * glm::vec4(0, 0, 0, 1)).x, 0);
}

TEST(OverlayText, ShowsCountersAndConnectionState) {
  Frame f = LineFrame(3, 0);
  f.step = 42;
  f.time = 0.42;
  f.density_cv = 1.23456;
  f.total_particles = 30;
  LinkStatus status;
  status.state = LinkState::kStreaming;
  status.dropped = 5;
  status.received_fps = 30;
  const absl::Time now = absl::Now();
  std::vector<OverlayLine> lines = OverlayText("s-1", &f, status, true, now);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_TRUE(absl::StrContains(lines[0].text, "s-1"));
  EXPECT_TRUE(absl::StrContains(lines[0].text, "step 42"));
  EXPECT_TRUE(absl::StrContains(lines[0].text, "0.420"));
  EXPECT_TRUE(absl::StrContains(lines[0].text, "density CV 1.2346")) << lines[0].text;
  EXPECT_TRUE(absl::StrContains(lines[1].text, "30 frames/s"));
  EXPECT_TRUE(absl::StrContains(lines[1].text, "5 dropped"));
  EXPECT_TRUE(absl::StrContains(lines[1].text, "3 / 30 particles"));

  status.state = LinkState::kDisconnected;
  status.retry_at = now + absl::Seconds(2);
  status.error = "UNAVAILABLE: gone";
  lines = OverlayText("s-1", &f, status, true, now);
  EXPECT_TRUE(absl::StrContains(lines[2].text, "disconnected - reconnecting in 2.0s"));

  status.state = LinkState::kNotFound;
  lines = OverlayText("s-1", &f, status, true, now);
  EXPECT_TRUE(absl::StrContains(lines.back().text, "not found")) << lines.back().text;
}

}  // namespace
}  // namespace eddy::view
