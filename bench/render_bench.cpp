// Frames per second of the headless renderer (OSMesa, llvmpipe) and of the
// whole video pipeline (render + read back + x264 through ffmpeg), per size.
//   robodance_bench_render [seconds_of_video]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "robodance/render/video.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"

using namespace robodance;

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 4.0;
  const robot::PoseSet poses = robot::baxter_poses();
  robot::MujocoBackend sim(robot::baxter());
  sim.set_recording(100.0);
  sim.go_to(poses.poses[0].q);
  dance::MotionClip clip;
  const double move_s = 2.0;
  for (int k = 0; k * move_s < seconds; ++k) {
    const robot::JointVector& target = poses.poses[std::size_t(k % 2 == 0 ? poses.index_of("arms_up") : 0)].q;
    const robot::MoveResult r = sim.execute(robot::make_move_command(sim.model(), sim.observe(), target, k * move_s, move_s));
    clip.motion.insert(clip.motion.end(), r.trace.begin(), r.trace.end());
    clip.poses.push_back({k * move_s, k % 2 == 0 ? "arms_up" : "home"});
    for (int b = 0; b < 4; ++b) clip.beats_s.push_back(k * move_s + b * move_s / 4);
  }
  clip.bpm = 120;
  clip.duration_s = seconds;
  const std::string out = (std::filesystem::temp_directory_path() / "robodance-render-bench.mp4").string();
  std::printf("%-10s %8s %10s %12s %14s\n", "size", "frames", "wall_s", "frames_per_s", "x_realtime");
  for (auto [w, h] : {std::pair{640, 360}, std::pair{1280, 720}}) {
    dance::VideoConfig cfg;
    cfg.width = w;
    cfg.height = h;
    long frames = 0;
    const auto t0 = std::chrono::steady_clock::now();
    dance::render_video(sim, clip, "", out, cfg, [&](double) { ++frames; });
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%4dx%-5d %8ld %10.2f %12.1f %14.2f\n", w, h, frames, wall, frames / wall, seconds / wall);
  }
  std::filesystem::remove(out);
  return 0;
}
