#include "robodance/render/video.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ffmpeg_pipe.hpp"
#include "image.hpp"
#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"

namespace robodance::render {
namespace {

const char* const kWhat = "video";
// A beat's flash fades with this time constant: gone before the next beat at 240 BPM.
constexpr double kFlashDecay_s = 0.09;

std::string clock_text(Seconds t) {
  char buf[32];
  const int m = int(t / 60.0);
  std::snprintf(buf, sizeof buf, "%d:%04.1f", m, t - 60.0 * m);
  return buf;
}

void draw_overlays(Offscreen& off, const dance::MotionClip& clip, const dance::VideoConfig& cfg, Seconds t) {
  const int w = off.width(), h = off.height();
  const auto& beats = clip.beats_s;
  const auto after = std::upper_bound(beats.begin(), beats.end(), t + 1e-9);
  const long last = long(after - beats.begin()) - 1;  // the latest beat at or before t
  const double flash = last >= 0 ? std::exp(-(t - beats[std::size_t(last)]) / kFlashDecay_s) : 0.0;

  if (cfg.beat_indicator) {
    // A bar along the bottom edge that flashes on each beat...
    const int bar = std::max(3, h / 45);
    if (flash > 0.02) off.box(0, 0, w, bar, 1.0f, 0.78f, 0.15f, float(0.9 * flash));
    // ...and one box per beat of the move, the current one lit.
    const int per_move = std::max(1, clip.beats_per_move);
    long first_of_move = 0;
    {
      const auto lab = std::upper_bound(clip.poses.begin(), clip.poses.end(), t,
                                        [](Seconds x, const dance::MotionClip::Label& l) { return x < l.from_s; });
      if (lab != clip.poses.begin()) {
        const Seconds from = std::prev(lab)->from_s;
        first_of_move = long(std::lower_bound(beats.begin(), beats.end(), from - 1e-3) - beats.begin());
      }
    }
    const long in_move = last >= first_of_move ? (last - first_of_move) % per_move : -1;
    const int s = std::max(6, h / 16), gap = std::max(3, s / 3);
    const int x0 = w - per_move * (s + gap) - gap, y0 = bar + gap;
    for (int k = 0; k < per_move; ++k) {
      const int grow = (k == in_move) ? int(0.25 * s * flash) : 0;
      const int x = x0 + k * (s + gap) - grow / 2, y = y0 - grow / 2;
      if (k == in_move)
        off.box(x, y, s + grow, s + grow, 1.0f, 0.78f, 0.15f, float(0.55 + 0.45 * flash));
      else
        off.box(x, y, s, s, 0.85f, 0.85f, 0.9f, 0.25f);
    }
  }
  if (cfg.captions) {
    const std::string& pose = dance::pose_at(clip, t);
    char bpm[32];
    std::snprintf(bpm, sizeof bpm, "%.1f BPM", clip.bpm);
    const std::string shown = pose.empty() ? std::string("-") : pose;
    const std::string tempo = clip.bpm > 0 ? bpm : "-";
    if (h >= 400) {
      off.text("pose\ntempo\ntime", shown + "\n" + tempo + "\n" + clock_text(t), mjGRID_TOPLEFT);
      off.text(cfg.title.empty() ? "robodance" : cfg.title, "", mjGRID_TOPRIGHT);
    } else {  // a small frame: one compact line
      off.text(shown + "  " + tempo, "", mjGRID_TOPLEFT, false);
    }
  }
}

std::string fps_text(double fps) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", fps);
  return buf;
}

void check_config(const dance::VideoConfig& cfg) {
  if (cfg.width < 16 || cfg.height < 16 || cfg.width % 2 || cfg.height % 2 || cfg.width > 8192 || cfg.height > 8192)
    throw Error(kWhat, "frame size " + std::to_string(cfg.width) + "x" + std::to_string(cfg.height) +
                           " must be even and within 16..8192");
  if (!(cfg.fps > 0.0 && cfg.fps <= 240.0)) throw Error(kWhat, "fps must be within (0, 240]");
}

}  // namespace

void set_arm_qpos(const robot::MujocoBackend& sim, const robot::JointVector& q, std::vector<double>& qpos) {
  const mjModel* m = sim.mj_model();
  qpos.assign(m->qpos0, m->qpos0 + m->nq);
  const auto& adr = sim.qpos_address();
  for (int i = 0; i < q.size() && i < int(adr.size()); ++i) qpos[std::size_t(adr[std::size_t(i)])] = q[i];
}

CameraPose clip_camera(const robot::MujocoBackend& sim, const dance::MotionClip& clip, double aspect) {
  std::vector<robot::JointVector> qs;
  const std::size_t step = std::max<std::size_t>(1, clip.motion.size() / 400);
  for (std::size_t k = 0; k < clip.motion.size(); k += step) qs.push_back(clip.motion[k].q);
  if (!clip.motion.empty()) qs.push_back(clip.motion.back().q);
  return framing_camera(sim, qs, aspect);
}

void draw_frame(Offscreen& off, FrameContext& fc, Seconds t_s, std::vector<unsigned char>& rgb) {
  set_arm_qpos(*fc.sim, dance::joints_at(*fc.clip, t_s), fc.qpos);
  off.draw_scene(fc.qpos, fc.camera);
  draw_overlays(off, *fc.clip, *fc.cfg, t_s);
  off.read_rgb(rgb);
}

}  // namespace robodance::render

namespace robodance::dance {

void render_video(const robot::MujocoBackend& sim, const MotionClip& clip, const std::string& audio_path,
                  const std::string& mp4_path, const VideoConfig& cfg, const VideoProgress& progress) {
  render::check_config(cfg);
  if (clip.motion.empty()) throw Error(render::kWhat, "the clip has no recorded motion");
  if (!audio_path.empty() && !std::filesystem::is_regular_file(audio_path))
    throw Error(audio_path, "no such audio file");
  const Seconds duration = clip.duration_s > 0.0 ? clip.duration_s : clip.motion.back().t_s;
  const long frames = std::max(1L, std::lround(duration * cfg.fps));

  util::AtomicFile out(mp4_path);  // an unwritable target fails here, before any work
  render::Offscreen off(sim.mj_model(), cfg.width, cfg.height);
  render::FrameContext fc{&sim, &clip, &cfg, render::clip_camera(sim, clip, double(cfg.width) / cfg.height), {}};

  std::vector<std::string> args{"-hide_banner", "-loglevel", "error", "-nostdin", "-y",
                                "-f", "rawvideo", "-pix_fmt", "rgb24",
                                "-s", std::to_string(cfg.width) + "x" + std::to_string(cfg.height),
                                "-framerate", render::fps_text(cfg.fps), "-i", "pipe:0"};
  if (!audio_path.empty()) args.insert(args.end(), {"-i", audio_path});
  args.insert(args.end(), {"-map", "0:v:0"});
  if (!audio_path.empty()) args.insert(args.end(), {"-map", "1:a:0"});
  args.insert(args.end(), {"-c:v", "libx264", "-preset", cfg.x264_preset, "-crf", std::to_string(cfg.crf),
                           "-pix_fmt", "yuv420p", "-r", render::fps_text(cfg.fps)});
  if (!audio_path.empty())
    args.insert(args.end(), {"-c:a", "aac", "-b:a", std::to_string(cfg.audio_bitrate_kbps) + "k", "-shortest"});
  args.insert(args.end(), {"-movflags", "+faststart", "-f", "mp4", out.temp_path().string()});
  render::FfmpegPipe ffmpeg(cfg.ffmpeg, args);

  std::vector<unsigned char> rgb;
  for (long k = 0; k < frames; ++k) {
    render::draw_frame(off, fc, double(k) / cfg.fps, rgb);
    ffmpeg.write(rgb.data(), rgb.size());
    if (progress) progress(double(k + 1) / double(frames));
  }
  ffmpeg.finish();
  out.commit();
}

void render_poster(const robot::MujocoBackend& sim, const MotionClip& clip, Seconds t_s, const std::string& png_path,
                   const VideoConfig& cfg) {
  render::check_config(cfg);
  if (clip.motion.empty()) throw Error(render::kWhat, "the clip has no recorded motion");
  util::AtomicFile probe(png_path);  // fail on an unwritable target before rendering
  render::Offscreen off(sim.mj_model(), cfg.width, cfg.height);
  render::FrameContext fc{&sim, &clip, &cfg, render::clip_camera(sim, clip, double(cfg.width) / cfg.height), {}};
  render::RgbImage img{cfg.width, cfg.height, {}};
  render::draw_frame(off, fc, t_s, img.rgb);
  render::write_png(img, {}, png_path);
}

}  // namespace robodance::dance
