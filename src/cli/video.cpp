#include <CLI/CLI.hpp>

#include "video.hpp"

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>

#include "common.hpp"
#include "robodance/audio/decoder.hpp"
#include "robodance/dance/export.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/read_file.hpp"
#include "robodance/util/warning.hpp"
#ifdef ROBODANCE_HAVE_MUJOCO
#include "robodance/render/video.hpp"
#include "robodance/robot_mujoco/mujoco_backend.hpp"
#endif

namespace robodance::cli {
namespace {

// "WxH", all of it: sscanf's "%d%c%d" took 320x180junk and 320x180x2 for 320x180.
std::optional<std::pair<int, int>> parse_size(const std::string& s) {
  const std::size_t x = s.find_first_of("xX");
  if (x == std::string::npos) return std::nullopt;
  auto whole = [](std::string_view digits, int& v) {
    const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    return !digits.empty() && digits[0] != '-' && r.ec == std::errc() && r.ptr == digits.data() + digits.size();
  };
  int w = 0, h = 0;
  const std::string_view text(s);
  if (!whole(text.substr(0, x), w) || !whole(text.substr(x + 1), h)) return std::nullopt;
  if (w < 16 || h < 16 || w > 7680 || h > 4320 || w % 2 || h % 2) return std::nullopt;
  return std::pair(w, h);
}

constexpr const char* kSizeRule = "expected WxH with even sizes from 16x16 to 7680x4320";

// --size is checked as it is parsed, not when the render starts (after the
// learning and the dance).
CLI::Validator size_check() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        return parse_size(s) ? std::string() : std::string(kSizeRule) + ", got '" + s + "'";
      },
      "WxH");
}

#ifndef ROBODANCE_HAVE_MUJOCO
[[noreturn]] void no_renderer(const std::string& what) {
  throw Error(what, "this build has no MuJoCo renderer (install libmujoco-dev and libosmesa6-dev, then rebuild)");
}
#else
// The music's envelope for the video's bottom strip, read with the project's
// decoder; a file it cannot read (ffmpeg may still mux it) leaves the strip
// with the beats only.
constexpr double kEnvelopeHz = 50.0;

void render_clip(robot::MujocoBackend& sim, dance::MotionClip clip, const std::string& music,
                 const std::string& music_title, const VideoOptions& o) {
  const auto size = parse_size(o.size);
  if (!size) throw UsageError("--size", std::string(kSizeRule) + ", got '" + o.size + "'");
  const auto [w, h] = *size;
  // ffmpeg opens the music itself, so standard input ("-") goes by its file's name.
  const std::string audio_path = music == "-" && !o.video.empty() ? stdin_file() : music;
  const std::string title =
      music_title == "-" ? (audio_path == "-" ? audio::input_name(audio_path)
                                              : std::filesystem::path(audio_path).filename().string())
                         : music_title;
  if (!audio_path.empty() && clip.envelope.empty()) {
    try {
      clip.envelope = dance::audio_envelope(audio_path, kEnvelopeHz);
      clip.envelope_hz = kEnvelopeHz;
    } catch (const Error& e) {
      util::warn(std::string("video: no waveform in the strip (") + e.what() + ")");
    }
  }
  dance::VideoConfig cfg;
  cfg.width = w;
  cfg.height = h;
  cfg.title = title;
  cfg.gl = dance::parse_gl_api(o.gl);
  const double end = clip.motion.empty() ? 0.0 : clip.motion.back().t_s;
  if (!o.poster.empty() && o.poster_s > end) {
    char msg[96];
    std::snprintf(msg, sizeof msg, "%.2f s is after the end of the dance (%.2f s)", o.poster_s, end);
    throw UsageError("--poster-time", msg);
  }
  if (!o.video.empty()) {
    Progress progress("rendering", 100);
    dance::render_video(sim, clip, audio_path, o.video, cfg,
                        [&](double f) { progress.update(int(f * 100.0), "% of " + o.video); });
  }
  if (!o.poster.empty()) {
    dance::render_poster(sim, clip, o.poster_s >= 0 ? o.poster_s : end / 2.0, o.poster, cfg);
  }
}
#endif

}  // namespace

void add_video_options(CLI::App* cmd, VideoOptions& o) {
  cmd->add_option("--video", o.video, "Render the dance with its music to this MP4 (MuJoCo, offscreen)");
  auto* poster = cmd->add_option("--poster", o.poster, "Render one frame of the dance to this PNG");
  cmd->add_option("--poster-time", o.poster_s, "Time of the poster frame [s] (default: the middle)")
      ->check(real_range(0.0, 1e6))
      ->needs(poster);
  cmd->add_option("--size", o.size, "Video and poster size WxH (with --video or --poster)")
      ->check(size_check())
      ->capture_default_str();
  add_gl_option(cmd, o.gl);
}

void check_video_usage(const CLI::App* cmd) {
  if (cmd->get_option("--video")->count() > 0 || cmd->get_option("--poster")->count() > 0) return;
  for (const char* name : {"--size", "--gl"})
    if (cmd->get_option(name)->count() > 0) throw UsageError(name, "is for --video or --poster, and neither is given");
}

CLI::Option* add_gl_option(CLI::App* cmd, std::string& gl) {
  return cmd->add_option("--gl", gl,
                         "Headless OpenGL for the pictures: egl (a GPU if there is one), osmesa (software), or auto "
                         "(MUJOCO_GL if set, else egl, then osmesa)")
      ->check(CLI::IsMember({"auto", "egl", "osmesa"}))
      ->capture_default_str();
}

void check_video_outputs(const VideoOptions& o) {
  // ffmpeg's MP4 muxer seeks back to write its index, and waits for ever
  // to open a pipe nobody reads: a video goes to a file, never in place.
  if (!o.video.empty() && util::AtomicFile(o.video).direct())
    throw Error(o.video, "not a regular file: a video is written to a file (MP4 needs to seek)");
}

void render_dance(const dance::Choreography& dance, robot::Backend& backend, const robot::PoseSet& poses,
                  const std::string& audio_path, const std::string& title, const VideoOptions& o,
                  const beat::Beats* beats) {
  if (o.video.empty() && o.poster.empty()) return;
#ifdef ROBODANCE_HAVE_MUJOCO
  (void)poses;
  // The video shows the motion the backend measured, so a move that fell
  // short in simulation is seen to fall short.
  dance::MotionClip clip = dance::clip_from(dance);
  if (beats) dance::add_bars(clip, *beats);  // the tracker's bars and tempo curve
  if (auto* sim = dynamic_cast<robot::MujocoBackend*>(&backend)) {
    render_clip(*sim, std::move(clip), audio_path, title, o);
  } else {
    robot::MujocoBackend viewer(backend.model());
    render_clip(viewer, std::move(clip), audio_path, title, o);
  }
#else
  (void)dance, (void)backend, (void)poses, (void)audio_path, (void)title, (void)beats;
  no_renderer(o.video.empty() ? "--poster" : "--video");
#endif
}

void render_sheet(const robot::PoseSet& poses, const std::string& png_path, const std::string& gl) {
#ifdef ROBODANCE_HAVE_MUJOCO
  robot::MujocoBackend sim(robot::baxter());
  dance::PoseSheetConfig cfg;
  cfg.gl = dance::parse_gl_api(gl);
  dance::render_pose_sheet(sim, poses, png_path, cfg);
#else
  (void)poses, (void)gl;
  no_renderer(png_path);
#endif
}

// A session log (robodance live --log) starts with its {"session": ...} line;
// a choreography is one JSON object of another shape.
bool is_session_log(std::string_view text) {
  const std::string_view first = text.substr(0, text.find('\n'));  // a view: the text may be 256 MB
  constexpr std::string_view key = "\"session\"";
  const auto at = first.find_first_not_of(" \t{");
  return at != std::string_view::npos && first.compare(at, key.size(), key) == 0;
}

void register_render_command(CLI::App& app) {
  static std::string json, audio;
  static VideoOptions o;
  auto* r = app.add_subcommand(
      "render", "Render a choreography (from 'robodance dance -o') or a live session log ('robodance live --log') "
                "to a video");
  r->add_option("DANCE", json, "Choreography JSON, or a live session log (JSON Lines)")
      ->required()
      ->check(CLI::ExistingFile);
  r->add_option("FILE", audio, "The music it was danced to (a session log without it: a silent video)");
  r->add_option("-o,--output", o.video, "MP4 to write")->required();
  r->add_option("--poster", o.poster, "Also render one frame to this PNG");
  r->add_option("--size", o.size, "Video size WxH")->check(size_check())->capture_default_str();
  add_gl_option(r, o.gl);
  r->callback([] {
    check_outputs({json, audio}, {o.video, o.poster});
    check_video_outputs(o);
    check_read_twice(audio, "render reads the music twice (its waveform, then the video's sound)");
    // Read once: a pipe's bytes can be read only once.
    const std::string text = util::read_file(json, "choreography or session log", dance::kMaxDanceFileBytes);
    if (is_session_log(text)) {
      const dance::LiveLog log = dance::parse_live_log(text, json);
      if (log.moves.empty()) throw Error(json, "the session has no moves to show (was it run with --dance?)");
#ifdef ROBODANCE_HAVE_MUJOCO
      // The moves as the session's backend made them, drawn on the MuJoCo model.
      robot::MujocoBackend sim(robot::baxter());
      render_clip(sim, dance::motion_clip(log), audio, std::filesystem::path(json).filename().string(), o);
#else
      no_renderer(o.video);
#endif
      return;
    }
    if (audio.empty()) throw Error(json, "a choreography is rendered with its music: give its audio file after it");
    const dance::Choreography c = dance::parse_choreography(text, json);
#ifdef ROBODANCE_HAVE_MUJOCO
    robot::MujocoBackend sim(robot::baxter());
    // A physics dance with its trace is shown as it was; anything else is
    // danced again in MuJoCo so the video shows real dynamics.
    const dance::MotionClip clip = (c.backend == "mujoco" && !c.trace.empty())
                                       ? dance::clip_from(c)
                                       : dance::resimulate_clip(sim, c, robot::baxter_poses());
    render_clip(sim, clip, audio, std::filesystem::path(audio).filename().string(), o);
#else
    (void)c;
    no_renderer(o.video);
#endif
  });
}

}  // namespace robodance::cli
