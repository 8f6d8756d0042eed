#include "gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

#include "robodance/error.hpp"

namespace robodance::render {
namespace {

using dance::GlApi;

const char* const kWhat = "video";

// The library the process renders through, once one has worked. Its handle
// is never closed: MuJoCo keeps the function pointers it looked up.
std::mutex g_mutex;
bool g_loaded = false;
GlApi g_api = GlApi::egl;
void* g_handle = nullptr;

const char* name_of(GlApi api) { return api == GlApi::egl ? "EGL" : "OSMesa"; }

// RTLD_LOCAL until the library has made a context: a library that fails stays
// out of the process's global symbols, where MuJoCo would find it.
void* open_library(const std::vector<std::string>& names, std::string& opened, std::string& why) {
  for (const std::string& n : names) {
    if (void* h = ::dlopen(n.c_str(), RTLD_NOW | RTLD_LOCAL)) {
      opened = n;
      return h;
    }
  }
  why = (names.empty() ? std::string("no library") : names.front()) + " not found";
  return nullptr;
}

template <class F>
F symbol(void* handle, const char* name) {
  return reinterpret_cast<F>(::dlsym(handle, name));
}

struct EglApi {
  PFNEGLGETPROCADDRESSPROC get_proc = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLCHOOSECONFIGPROC choose_config = nullptr;
  PFNEGLBINDAPIPROC bind_api = nullptr;
  PFNEGLCREATECONTEXTPROC create_context = nullptr;
  PFNEGLMAKECURRENTPROC make_current = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context = nullptr;
  PFNEGLGETERRORPROC get_error = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC platform_display = nullptr;
  PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;

  bool load(void* h) {
    get_proc = symbol<PFNEGLGETPROCADDRESSPROC>(h, "eglGetProcAddress");
    initialize = symbol<PFNEGLINITIALIZEPROC>(h, "eglInitialize");
    choose_config = symbol<PFNEGLCHOOSECONFIGPROC>(h, "eglChooseConfig");
    bind_api = symbol<PFNEGLBINDAPIPROC>(h, "eglBindAPI");
    create_context = symbol<PFNEGLCREATECONTEXTPROC>(h, "eglCreateContext");
    make_current = symbol<PFNEGLMAKECURRENTPROC>(h, "eglMakeCurrent");
    destroy_context = symbol<PFNEGLDESTROYCONTEXTPROC>(h, "eglDestroyContext");
    get_error = symbol<PFNEGLGETERRORPROC>(h, "eglGetError");
    if (!get_proc || !initialize || !choose_config || !bind_api || !create_context || !make_current ||
        !destroy_context || !get_error)
      return false;
    platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc("eglGetPlatformDisplayEXT"));
    query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(get_proc("eglQueryDevicesEXT"));
    return platform_display != nullptr;
  }
};

std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04x", v);
  return b;
}

class EglContext final : public GlContext {
 public:
  EglContext(const EglApi& api, EGLDisplay d, EGLContext c) : egl_(api), dpy_(d), ctx_(c) {}
  ~EglContext() override {
    egl_.make_current(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    egl_.destroy_context(dpy_, ctx_);
  }
  GlApi api() const override { return GlApi::egl; }
  void make_current() override {
    egl_.bind_api(EGL_OPENGL_API);
    if (!egl_.make_current(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_))
      throw Error(kWhat, "EGL cannot make its context current (error " + hex(unsigned(egl_.get_error())) + ")");
  }
  void* proc(const char* name) const override { return reinterpret_cast<void*>(egl_.get_proc(name)); }

 private:
  EglApi egl_;
  EGLDisplay dpy_;
  EGLContext ctx_;
};

// A context on `dpy` with no surface (MuJoCo draws into its own framebuffer
// object), current on this thread; EGL_NO_CONTEXT and `why` if the display
// cannot give one.
EGLContext egl_context_on(const EglApi& egl, EGLDisplay dpy, std::string& why) {
  EGLint major = 0, minor = 0;
  if (dpy == EGL_NO_DISPLAY || !egl.initialize(dpy, &major, &minor)) {
    why = "eglInitialize failed (error " + hex(unsigned(egl.get_error())) + ")";
    return EGL_NO_CONTEXT;
  }
  const EGLint attrs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
  const EGLint any_surface[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig cfg{};
  EGLint n = 0;
  if ((!egl.choose_config(dpy, attrs, &cfg, 1, &n) || n < 1) &&
      (!egl.choose_config(dpy, any_surface, &cfg, 1, &n) || n < 1)) {
    why = "no EGL configuration renders desktop OpenGL";
    return EGL_NO_CONTEXT;
  }
  if (!egl.bind_api(EGL_OPENGL_API)) {
    why = "eglBindAPI(EGL_OPENGL_API) failed";
    return EGL_NO_CONTEXT;
  }
  // No version asked for: MuJoCo 2.2 draws with the compatibility profile.
  EGLContext ctx = egl.create_context(dpy, cfg, EGL_NO_CONTEXT, nullptr);
  if (ctx == EGL_NO_CONTEXT) {
    why = "eglCreateContext failed (error " + hex(unsigned(egl.get_error())) + ")";
    return EGL_NO_CONTEXT;
  }
  if (!egl.make_current(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
    why = "a context without a surface cannot be made current (error " + hex(unsigned(egl.get_error())) + ")";
    egl.destroy_context(dpy, ctx);
    return EGL_NO_CONTEXT;
  }
  return ctx;
}

std::unique_ptr<GlContext> make_egl(void* h, std::string& why) {
  EglApi egl;
  if (!egl.load(h)) {
    why = "libEGL lacks the EGL 1.5 platform functions";
    return nullptr;
  }
  // A device first (what a GPU offers without a display), then Mesa's
  // surfaceless platform (llvmpipe).
  std::vector<EGLDisplay> displays;
  if (egl.query_devices) {
    EGLDeviceEXT devices[8];
    EGLint n = 0;
    if (egl.query_devices(8, devices, &n))
      for (EGLint i = 0; i < n; ++i) displays.push_back(egl.platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr));
  }
  displays.push_back(egl.platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr));
  for (EGLDisplay dpy : displays) {
    const EGLContext ctx = egl_context_on(egl, dpy, why);
    if (ctx != EGL_NO_CONTEXT) return std::make_unique<EglContext>(egl, dpy, ctx);
  }
  return nullptr;
}

using OSMesaCreate = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
using OSMesaMake = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
using OSMesaDestroy = void (*)(OSMesaContext);
using OSMesaProc = void* (*)(const char*);

class OsmesaContext final : public GlContext {
 public:
  OsmesaContext(OSMesaContext c, OSMesaMake make_fn, OSMesaDestroy destroy_fn, OSMesaProc proc_fn)
      : ctx_(c), make_(make_fn), destroy_(destroy_fn), proc_(proc_fn), buffer_(std::size_t(kSide) * kSide * 4, 0) {}
  ~OsmesaContext() override { destroy_(ctx_); }
  GlApi api() const override { return GlApi::osmesa; }
  // OSMesa draws into a buffer of ours; MuJoCo draws into its own
  // framebuffer object, so this one only has to exist.
  bool current() { return make_(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, kSide, kSide); }
  void make_current() override {
    if (!current()) throw Error(kWhat, "OSMesa cannot make its context current");
  }
  void* proc(const char* name) const override { return proc_(name); }

 private:
  static constexpr int kSide = 64;
  OSMesaContext ctx_;
  OSMesaMake make_;
  OSMesaDestroy destroy_;
  OSMesaProc proc_;
  std::vector<unsigned char> buffer_;
};

std::unique_ptr<GlContext> make_osmesa(void* h, std::string& why) {
  const auto create = symbol<OSMesaCreate>(h, "OSMesaCreateContextExt");
  const auto make = symbol<OSMesaMake>(h, "OSMesaMakeCurrent");
  const auto destroy = symbol<OSMesaDestroy>(h, "OSMesaDestroyContext");
  const auto proc = symbol<OSMesaProc>(h, "OSMesaGetProcAddress");
  if (!create || !make || !destroy || !proc) {
    why = "libOSMesa lacks OSMesaCreateContextExt";
    return nullptr;
  }
  OSMesaContext c = create(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!c) {
    why = "OSMesa cannot create a context";
    return nullptr;
  }
  auto ctx = std::make_unique<OsmesaContext>(c, make, destroy, proc);
  if (!ctx->current()) {
    why = "OSMesa cannot make its context current";
    return nullptr;
  }
  return ctx;
}

// One library's context; the first to work becomes the process's library.
std::unique_ptr<GlContext> try_api(GlApi api, const GlLibraries& libs, std::string& why) {
  void* h = g_loaded ? g_handle : nullptr;
  std::string opened;
  if (!h && !(h = open_library(api == GlApi::egl ? libs.egl : libs.osmesa, opened, why))) return nullptr;
  std::unique_ptr<GlContext> ctx = api == GlApi::egl ? make_egl(h, why) : make_osmesa(h, why);
  if (ctx && !g_loaded) {
    // Now into the global symbols, before MuJoCo looks up its functions.
    g_handle = ::dlopen(opened.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
    g_api = api;
    g_loaded = true;
  }
  return ctx;
}

}  // namespace

std::unique_ptr<GlContext> GlContext::make(GlApi api, const GlLibraries& libs) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (api == GlApi::automatic) {
    if (g_loaded) {
      api = g_api;
    } else if (const char* env = std::getenv("MUJOCO_GL"); env && (!std::strcmp(env, "egl") || !std::strcmp(env, "osmesa"))) {
      api = !std::strcmp(env, "egl") ? GlApi::egl : GlApi::osmesa;
    } else {
      std::string why_egl, why_osmesa;
      if (auto c = try_api(GlApi::egl, libs, why_egl)) return c;
      if (auto c = try_api(GlApi::osmesa, libs, why_osmesa)) return c;
      throw Error(kWhat, "no OpenGL: EGL: " + why_egl + "; OSMesa: " + why_osmesa +
                             " (apt install libegl1 libegl-mesa0 or libosmesa6)");
    }
  }
  if (g_loaded && g_api != api)
    throw Error(kWhat, std::string("this process already renders through ") + name_of(g_api) + "; " + name_of(api) +
                           " cannot join it (MuJoCo loads OpenGL once per process)");
  std::string why;
  if (auto c = try_api(api, libs, why)) return c;
  throw Error(kWhat, std::string("no OpenGL through ") + name_of(api) + ": " + why);
}

std::string GlContext::renderer() const {
  using GetString = const unsigned char* (*)(unsigned);
  const auto get = reinterpret_cast<GetString>(proc("glGetString"));
  if (!get) return "";
  const auto* r = reinterpret_cast<const char*>(get(GL_RENDERER));
  const auto* v = reinterpret_cast<const char*>(get(GL_VERSION));
  return std::string(r ? r : "?") + ", " + (v ? v : "?");
}

bool gl_api_in_use(GlApi& api) {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_loaded) api = g_api;
  return g_loaded;
}

}  // namespace robodance::render

namespace robodance::dance {

GlApi parse_gl_api(const std::string& name, const std::string& what) {
  if (name == "auto") return GlApi::automatic;
  if (name == "egl") return GlApi::egl;
  if (name == "osmesa") return GlApi::osmesa;
  throw Error(what, "expected auto, egl or osmesa, got '" + name + "'");
}

std::string to_string(GlApi api) {
  return api == GlApi::automatic ? "auto" : api == GlApi::egl ? "egl" : "osmesa";
}

}  // namespace robodance::dance
