// A current, headless OpenGL context for MuJoCo's offscreen renderer, from
// EGL (a GPU where the machine has one, else Mesa's llvmpipe) or OSMesa
// (Mesa's software rasteriser).
//
// Both libraries are opened with dlopen, never linked: MuJoCo 2.2 looks up its
// OpenGL functions once per process through whichever of eglGetProcAddress /
// OSMesaGetProcAddress it finds, and with both libraries in the process it
// takes EGL's even for an OSMesa context (measured: mjr_makeContext fails).
// So a process renders through one of them, the first that works, and asking
// for the other one later is an Error rather than a crash.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "robodance/render/video.hpp"

namespace robodance::render {

/// Where the libraries are looked for (tests point them elsewhere).
struct GlLibraries {
  std::vector<std::string> egl = {"libEGL.so.1", "libEGL.so"};
  std::vector<std::string> osmesa = {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"};
};

class GlContext {
 public:
  /// A new context, made current on this thread. automatic: the process's
  /// library if one is in use, else MUJOCO_GL (egl or osmesa) if set, else
  /// EGL, then OSMesa. Throws Error("video", "no OpenGL: ...") naming why
  /// each library tried failed.
  static std::unique_ptr<GlContext> make(dance::GlApi api, const GlLibraries& libs = {});
  virtual ~GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  virtual dance::GlApi api() const = 0;
  /// Makes this context current on this thread (several may exist).
  virtual void make_current() = 0;
  /// An OpenGL function of this context, or nullptr.
  virtual void* proc(const char* name) const = 0;
  /// GL_RENDERER and GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Compatibility Profile) Mesa 22.3.6".
  std::string renderer() const;

 protected:
  GlContext() = default;
};

/// The library this process renders through, if any yet.
bool gl_api_in_use(dance::GlApi& api);

}  // namespace robodance::render
