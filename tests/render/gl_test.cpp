// Tests for the headless OpenGL (src/render/gl_context.cpp): EGL and OSMesa
// draw the same Baxter, the automatic choice falls back and follows
// MUJOCO_GL, and a process keeps to one library. Each case renders in a
// child process, because a process can only ever render through one.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>

#include "gl_context.hpp"
#include "image.hpp"
#include "offscreen.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_mujoco/mujoco_backend.hpp"
#include "support/test_support.hpp"

namespace robodance::render {
namespace {

using dance::GlApi;

constexpr int kWidth = 160, kHeight = 90;

/// f's return value as the exit status of a child process (2 when it throws,
/// with the message on stderr).
int in_child(const std::function<int()>& f) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    int rc = 2;
    try {
      rc = f();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
    }
    std::fflush(nullptr);
    ::_exit(rc);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// Baxter in its "arms_up" pose through `gl`, framed as the videos are, to `path` as RGB bytes.
int draw_baxter(GlApi gl, const std::string& path) {
  robot::MujocoBackend sim(robot::baxter());
  const robot::PoseSet poses = robot::baxter_poses();
  const robot::JointVector& q = poses.poses[std::size_t(poses.index_of("arms_up"))].q;
  Offscreen off(sim.mj_model(), kWidth, kHeight, gl);
  if (off.gl().api() != gl) return 3;
  std::fprintf(stderr, "%s: %s\n", dance::to_string(gl).c_str(), off.gl().renderer().c_str());
  std::vector<double> qpos;
  set_arm_qpos(sim, q, qpos);
  off.draw_scene(qpos, framing_camera(sim, {q}, double(kWidth) / kHeight));
  std::vector<unsigned char> rgb;
  off.read_rgb(rgb);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(rgb.data()), std::streamsize(rgb.size()));
  return 0;
}

std::vector<unsigned char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Gl, EglAndOsmesaDrawTheSameBaxter) {
  const test::TempDir dir;
  const std::string egl = dir.file("egl.rgb"), osmesa = dir.file("osmesa.rgb");
  ASSERT_EQ(in_child([&] { return draw_baxter(GlApi::egl, egl); }), 0) << "EGL rendering failed";
  ASSERT_EQ(in_child([&] { return draw_baxter(GlApi::osmesa, osmesa); }), 0) << "OSMesa rendering failed";
  const auto a = read_bytes(egl), b = read_bytes(osmesa);
  ASSERT_EQ(a.size(), std::size_t(kWidth) * kHeight * 3);
  ASSERT_EQ(b.size(), a.size());
  // Both draw something (not a blank frame) and, being the same Mesa
  // rasteriser behind two front doors, the same picture give or take a few
  // edge pixels.
  long differing = 0, lo = 255, hi = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::abs(int(a[i]) - int(b[i])) > 24) ++differing;
    lo = std::min<long>(lo, a[i]);
    hi = std::max<long>(hi, a[i]);
  }
  EXPECT_GT(hi - lo, 100) << "a flat frame: nothing was drawn";
  EXPECT_LT(double(differing) / double(a.size()), 0.02);
}

TEST(Gl, AProcessKeepsToOneLibrary) {
  const int rc = in_child([] {
    robot::MujocoBackend sim(robot::baxter());
    Offscreen first(sim.mj_model(), kWidth, kHeight, GlApi::egl);
    try {
      Offscreen second(sim.mj_model(), kWidth, kHeight, GlApi::osmesa);
      return 10;  // both in one process: MuJoCo would call the wrong library's functions
    } catch (const Error& e) {
      if (std::string(e.what()).find("already renders through EGL") == std::string::npos) return 11;
    }
    Offscreen automatic(sim.mj_model(), kWidth, kHeight);
    GlApi in_use = GlApi::automatic;
    return automatic.gl().api() == GlApi::egl && gl_api_in_use(in_use) && in_use == GlApi::egl ? 0 : 12;
  });
  EXPECT_EQ(rc, 0);
}

TEST(Gl, AutomaticFollowsMujocoGl) {
  const int rc = in_child([] {
    ::setenv("MUJOCO_GL", "osmesa", 1);
    return GlContext::make(GlApi::automatic)->api() == GlApi::osmesa ? 0 : 10;
  });
  EXPECT_EQ(rc, 0);
}

TEST(Gl, AutomaticFallsBackToOsmesaWithoutEgl) {
  const int rc = in_child([] {
    ::unsetenv("MUJOCO_GL");
    GlLibraries libs;
    libs.egl = {"libEGL-not-here.so.1"};
    return GlContext::make(GlApi::automatic, libs)->api() == GlApi::osmesa ? 0 : 10;
  });
  EXPECT_EQ(rc, 0);
}

TEST(Gl, NoLibraryAtAllIsAClearError) {
  const int rc = in_child([] {
    ::unsetenv("MUJOCO_GL");
    GlLibraries libs;
    libs.egl = {"libEGL-not-here.so.1"};
    libs.osmesa = {"libOSMesa-not-here.so.8"};
    try {
      GlContext::make(GlApi::automatic, libs);
    } catch (const Error& e) {
      const std::string m = e.what();
      return m.find("video: no OpenGL: EGL: libEGL-not-here.so.1 not found; OSMesa: libOSMesa-not-here.so.8 not found") ==
                     0
                 ? 0
                 : 11;
    }
    return 10;
  });
  EXPECT_EQ(rc, 0);
}

TEST(Gl, NamesAreAutoEglOrOsmesa) {
  EXPECT_EQ(dance::parse_gl_api("auto"), GlApi::automatic);
  EXPECT_EQ(dance::parse_gl_api("egl"), GlApi::egl);
  EXPECT_EQ(dance::parse_gl_api("osmesa"), GlApi::osmesa);
  EXPECT_THROW(
      {
        try {
          dance::parse_gl_api("vulkan");
        } catch (const Error& e) {
          EXPECT_STREQ(e.what(), "--gl: expected auto, egl or osmesa, got 'vulkan'");
          throw;
        }
      },
      Error);
}

}  // namespace
}  // namespace robodance::render
