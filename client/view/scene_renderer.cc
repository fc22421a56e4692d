#include "client/view/scene_renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cstring>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/render/font.h"
#include "glm/gtc/type_ptr.hpp"

namespace eddy::view {
namespace {

constexpr char kSceneVertexShader[] = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_color;
uniform mat4 u_view_projection;
uniform mat4 u_view;
uniform vec2 u_depth_range;  // eye depth of the near and far side of the bounds
uniform float u_depth_cue;   // how much the far side darkens (0 in 2D)
uniform float u_point_size;
uniform float u_alpha_scale;  // < 1 for the hidden parts of outlines
out vec4 v_color;
void main() {
  gl_Position = u_view_projection * vec4(a_position, 1.0);
  float depth = -(u_view * vec4(a_position, 1.0)).z;
  float t = clamp((depth - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-6),
                  0.0, 1.0);
  v_color = vec4(a_color.rgb * (1.0 - u_depth_cue * t), a_color.a * u_alpha_scale);
  gl_PointSize = u_point_size;
}
)";

constexpr char kSceneFragmentShader[] = R"(#version 330 core
in vec4 v_color;
uniform int u_round_points;
out vec4 o_color;
void main() {
  if (u_round_points != 0) {
    vec2 d = gl_PointCoord - vec2(0.5);
    if (dot(d, d) > 0.25) discard;
  }
  o_color = v_color;
}
)";

constexpr char kTextVertexShader[] = R"(#version 330 core
layout(location = 0) in vec2 a_pixel;
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_color;
uniform vec2 u_viewport;
out vec2 v_uv;
out vec4 v_color;
void main() {
  gl_Position = vec4(a_pixel.x / u_viewport.x * 2.0 - 1.0, 1.0 - a_pixel.y / u_viewport.y * 2.0,
                     0.0, 1.0);
  v_uv = a_uv;
  v_color = a_color;
}
)";

constexpr char kTextFragmentShader[] = R"(#version 330 core
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_font;
out vec4 o_color;
void main() {
  o_color = vec4(v_color.rgb, v_color.a * texture(u_font, v_uv).r);
}
)";

// The font atlas: printable ASCII 32..126 in 6 x 8 cells, then one solid
// cell for the overlay's backing box.
constexpr int kFirstGlyph = 32, kGlyphs = 95, kCellW = 6, kCellH = 8;
constexpr int kSolidCell = kGlyphs;
constexpr int kAtlasW = (kGlyphs + 1) * kCellW;

struct TextVertex {
  float x, y, u, v;
  uint8_t r, g, b, a;
};

absl::StatusOr<GLuint> Compile(GLenum type, const char* source) {
  GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    glDeleteShader(shader);
    return absl::InternalError(absl::StrCat("shader does not compile: ", log));
  }
  return shader;
}

absl::StatusOr<GLuint> Link(const char* vertex, const char* fragment) {
  absl::StatusOr<GLuint> vs = Compile(GL_VERTEX_SHADER, vertex);
  if (!vs.ok()) return vs.status();
  absl::StatusOr<GLuint> fs = Compile(GL_FRAGMENT_SHADER, fragment);
  if (!fs.ok()) return fs.status();
  GLuint program = glCreateProgram();
  glAttachShader(program, *vs);
  glAttachShader(program, *fs);
  glLinkProgram(program);
  glDeleteShader(*vs);
  glDeleteShader(*fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    return absl::InternalError(absl::StrCat("shader program does not link: ", log));
  }
  return program;
}

// A vertex array over one dynamic buffer of SceneVertex.
struct SceneBuffer {
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;

  void Init() {
    glGenVertexArrays(1, &vao);
    glGenBuffers(1, &vbo);
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(SceneVertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(SceneVertex),
                          reinterpret_cast<void*>(offsetof(SceneVertex, r)));
    glBindVertexArray(0);
  }
  void Upload(const std::vector<SceneVertex>& v) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, v.size() * sizeof(SceneVertex), v.data(), GL_STREAM_DRAW);
    count = static_cast<GLsizei>(v.size());
  }
  void Draw(GLenum mode) const {
    if (count == 0) return;
    glBindVertexArray(vao);
    glDrawArrays(mode, 0, count);
  }
  void Free() {
    glDeleteBuffers(1, &vbo);
    glDeleteVertexArrays(1, &vao);
  }
};

}  // namespace

struct SceneRenderer::Gl {
  GLuint scene_program = 0, text_program = 0;
  GLint u_view_projection = -1, u_view = -1, u_depth_range = -1, u_depth_cue = -1,
        u_point_size = -1, u_alpha_scale = -1, u_round_points = -1, u_viewport = -1, u_font = -1;
  SceneBuffer points, trails, outlines;
  GLuint text_vao = 0, text_vbo = 0, font_texture = 0;
  // Multisampled target, and the single-sample copy that is read back.
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0;
  GLuint resolve_fbo = 0, resolve_color = 0;
  int samples = 0;
};

absl::StatusOr<std::unique_ptr<SceneRenderer>> SceneRenderer::Create() {
  std::unique_ptr<SceneRenderer> r(new SceneRenderer());
  r->gl_ = std::make_unique<Gl>();
  Gl& g = *r->gl_;
  absl::StatusOr<GLuint> scene = Link(kSceneVertexShader, kSceneFragmentShader);
  if (!scene.ok()) return scene.status();
  absl::StatusOr<GLuint> text = Link(kTextVertexShader, kTextFragmentShader);
  if (!text.ok()) return text.status();
  g.scene_program = *scene;
  g.text_program = *text;
  g.u_view_projection = glGetUniformLocation(g.scene_program, "u_view_projection");
  g.u_view = glGetUniformLocation(g.scene_program, "u_view");
  g.u_depth_range = glGetUniformLocation(g.scene_program, "u_depth_range");
  g.u_depth_cue = glGetUniformLocation(g.scene_program, "u_depth_cue");
  g.u_point_size = glGetUniformLocation(g.scene_program, "u_point_size");
  g.u_alpha_scale = glGetUniformLocation(g.scene_program, "u_alpha_scale");
  g.u_round_points = glGetUniformLocation(g.scene_program, "u_round_points");
  g.u_viewport = glGetUniformLocation(g.text_program, "u_viewport");
  g.u_font = glGetUniformLocation(g.text_program, "u_font");

  g.points.Init();
  g.trails.Init();
  g.outlines.Init();

  glGenVertexArrays(1, &g.text_vao);
  glGenBuffers(1, &g.text_vbo);
  glBindVertexArray(g.text_vao);
  glBindBuffer(GL_ARRAY_BUFFER, g.text_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(TextVertex), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(TextVertex),
                        reinterpret_cast<void*>(offsetof(TextVertex, u)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(TextVertex),
                        reinterpret_cast<void*>(offsetof(TextVertex, r)));
  glBindVertexArray(0);

  // The font atlas, drawn once with eddy_render's bitmap font.
  render::Image atlas(kAtlasW, kCellH, 1);
  for (int i = 0; i < kGlyphs; ++i) {
    const char c = static_cast<char>(kFirstGlyph + i);
    render::DrawText(atlas, i * kCellW, 0, std::string(1, c), render::Rgb{255, 255, 255});
  }
  for (int y = 0; y < kCellH; ++y) {
    for (int x = 0; x < kCellW; ++x) atlas.Set(kSolidCell * kCellW + x, y, {255, 255, 255});
  }
  glGenTextures(1, &g.font_texture);
  glBindTexture(GL_TEXTURE_2D, g.font_texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kAtlasW, kCellH, 0, GL_RED, GL_UNSIGNED_BYTE,
               atlas.data().data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

  GLint max_samples = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  g.samples = std::min(4, static_cast<int>(max_samples));
  glEnable(GL_PROGRAM_POINT_SIZE);
  if (glGetError() != GL_NO_ERROR) return absl::InternalError("OpenGL set-up failed");
  return r;
}

SceneRenderer::~SceneRenderer() {
  if (!gl_) return;
  Gl& g = *gl_;
  g.points.Free();
  g.trails.Free();
  g.outlines.Free();
  glDeleteBuffers(1, &g.text_vbo);
  glDeleteVertexArrays(1, &g.text_vao);
  glDeleteTextures(1, &g.font_texture);
  glDeleteFramebuffers(1, &g.msaa_fbo);
  glDeleteFramebuffers(1, &g.resolve_fbo);
  glDeleteRenderbuffers(1, &g.msaa_color);
  glDeleteRenderbuffers(1, &g.msaa_depth);
  glDeleteRenderbuffers(1, &g.resolve_color);
  glDeleteProgram(g.scene_program);
  glDeleteProgram(g.text_program);
}

void SceneRenderer::Resize(int width, int height) {
  if (width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  Gl& g = *gl_;
  if (g.msaa_fbo == 0) {
    glGenFramebuffers(1, &g.msaa_fbo);
    glGenFramebuffers(1, &g.resolve_fbo);
    glGenRenderbuffers(1, &g.msaa_color);
    glGenRenderbuffers(1, &g.msaa_depth);
    glGenRenderbuffers(1, &g.resolve_color);
  }
  glBindRenderbuffer(GL_RENDERBUFFER, g.msaa_color);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, g.samples, GL_RGBA8, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, g.msaa_depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, g.samples, GL_DEPTH_COMPONENT24, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, g.msaa_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, g.msaa_color);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, g.msaa_depth);

  glBindRenderbuffer(GL_RENDERBUFFER, g.resolve_color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, g.resolve_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, g.resolve_color);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void SceneRenderer::SetPoints(const std::vector<SceneVertex>& v) { gl_->points.Upload(v); }
void SceneRenderer::SetTrails(const std::vector<SceneVertex>& v) { gl_->trails.Upload(v); }
void SceneRenderer::SetOutlines(const std::vector<SceneVertex>& v) { gl_->outlines.Upload(v); }

void SceneRenderer::Draw(const Camera& camera, const std::vector<OverlayLine>& overlay,
                         bool show_trails, float point_size) {
  Gl& g = *gl_;
  glBindFramebuffer(GL_FRAMEBUFFER, g.msaa_fbo);
  glViewport(0, 0, width_, height_);
  glClearColor(kBackground.r / 255.0f, kBackground.g / 255.0f, kBackground.b / 255.0f, 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  // The scene. 3D: outlines and points write depth, trails blend over them.
  if (camera.fitted()) {
    const double aspect = static_cast<double>(width_) / std::max(1, height_);
    const glm::mat4 view_projection = camera.ViewProjection(aspect);
    const glm::mat4 view = camera.View(aspect);
    const glm::vec2 depth = camera.DepthRange(aspect);
    glUseProgram(g.scene_program);
    glUniformMatrix4fv(g.u_view_projection, 1, GL_FALSE, glm::value_ptr(view_projection));
    glUniformMatrix4fv(g.u_view, 1, GL_FALSE, glm::value_ptr(view));
    glUniform2f(g.u_depth_range, depth.x, depth.y);
    glUniform1f(g.u_depth_cue, camera.dimension() == 3 ? 0.55f : 0.0f);
    glUniform1f(g.u_point_size, point_size);
    glUniform1i(g.u_round_points, point_size >= 3 ? 1 : 0);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);

    glUniform1f(g.u_alpha_scale, 1.0f);
    if (camera.dimension() == 2) {
      // Everything lies in z = 0: trails, then points, then outlines on top.
      glDisable(GL_DEPTH_TEST);
      if (show_trails) g.trails.Draw(GL_LINES);
      g.points.Draw(GL_POINTS);
      g.outlines.Draw(GL_LINES);
    } else {
      glDepthMask(GL_TRUE);
      g.outlines.Draw(GL_LINES);
      g.points.Draw(GL_POINTS);
      glDepthMask(GL_FALSE);
      if (show_trails) g.trails.Draw(GL_LINES);
      // The parts of the outlines behind particles show through faintly, so
      // an obstacle inside a dense cloud stays visible.
      glDepthFunc(GL_GREATER);
      glUniform1f(g.u_alpha_scale, 0.6f);
      g.outlines.Draw(GL_LINES);
      glDepthFunc(GL_LEQUAL);
      glDepthMask(GL_TRUE);
    }
    glDisable(GL_DEPTH_TEST);
  }

  // The overlay: a translucent box with one row of text per line.
  if (!overlay.empty()) {
    const int scale = std::max(1, (height_ + 200) / 400);
    const float cw = static_cast<float>(kCellW * scale), ch = static_cast<float>(kCellH * scale);
    const float pad = 4.0f * scale, line_h = ch + 3.0f * scale;
    // Lines longer than the picture is wide end in "...".
    const size_t fits = static_cast<size_t>(std::max(4.0f, (width_ - 2 * pad) / cw));
    std::vector<std::string> texts;
    size_t longest = 0;
    for (const OverlayLine& line : overlay) {
      texts.push_back(line.text.size() <= fits ? line.text : line.text.substr(0, fits - 3) + "...");
      longest = std::max(longest, texts.back().size());
    }
    std::vector<TextVertex> v;
    auto quad = [&](float x0, float y0, float x1, float y1, int cell, render::Rgb c, uint8_t a) {
      const float u0 = static_cast<float>(cell * kCellW) / kAtlasW;
      const float u1 = static_cast<float>((cell + 1) * kCellW) / kAtlasW;
      const TextVertex p00{x0, y0, u0, 0, c.r, c.g, c.b, a}, p10{x1, y0, u1, 0, c.r, c.g, c.b, a};
      const TextVertex p01{x0, y1, u0, 1, c.r, c.g, c.b, a}, p11{x1, y1, u1, 1, c.r, c.g, c.b, a};
      v.insert(v.end(), {p00, p10, p11, p00, p11, p01});
    };
    const float box_w = std::min(static_cast<float>(width_), 2 * pad + longest * cw);
    quad(0, 0, box_w, 2 * pad + overlay.size() * line_h, kSolidCell, {0, 0, 0}, 150);
    for (size_t row = 0; row < overlay.size(); ++row) {
      const float y = pad + row * line_h + 1.5f * scale;
      float x = pad;
      for (char c : texts[row]) {
        int cell = static_cast<unsigned char>(c) - kFirstGlyph;
        if (cell < 0 || cell >= kGlyphs) cell = '?' - kFirstGlyph;
        if (c != ' ') quad(x, y, x + cw, y + ch, cell, overlay[row].color, 255);
        x += cw;
      }
    }
    glUseProgram(g.text_program);
    glUniform2f(g.u_viewport, static_cast<float>(width_), static_cast<float>(height_));
    glUniform1i(g.u_font, 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, g.font_texture);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glBindVertexArray(g.text_vao);
    glBindBuffer(GL_ARRAY_BUFFER, g.text_vbo);
    glBufferData(GL_ARRAY_BUFFER, v.size() * sizeof(TextVertex), v.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(v.size()));
  }
  glBindVertexArray(0);

  // Resolve the samples into the copy that is read back and shown.
  glBindFramebuffer(GL_READ_FRAMEBUFFER, g.msaa_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g.resolve_fbo);
  glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

render::Image SceneRenderer::ReadPixels() {
  render::Image image(width_, height_, 3);
  std::vector<uint8_t> rows(static_cast<size_t>(width_) * height_ * 3);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, gl_->resolve_fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  // GL's row 0 is the bottom one.
  const size_t stride = static_cast<size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y) {
    std::memcpy(image.data().data() + y * stride, rows.data() + (height_ - 1 - y) * stride, stride);
  }
  return image;
}

void SceneRenderer::PresentToWindow(int drawable_width, int drawable_height) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, gl_->resolve_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glBlitFramebuffer(0, 0, width_, height_, 0, 0, drawable_width, drawable_height,
                    GL_COLOR_BUFFER_BIT, GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace eddy::view
