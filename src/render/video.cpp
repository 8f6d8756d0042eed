#include "robodance/render/video.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ffmpeg_pipe.hpp"
#include "image.hpp"
#include "robodance/render/overlay.hpp"
#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/interrupt.hpp"

namespace robodance::render {
namespace {

const char* const kWhat = "video";

std::string clock_text(Seconds t) {
  char buf[32];
  const int m = int(t / 60.0);
  std::snprintf(buf, sizeof buf, "%d:%04.1f", m, t - 60.0 * m);
  return buf;
}

// The bottom strip (overlay.hpp): the envelope as bars (what was played
// brighter), a tick per beat (short, from the top and the bottom edges;
// downbeats across the strip, coloured), the white playhead.
void draw_strip(Offscreen& off, const dance::MotionClip& clip, const OverlayState& o, Seconds t, int strip_h) {
  const int w = off.width();
  off.box(0, 0, w, strip_h, 0.05f, 0.06f, 0.09f, 0.88f);
  const double from = o.window_from_s, span = o.window_to_s - o.window_from_s;
  if (span <= 0.0) return;
  const auto x_of = [&](Seconds s) { return int(std::lround((s - from) / span * w)); };
  const int pad = std::max(1, strip_h / 10), mid = strip_h / 2, half = mid - pad;
  off.box(0, mid, w, 1, 0.3f, 0.35f, 0.45f, 0.6f);

  const auto& env = clip.envelope;
  if (!env.empty() && clip.envelope_hz > 0.0) {
    const int step = std::max(2, w / 320), bar_w = std::max(1, step - 1);
    for (int x = 0; x < w; x += step) {
      const Seconds t0 = from + span * x / w, t1 = from + span * (x + step) / w;
      const auto i0 = long(std::floor(t0 * clip.envelope_hz)), i1 = long(std::ceil(t1 * clip.envelope_hz));
      float v = 0.0f;
      for (long i = std::max(0L, i0); i < std::min(long(env.size()), std::max(i1, i0 + 1)); ++i)
        v = std::max(v, env[std::size_t(i)]);
      const int hh = std::max(1, int(std::lround(v * half)));
      if (t0 <= t)
        off.box(x, mid - hh, bar_w, 2 * hh, 0.40f, 0.72f, 1.0f, 0.95f);
      else
        off.box(x, mid - hh, bar_w, 2 * hh, 0.30f, 0.40f, 0.55f, 0.9f);
    }
  }

  const auto& b = clip.beats_s;
  const int tick_w = std::max(1, w / 640), tick_h = std::max(2, strip_h * 3 / 10);
  for (auto it = std::lower_bound(b.begin(), b.end(), from); it != b.end() && *it <= o.window_to_s; ++it) {
    const int x = x_of(*it);
    if (bar_beat(clip, std::size_t(it - b.begin())).beat == 1) {
      off.box(x - tick_w, 0, 2 * tick_w, strip_h, 1.0f, 0.62f, 0.18f, 0.95f);
    } else {
      off.box(x - tick_w / 2, 0, tick_w, tick_h, 0.85f, 0.85f, 0.9f, 0.55f);
      off.box(x - tick_w / 2, strip_h - tick_h, tick_w, tick_h, 0.85f, 0.85f, 0.9f, 0.55f);
    }
  }
  const int head_w = std::max(2, w / 400);
  off.box(std::clamp(int(std::lround(o.playhead * w)) - head_w / 2, 0, w - head_w), 0, head_w, strip_h, 1.0f, 1.0f,
          1.0f, 1.0f);
}

void draw_overlays(Offscreen& off, const dance::MotionClip& clip, const dance::VideoConfig& cfg, Seconds t) {
  const int w = off.width(), h = off.height();
  const OverlayState o = overlay_at(clip, t, cfg.strip_window_s);
  const OverlayLayout layout = overlay_layout(w, h);
  const int strip_h = cfg.strip ? layout.strip_h : 0;
  if (cfg.strip) draw_strip(off, clip, o, t, strip_h);

  if (cfg.beat_indicator) {
    // A dark band along the top of the strip (the bottom edge without it)
    // that flashes on each beat: its lower half, the whole of it (and
    // whiter) on a downbeat...
    const int band = o.downbeat ? 2 * layout.flash_h : layout.flash_h;
    off.box(0, strip_h, w, 2 * layout.flash_h, 0.05f, 0.06f, 0.09f, 0.88f);
    if (o.flash > 0.02) {
      if (o.downbeat)
        off.box(0, strip_h, w, band, 1.0f, 0.9f, 0.55f, float(0.95 * o.flash));
      else
        off.box(0, strip_h, w, band, 1.0f, 0.78f, 0.15f, float(0.9 * o.flash));
    }
    // ...and one box per beat of the bar above it, the current one lit.
    const int per_bar = beats_per_bar(clip);
    const int s = std::max(6, h / 16), gap = std::max(3, s / 3);
    const int x0 = w - per_bar * (s + gap) - gap, y0 = strip_h + 2 * layout.flash_h + 2 * gap;
    off.box(x0 - gap, y0 - gap, per_bar * (s + gap) + gap, s + 2 * gap, 0.05f, 0.06f, 0.09f, 0.6f);
    for (int k = 0; k < per_bar; ++k) {
      const bool lit = k == o.beat - 1;
      const int grow = lit ? int(0.25 * s * o.flash) : 0;
      const int x = x0 + k * (s + gap) - grow / 2, y = y0 - grow / 2;
      if (lit)
        off.box(x, y, s + grow, s + grow, 1.0f, k == 0 ? 0.9f : 0.78f, k == 0 ? 0.55f : 0.15f,
                float(0.55 + 0.45 * o.flash));
      else
        off.box(x, y, s, s, 0.85f, 0.85f, 0.9f, k == 0 ? 0.4f : 0.25f);
    }
  }
  if (cfg.captions) {
    const std::string pose = o.pose.empty() ? std::string("-") : o.pose;
    std::string next = o.next_pose.empty() ? std::string("-") : o.next_pose;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f BPM", o.bpm);
    const std::string tempo = o.bpm > 0 ? buf : "-";
    std::snprintf(buf, sizeof buf, "bar %d beat %d", o.bar, o.beat);
    const std::string count = o.bar > 0 ? buf : "-";
    if (h >= 400) {
      if (o.beats_to_next > 0) next += " in " + std::to_string(o.beats_to_next) + (o.beats_to_next == 1 ? " beat" : " beats");
      off.text("pose\nnext\ntempo\ncount\ntime",
               pose + "\n" + next + "\n" + tempo + "\n" + count + "\n" + clock_text(t) + " / " +
                   clock_text(clip_length(clip)),
               mjGRID_TOPLEFT);
      off.text(cfg.title.empty() ? "robodance" : cfg.title, "", mjGRID_TOPRIGHT);
    } else {  // a small frame: one compact line
      std::snprintf(buf, sizeof buf, "bar %d.%d", o.bar, o.beat);
      off.text(pose + " > " + next + "  " + tempo + (o.bar > 0 ? std::string("  ") + buf : std::string()), "",
               mjGRID_TOPLEFT, false);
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
  // Angles of another robot, or past its limits, would pose it wrongly without a word.
  check_motion(clip, sim.model());
  if (!audio_path.empty() && !std::filesystem::is_regular_file(audio_path))
    throw Error(audio_path, "no such audio file");
  const Seconds duration = render::clip_length(clip);
  if (!(duration <= kMaxDanceLength_s)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "the dance lasts %.6g s, more than %.6g s (24 h): not a dance to draw", duration,
                  kMaxDanceLength_s);
    throw Error(dance::motion_name(clip.source), buf);
  }
  const long frames = std::max(1L, std::lround(duration * cfg.fps));

  // Ctrl-C from here on unwinds (the temp file goes, the old video stays).
  util::InterruptScope interrupt;
  util::AtomicFile out(mp4_path);  // an unwritable target fails here, before any work
  render::Offscreen off(sim.mj_model(), cfg.width, cfg.height, cfg.gl);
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
    util::throw_if_interrupted(mp4_path);
    render::draw_frame(off, fc, double(k) / cfg.fps, rgb);
    ffmpeg.write(rgb.data(), rgb.size());
    if (progress) progress(double(k + 1) / double(frames));
  }
  util::throw_if_interrupted(mp4_path);
  ffmpeg.finish();
  util::throw_if_interrupted(mp4_path);
  out.commit();
}

void render_poster(const robot::MujocoBackend& sim, const MotionClip& clip, Seconds t_s, const std::string& png_path,
                   const VideoConfig& cfg) {
  render::check_config(cfg);
  if (clip.motion.empty()) throw Error(render::kWhat, "the clip has no recorded motion");
  check_motion(clip, sim.model());
  util::AtomicFile probe(png_path);  // fail on an unwritable target before rendering
  render::Offscreen off(sim.mj_model(), cfg.width, cfg.height, cfg.gl);
  render::FrameContext fc{&sim, &clip, &cfg, render::clip_camera(sim, clip, double(cfg.width) / cfg.height), {}};
  render::RgbImage img{cfg.width, cfg.height, {}};
  render::draw_frame(off, fc, t_s, img.rgb);
  render::write_png(img, {}, png_path);
}

}  // namespace robodance::dance
