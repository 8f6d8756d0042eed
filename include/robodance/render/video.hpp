/// \file video.hpp
/// The dance as a video: the robot's simulated motion (MuJoCo, rendered
/// headless through EGL or OSMesa: GlApi below), lit, from a fixed
/// camera that frames the whole robot, with the music, a flash on every beat,
/// the tempo, bar and beat, the pose now and the next one, and along the
/// bottom a strip with the music's envelope, the beats and a moving playhead
/// (what is drawn when: robodance/render/overlay.hpp). Frames go raw to an `ffmpeg` child
/// that encodes H.264 and muxes the audio as AAC into an mp4 (-shortest).
///
/// Every file is written under a temp name beside the target and renamed on
/// success: a failed render leaves no half-written video or picture.
/// Errors throw robodance::Error on one line: "video: no OpenGL ...",
/// "video: ffmpeg not found ...", "OUT.mp4: cannot write here (...)".
///
/// \example
///   robot::MujocoBackend sim(robot::baxter());
///   dance::MotionClip clip = dance::resimulate_clip(sim, chor, robot::baxter_poses());
///   dance::render_video(sim, clip, "song.wav", "dance.mp4", {}, [](double f) { ... });
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "robodance/dance/choreography.hpp"
#include "robodance/dance/clip.hpp"
#include "robodance/robot/backend.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_mujoco/mujoco_backend.hpp"
#include "robodance/units.hpp"

namespace robodance::dance {

/// The headless OpenGL that draws the frames: EGL (a GPU where there is one,
/// else Mesa's llvmpipe) or OSMesa (Mesa's software rasteriser). automatic:
/// the one this process already uses, else MUJOCO_GL=egl|osmesa if set (the
/// MuJoCo convention), else EGL, then OSMesa. A process renders through one
/// only: MuJoCo loads its OpenGL functions once.
enum class GlApi { automatic, egl, osmesa };
/// "auto", "egl" or "osmesa"; anything else throws Error naming `what`.
GlApi parse_gl_api(const std::string& name, const std::string& what = "--gl");
std::string to_string(GlApi api);

struct VideoConfig {
  int width = 1280;                 ///< [px], even (H.264 4:2:0)
  int height = 720;                 ///< [px], even
  double fps = 30.0;                ///< frames per second
  int crf = 20;                     ///< x264 quality (lower: better, bigger)
  std::string x264_preset = "veryfast";
  int audio_bitrate_kbps = 160;
  bool beat_indicator = true;       ///< flash and beat-of-the-bar boxes on every beat
  bool captions = true;             ///< pose now and next, tempo, bar and beat, time
  bool strip = true;                ///< the bottom strip: envelope, beat ticks, playhead (render/overlay.hpp)
  Seconds strip_window_s = 8.0;     ///< the strip's scrolling window [s]; <= 0: the whole track
  std::string title;                ///< shown with the captions (e.g. the song's name)
  std::string ffmpeg = "ffmpeg";    ///< program to run (looked up in PATH)
  GlApi gl = GlApi::automatic;      ///< which OpenGL draws the frames
};

/// The choreography danced again on `sim` (physics), recorded at `record_hz`:
/// from the start pose `poses.poses[start_pose]` at 0 s, every move's command
/// through the safety gate (a move the gate now refuses, or one that was
/// held, holds), for a dance made on the kinematic backend or read from a
/// JSON file. The clip's motion is the simulated one, up to the track's end
/// (Choreography::duration_s, when known). A move naming a pose not in
/// `poses` throws Error("FILE: move 3: pose 'x' is not one of ...").
MotionClip resimulate_clip(robot::MujocoBackend& sim, const Choreography& c, const robot::PoseSet& poses,
                           int start_pose = 0, double record_hz = 100.0);

/// Called after each frame with the fraction done (0..1].
using VideoProgress = std::function<void(double fraction_done)>;

/// Renders `clip` with the model of `sim` and muxes `audio_path` (any format
/// ffmpeg reads; empty: a silent video) into `mp4_path`. The clip's motion
/// must fit the model (check_motion); the video lasts render::clip_length().
void render_video(const robot::MujocoBackend& sim, const MotionClip& clip, const std::string& audio_path,
                  const std::string& mp4_path, const VideoConfig& cfg = {}, const VideoProgress& progress = {});

/// One frame of the video, at t_s, as a PNG (cfg's size, overlays included).
void render_poster(const robot::MujocoBackend& sim, const MotionClip& clip, Seconds t_s, const std::string& png_path,
                   const VideoConfig& cfg = {});

struct PoseSheetConfig {
  int tile_width = 360;             ///< [px] per pose
  int tile_height = 300;
  int columns = 0;                  ///< 0: about square
  std::string title;                ///< above the grid (empty: "N poses")
  GlApi gl = GlApi::automatic;      ///< which OpenGL draws the tiles
};

/// Every pose of `poses` in a grid, each tile rendered from the same camera
/// and named under it, as a PNG.
void render_pose_sheet(const robot::MujocoBackend& sim, const robot::PoseSet& poses, const std::string& png_path,
                       const PoseSheetConfig& cfg = {});

}  // namespace robodance::dance
