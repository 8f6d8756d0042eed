#include "offscreen.hpp"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "robodance/error.hpp"

namespace robodance::render {
namespace {

const char* const kWhat = "video";

}  // namespace

Offscreen::Offscreen(const mjModel* m, int width, int height, dance::GlApi gl) : width_(width), height_(height) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw Error(kWhat, "frame size " + std::to_string(width) + "x" + std::to_string(height) + " is outside 16..8192");
  m_.reset(mj_copyModel(nullptr, m));
  if (!m_) throw Error(kWhat, "cannot copy the MuJoCo model");
  m_->vis.global.offwidth = width;
  m_->vis.global.offheight = height;
  d_.reset(mj_makeData(m_.get()));

  gl_ = GlContext::make(gl);
  // mjr_makeContext ends the process (mju_error) when OpenGL lacks what it
  // needs: check first, so that becomes an Error.
  using GetString = const GLubyte* (*)(GLenum);
  const auto get_string = reinterpret_cast<GetString>(gl_->proc("glGetString"));
  const char* version = get_string ? reinterpret_cast<const char*>(get_string(GL_VERSION)) : nullptr;
  const char* ext = get_string ? reinterpret_cast<const char*>(get_string(GL_EXTENSIONS)) : nullptr;
  const double v = version ? std::atof(version) : 0.0;
  if (v < 1.5 || (v < 3.0 && (!ext || !std::strstr(ext, "GL_ARB_framebuffer_object"))))
    throw Error(kWhat, std::string("no usable OpenGL (version ") + (version ? version : "none") +
                           ", MuJoCo needs 1.5 with framebuffer objects)");

  mjv_defaultScene(&scn_);
  mjv_defaultOption(&opt_);
  mjr_defaultContext(&con_);
  mjv_makeScene(m_.get(), &scn_, 2000);
  // Captions about 1/24 of the frame height.
  const int fontscale = height >= 1000 ? mjFONTSCALE_200 : height >= 600 ? mjFONTSCALE_150
                      : height >= 300 ? mjFONTSCALE_100 : mjFONTSCALE_50;
  mjr_makeContext(m_.get(), &con_, fontscale);
  made_ = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  if (con_.currentBuffer != mjFB_OFFSCREEN || con_.offWidth < width || con_.offHeight < height) {
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
    made_ = false;
    throw Error(kWhat, "no OpenGL offscreen framebuffer of " + std::to_string(width) + "x" + std::to_string(height));
  }
  // No shadow mapping: on llvmpipe with 4x multisampling it renders the scene
  // a second time, doubling a frame's cost (69 -> 36 ms of CPU at 640x360,
  // bench/render_bench.cpp), and it speckles the meshes with shadow acne.
  scn_.flags[mjRND_SHADOW] = 0;
  scn_.flags[mjRND_SKYBOX] = 1;
}

Offscreen::~Offscreen() {
  if (made_) {
    // MuJoCo frees the objects of the current context: ours, if it still can be.
    try {
      gl_->make_current();
    } catch (const Error&) {
    }
    mjr_freeContext(&con_);
    mjv_freeScene(&scn_);
  }
}

void Offscreen::draw_scene(const std::vector<double>& qpos, const CameraPose& pose) {
  gl_->make_current();  // another Offscreen may have taken the thread's context
  const int n = std::min<int>(int(qpos.size()), m_->nq);
  for (int i = 0; i < n; ++i) d_->qpos[i] = qpos[std::size_t(i)];
  mj_fwdPosition(m_.get(), d_.get());
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) cam.lookat[k] = pose.lookat[k];
  cam.distance = pose.distance_m;
  cam.azimuth = pose.azimuth_deg;
  cam.elevation = pose.elevation_deg;
  mjv_updateScene(m_.get(), d_.get(), &opt_, nullptr, &cam, mjCAT_ALL, &scn_);
  const mjrRect viewport{0, 0, width_, height_};
  mjr_render(viewport, &scn_, &con_);
}

void Offscreen::text(const std::string& left, const std::string& right, int gridpos, bool big) {
  gl_->make_current();
  const mjrRect viewport{0, 0, width_, height_};
  mjr_overlay(big ? mjFONT_BIG : mjFONT_NORMAL, gridpos, viewport, left.c_str(), right.empty() ? nullptr : right.c_str(),
              &con_);
}

void Offscreen::box(int x, int y, int w, int h, float r, float g, float b, float a) {
  gl_->make_current();
  mjr_rectangle(mjrRect{x, y, w, h}, r, g, b, a);
}

void Offscreen::read_rgb(std::vector<unsigned char>& rgb) {
  gl_->make_current();
  const std::size_t row = std::size_t(width_) * 3;
  flip_.resize(row * std::size_t(height_));
  rgb.resize(flip_.size());
  mjr_readPixels(flip_.data(), nullptr, mjrRect{0, 0, width_, height_}, &con_);
  for (int y = 0; y < height_; ++y)  // OpenGL's rows go bottom-up
    std::memcpy(&rgb[std::size_t(y) * row], &flip_[std::size_t(height_ - 1 - y) * row], row);
}

}  // namespace robodance::render
