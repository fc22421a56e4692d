// OffscreenContext: an OpenGL 3.3 core context with no window and no
// display server, for --offscreen. EGL on Mesa's surfaceless platform
// (EGL_PLATFORM_SURFACELESS_MESA; llvmpipe when there is no GPU), falling
// back to the default EGL display with a 16 x 16 pbuffer. The picture
// itself goes into SceneRenderer's framebuffer, never a window surface.

#ifndef EDDY_CLIENT_VIEW_OFFSCREEN_CONTEXT_H_
#define EDDY_CLIENT_VIEW_OFFSCREEN_CONTEXT_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace eddy::view {

class OffscreenContext {
 public:
  // Creates the context and makes it current on the calling thread.
  // UNAVAILABLE naming the failed EGL call if no platform gives one.
  static absl::StatusOr<std::unique_ptr<OffscreenContext>> Create();
  ~OffscreenContext();

  // "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6, surfaceless"
  const std::string& description() const { return description_; }

 private:
  OffscreenContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  void* surface_ = nullptr;  // EGLSurface (pbuffer fallback only)
  std::string description_;
};

}  // namespace eddy::view

#endif  // EDDY_CLIENT_VIEW_OFFSCREEN_CONTEXT_H_
