#include "client/view/offscreen_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace eddy::view {
namespace {

std::string EglError(const char* call) {
  return absl::StrFormat("%s failed (EGL error 0x%04x)", call, eglGetError());
}

// Initialises `display` and creates a GL 3.3 core context on it; with
// `pbuffer`, also a tiny pbuffer surface to make current.
absl::Status TryDisplay(EGLDisplay display, bool pbuffer, EGLContext* context,
                        EGLSurface* surface) {
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY) return absl::UnavailableError("no EGL display");
  if (!eglInitialize(display, &major, &minor)) {
    return absl::UnavailableError(EglError("eglInitialize"));
  }
  if (!eglBindAPI(EGL_OPENGL_API)) return absl::UnavailableError(EglError("eglBindAPI"));
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                   pbuffer ? EGL_PBUFFER_BIT : 0, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &configs) || configs == 0) {
    config = nullptr;  // surfaceless contexts may do without one (EGL_KHR_no_config_context)
    if (pbuffer) return absl::UnavailableError(EglError("eglChooseConfig"));
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    3,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  *context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (*context == EGL_NO_CONTEXT) return absl::UnavailableError(EglError("eglCreateContext"));
  *surface = EGL_NO_SURFACE;
  if (pbuffer) {
    const EGLint surface_attribs[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
    *surface = eglCreatePbufferSurface(display, config, surface_attribs);
    if (*surface == EGL_NO_SURFACE)
      return absl::UnavailableError(EglError("eglCreatePbufferSurface"));
  }
  if (!eglMakeCurrent(display, *surface, *surface, *context)) {
    return absl::UnavailableError(EglError("eglMakeCurrent"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::unique_ptr<OffscreenContext>> OffscreenContext::Create() {
  std::unique_ptr<OffscreenContext> c(new OffscreenContext());
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;
  std::string platform = "surfaceless";

  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  EGLDisplay display =
      get_platform_display == nullptr
          ? EGL_NO_DISPLAY
          : get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  absl::Status status = TryDisplay(display, /*pbuffer=*/false, &context, &surface);
  if (!status.ok()) {
    const std::string surfaceless_error(status.message());
    if (display != EGL_NO_DISPLAY) eglTerminate(display);
    platform = "default display, pbuffer";
    display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    status = TryDisplay(display, /*pbuffer=*/true, &context, &surface);
    if (!status.ok()) {
      if (display != EGL_NO_DISPLAY) eglTerminate(display);
      return absl::UnavailableError(
          absl::StrCat("no offscreen OpenGL 3.3 context: surfaceless: ", surfaceless_error,
                       "; pbuffer: ", status.message()));
    }
  }
  c->display_ = display;
  c->context_ = context;
  c->surface_ = surface;
  c->description_ =
      absl::StrCat(reinterpret_cast<const char*>(glGetString(GL_RENDERER)), ", ",
                   reinterpret_cast<const char*>(glGetString(GL_VERSION)), ", ", platform);
  return c;
}

OffscreenContext::~OffscreenContext() {
  EGLDisplay display = static_cast<EGLDisplay>(display_);
  eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  if (surface_ != nullptr) eglDestroySurface(display, static_cast<EGLSurface>(surface_));
  eglDestroyContext(display, static_cast<EGLContext>(context_));
  eglTerminate(display);
}

}  // namespace eddy::view
