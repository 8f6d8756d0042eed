// Frames per second of the headless renderer and of the whole video pipeline
// (render + read back + x264 through ffmpeg), per size, for Baxter drawn from
// its meshes and from its capsules (the fallback), through one OpenGL (a
// process renders through one only: run it once per library).
//   robodance_bench_render [seconds_of_video] [auto|egl|osmesa]
// render_fps: draw_scene + read_rgb alone; frames_per_s: the whole pipeline.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "image.hpp"
#include "offscreen.hpp"
#include "robodance/render/video.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"

using namespace robodance;

// CPU seconds of the whole process (every thread: llvmpipe renders on several).
double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 4.0;
  const dance::GlApi gl = dance::parse_gl_api(argc > 2 ? argv[2] : "auto", "OpenGL");
  const robot::PoseSet poses = robot::baxter_poses();
  bool named = false;
  std::printf("%-9s %-10s %8s %10s %11s %14s %12s %11s\n", "looks", "size", "frames", "wall_s", "render_fps",
              "render_cpu_ms", "frames_per_s", "x_realtime");
  for (const bool meshes : {true, false}) {
    robot::MujocoConfig mcfg;
    mcfg.mjcf.visuals = meshes;
    robot::MujocoBackend sim(robot::baxter(), mcfg);
    sim.set_recording(100.0);
    sim.go_to(poses.poses[0].q);
    dance::MotionClip clip;
    const double move_s = 2.0;
    for (int k = 0; k * move_s < seconds; ++k) {
      const robot::JointVector& target = poses.poses[std::size_t(k % 2 == 0 ? poses.index_of("arms_up") : 0)].q;
      const robot::MoveResult r =
          sim.execute(robot::make_move_command(sim.model(), sim.observe(), target, k * move_s, move_s));
      clip.motion.insert(clip.motion.end(), r.trace.begin(), r.trace.end());
      clip.poses.push_back({k * move_s, k % 2 == 0 ? "arms_up" : "home"});
      for (int b = 0; b < 4; ++b) clip.beats_s.push_back(k * move_s + b * move_s / 4);
    }
    clip.bpm = 120;
    clip.duration_s = seconds;
    const std::string out = (std::filesystem::temp_directory_path() / "robodance-render-bench.mp4").string();
    for (auto [w, h] : {std::pair{640, 360}, std::pair{1280, 720}}) {
      dance::VideoConfig cfg;
      cfg.width = w;
      cfg.height = h;
      cfg.gl = gl;
      // The renderer alone: the same frames, no overlays, no encoder.
      render::Offscreen off(sim.mj_model(), w, h, gl);
      if (!named) {
        std::printf("# OpenGL: %s (%s)\n", dance::to_string(off.gl().api()).c_str(), off.gl().renderer().c_str());
        named = true;
      }
      const render::CameraPose cam = render::clip_camera(sim, clip, double(w) / h);
      const long n = std::lround(seconds * cfg.fps);
      std::vector<double> qpos;
      std::vector<unsigned char> rgb;
      const auto r0 = std::chrono::steady_clock::now();
      const double c0 = cpu_s();
      for (long k = 0; k < n; ++k) {
        render::set_arm_qpos(sim, dance::joints_at(clip, double(k) / cfg.fps), qpos);
        off.draw_scene(qpos, cam);
        off.read_rgb(rgb);
      }
      const double render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
      const double render_cpu_s = cpu_s() - c0;
      long frames = 0;
      const auto t0 = std::chrono::steady_clock::now();
      dance::render_video(sim, clip, "", out, cfg, [&](double) { ++frames; });
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%-9s %4dx%-5d %8ld %10.2f %11.1f %14.1f %12.1f %11.2f\n", meshes ? "meshes" : "capsules", w, h,
                  frames, wall, n / render_s, 1e3 * render_cpu_s / n, frames / wall, seconds / wall);
    }
    std::filesystem::remove(out);
  }
  return 0;
}
