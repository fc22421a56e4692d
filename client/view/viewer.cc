#include "client/view/viewer.h"

#include <SDL2/SDL.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "client/render/png.h"
#include "client/view/offscreen_context.h"
#include "client/view/scene_geometry.h"

namespace eddy::view {
namespace {

absl::Status MakeDirectory(const std::string& dir) {
  if (mkdir(dir.c_str(), 0755) == 0 || errno == EEXIST) return absl::OkStatus();
  return absl::UnavailableError(absl::StrCat("cannot create ", dir, ": ", std::strerror(errno)));
}

bool FileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

SessionLink::Options LinkOptions(const ViewOptions& options) {
  SessionLink::Options o;
  o.server = options.server;
  o.session = options.session;
  o.max_rate_hz = options.rate;
  o.max_particles = ParticleBudget(options);
  o.quantized = options.encoding != "float32";
  o.security = options.security;
  return o;
}

}  // namespace

ViewerScene::ViewerScene(const ViewOptions& options, SessionLink* link, SceneRenderer* renderer)
    : options_(options),
      link_(link),
      renderer_(renderer),
      history_(options.trail_length),
      show_trails_(options.trails) {}

bool ViewerScene::Update() {
  bool changed = false;
  std::shared_ptr<const Frame> latest = link_->Latest();
  if (latest != nullptr && latest != frame_) {
    const bool bounds_changed = frame_ == nullptr || frame_->bounds_min != latest->bounds_min ||
                                frame_->bounds_max != latest->bounds_max ||
                                frame_->dimension != latest->dimension;
    frame_ = std::move(latest);
    if (bounds_changed) {
      camera_.Fit(glm::vec3(frame_->bounds_min[0], frame_->bounds_min[1], frame_->bounds_min[2]),
                  glm::vec3(frame_->bounds_max[0], frame_->bounds_max[1], frame_->bounds_max[2]),
                  frame_->dimension);
      outlines_have_session_ = false;
      renderer_->SetOutlines(OutlineVertices(nullptr, *frame_));
    }
    // The colour scale follows the speeds slowly, so colours do not flicker.
    const double p = SpeedPercentile(*frame_);
    speed_scale_ = speed_scale_ == 0 ? p : 0.9 * speed_scale_ + 0.1 * p;
    history_.Push(*frame_);
    renderer_->SetPoints(PointVertices(*frame_, speed_scale_));
    if (show_trails_) UploadTrails();
    changed = true;
  }
  if (frame_ != nullptr && !outlines_have_session_) {
    const LinkStatus status = link_->Status();
    if (status.session.has_value()) {
      renderer_->SetOutlines(OutlineVertices(&status.session->config(), *frame_));
      outlines_have_session_ = true;
      changed = true;
    }
  }
  return changed;
}

void ViewerScene::UploadTrails() {
  if (frame_ == nullptr) return;
  renderer_->SetTrails(TrailVertices(history_, *frame_, speed_scale_));
}

void ViewerScene::Draw() {
  const LinkStatus status = link_->Status();
  const float point_size = options_.point_size > 0
                               ? static_cast<float>(options_.point_size)
                               : std::max(1.5f, static_cast<float>(renderer_->height()) / 360.0f);
  renderer_->Draw(camera_,
                  OverlayText(options_.session, frame_.get(), status, show_trails_, absl::Now()),
                  show_trails_, point_size);
}

void ViewerScene::ResetCamera() {
  if (frame_ == nullptr) return;
  camera_.Fit(glm::vec3(frame_->bounds_min[0], frame_->bounds_min[1], frame_->bounds_min[2]),
              glm::vec3(frame_->bounds_max[0], frame_->bounds_max[1], frame_->bounds_max[2]),
              frame_->dimension);
}

void ViewerScene::ToggleTrails() {
  show_trails_ = !show_trails_;
  if (show_trails_) UploadTrails();
}

absl::StatusOr<std::string> ViewerScene::SaveScreenshot(const std::string& dir) {
  if (absl::Status s = MakeDirectory(dir); !s.ok()) return s;
  std::string path;
  do {
    path = absl::StrFormat("%s/screenshot_%04d.png", dir, screenshot_counter_++);
  } while (FileExists(path));
  if (absl::Status s = render::WritePng(path, renderer_->ReadPixels()); !s.ok()) return s;
  return path;
}

int RunOffscreen(const ViewOptions& options) {
  absl::StatusOr<std::unique_ptr<OffscreenContext>> context = OffscreenContext::Create();
  if (!context.ok()) {
    std::fprintf(stderr, "eddy-view: %s\n", std::string(context.status().message()).c_str());
    return 2;
  }
  std::fprintf(stderr, "eddy-view: offscreen OpenGL: %s\n", (*context)->description().c_str());
  absl::StatusOr<std::unique_ptr<SceneRenderer>> renderer = SceneRenderer::Create();
  if (!renderer.ok()) {
    std::fprintf(stderr, "eddy-view: %s\n", std::string(renderer.status().message()).c_str());
    return 2;
  }
  if (absl::Status s = MakeDirectory(options.out); !s.ok()) {
    std::fprintf(stderr, "eddy-view: %s\n", std::string(s.message()).c_str());
    return 1;
  }
  (*renderer)->Resize(options.width, options.height);

  SessionLink link(LinkOptions(options));
  ViewerScene scene(options, &link, renderer->get());
  uint64_t seen = 0;
  for (int i = 0; i < options.frames; ++i) {
    // One frame per new snapshot; after frame_timeout, draw what there is
    // (the overlay then shows the connection state).
    seen = link.WaitForFrame(seen, absl::Seconds(options.frame_timeout));
    const LinkStatus status = link.Status();
    if (status.state == LinkState::kNotFound && seen == 0) {
      std::fprintf(stderr, "eddy-view: session %s not found on %s: %s\n", options.session.c_str(),
                   options.server.c_str(), status.error.c_str());
      return 1;
    }
    scene.Update();
    scene.Draw();
    const std::string path = absl::StrFormat("%s/frame_%04d.png", options.out, i);
    if (absl::Status s = render::WritePng(path, (*renderer)->ReadPixels()); !s.ok()) {
      std::fprintf(stderr, "eddy-view: %s\n", std::string(s.message()).c_str());
      return 1;
    }
    if (status.state == LinkState::kNotFound) {  // deleted mid-run: this frame says so
      std::fprintf(stderr, "eddy-view: session %s was deleted after %d frames: %s\n",
                   options.session.c_str(), i + 1, status.error.c_str());
      return 1;
    }
  }
  link.Stop();
  std::fprintf(stderr, "eddy-view: wrote %d frames to %s (%llu snapshots received)\n",
               options.frames, options.out.c_str(), static_cast<unsigned long long>(seen));
  return seen == 0 ? 1 : 0;
}

int RunWindowed(const ViewOptions& options) {
  if (SDL_Init(SDL_INIT_VIDEO) != 0) {
    std::fprintf(stderr, "eddy-view: cannot open a window (%s); try --offscreen\n", SDL_GetError());
    return 2;
  }
  SDL_GL_SetAttribute(SDL_GL_CONTEXT_MAJOR_VERSION, 3);
  SDL_GL_SetAttribute(SDL_GL_CONTEXT_MINOR_VERSION, 3);
  SDL_GL_SetAttribute(SDL_GL_CONTEXT_PROFILE_MASK, SDL_GL_CONTEXT_PROFILE_CORE);
  SDL_GL_SetAttribute(SDL_GL_DOUBLEBUFFER, 1);
  SDL_GL_SetAttribute(SDL_GL_DEPTH_SIZE, 0);
  const std::string title = absl::StrCat("eddy-view ", options.session, " @ ", options.server);
  SDL_Window* window = SDL_CreateWindow(
      title.c_str(), SDL_WINDOWPOS_CENTERED, SDL_WINDOWPOS_CENTERED, options.width, options.height,
      SDL_WINDOW_OPENGL | SDL_WINDOW_RESIZABLE | SDL_WINDOW_ALLOW_HIGHDPI);
  SDL_GLContext gl = window == nullptr ? nullptr : SDL_GL_CreateContext(window);
  if (gl == nullptr) {
    std::fprintf(stderr, "eddy-view: no OpenGL 3.3 core window (%s); try --offscreen\n",
                 SDL_GetError());
    if (window != nullptr) SDL_DestroyWindow(window);
    SDL_Quit();
    return 2;
  }
  SDL_GL_SetSwapInterval(1);
  int exit_code = 0;
  {
    absl::StatusOr<std::unique_ptr<SceneRenderer>> renderer = SceneRenderer::Create();
    if (!renderer.ok()) {
      std::fprintf(stderr, "eddy-view: %s\n", std::string(renderer.status().message()).c_str());
      exit_code = 2;
    } else {
      SessionLink link(LinkOptions(options));
      ViewerScene scene(options, &link, renderer->get());
      const absl::Time start = absl::Now();
      // Redraw on a new snapshot or input, and every 250 ms for the overlay;
      // never faster than the display rate.
      const absl::Duration min_period = absl::Seconds(1.0 / std::max(options.rate, 1.0));
      absl::Time last_draw = absl::InfinitePast();
      bool dirty = true;
      bool running = true;
      while (running) {
        SDL_Event e;
        while (SDL_PollEvent(&e)) {
          dirty = true;
          if (e.type == SDL_QUIT) running = false;
          if (e.type == SDL_KEYDOWN) {
            const SDL_Keycode key = e.key.keysym.sym;
            switch (key) {
              case SDLK_q:
              case SDLK_ESCAPE:
                running = false;
                break;
              case SDLK_SPACE:
                link.TogglePause();
                break;
              case SDLK_PERIOD:
              case SDLK_KP_PERIOD:
                link.StepOnce();
                break;
              case SDLK_PLUS:
              case SDLK_EQUALS:
              case SDLK_KP_PLUS:
                link.ScaleTargetRate(1.5);
                break;
              case SDLK_MINUS:
              case SDLK_KP_MINUS:
                link.ScaleTargetRate(1 / 1.5);
                break;
              case SDLK_r:
                scene.ResetCamera();
                break;
              case SDLK_t:
                scene.ToggleTrails();
                break;
              case SDLK_s: {
                absl::StatusOr<std::string> path = scene.SaveScreenshot(options.out);
                if (path.ok()) {
                  std::printf("screenshot: %s\n", path->c_str());
                  std::fflush(stdout);
                } else {
                  std::fprintf(stderr, "eddy-view: screenshot failed: %s\n",
                               std::string(path.status().message()).c_str());
                }
                break;
              }
              default:
                break;
            }
          }
          if (e.type == SDL_MOUSEMOTION && e.motion.state != 0) {
            int w = 0, h = 0;
            SDL_GetWindowSize(window, &w, &h);
            const bool shift = (SDL_GetModState() & KMOD_SHIFT) != 0;
            if ((e.motion.state & SDL_BUTTON_LMASK) && !shift) {
              scene.camera().Drag(e.motion.xrel, e.motion.yrel, w, h);
            } else {
              scene.camera().Pan(e.motion.xrel, e.motion.yrel, w, h);
            }
          }
          if (e.type == SDL_MOUSEWHEEL) {
            const int clicks = e.wheel.direction == SDL_MOUSEWHEEL_FLIPPED ? -e.wheel.y : e.wheel.y;
            scene.camera().Zoom(clicks);
          }
        }
        if (options.quit_after > 0 && absl::Now() - start > absl::Seconds(options.quit_after)) {
          running = false;
        }
        if (scene.Update()) dirty = true;
        const absl::Time now = absl::Now();
        if ((dirty || now - last_draw > absl::Milliseconds(250)) && now - last_draw >= min_period) {
          int dw = 0, dh = 0;
          SDL_GL_GetDrawableSize(window, &dw, &dh);
          (*renderer)->Resize(std::max(dw, 16), std::max(dh, 16));
          scene.Draw();
          (*renderer)->PresentToWindow(dw, dh);
          SDL_GL_SwapWindow(window);
          last_draw = now;
          dirty = false;
        } else {
          SDL_Delay(4);
        }
      }
      link.Stop();
    }
  }
  SDL_GL_DeleteContext(gl);
  SDL_DestroyWindow(window);
  SDL_Quit();
  return exit_code;
}

}  // namespace eddy::view
