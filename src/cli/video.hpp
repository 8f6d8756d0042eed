// Videos and stills of the dance (MuJoCo's offscreen renderer), where this
// build has MuJoCo; elsewhere each call says so in one line.
#pragma once
#include <string>

#include "robodance/dance/choreography.hpp"
#include "robodance/robot/backend.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::cli {

struct VideoOptions {
  std::string video;              ///< mp4 to write (may be empty)
  std::string poster;             ///< PNG of one frame (may be empty)
  std::string size = "1280x720";  ///< WxH
  double poster_s = -1.0;         ///< time of the poster frame; < 0: the middle of the dance
  std::string gl = "auto";        ///< auto, egl or osmesa (dance::GlApi)
};

/// Adds --gl (which headless OpenGL renders: auto, egl, osmesa) to a subcommand.
CLI::Option* add_gl_option(CLI::App* cmd, std::string& gl);

/// Adds --video, --poster, --poster-time (which needs --poster), --size, --gl to a subcommand.
void add_video_options(CLI::App* cmd, VideoOptions& o);

/// In the callback of a command with add_video_options(): throws UsageError
/// when --size or --gl is given with neither --video nor --poster (nothing
/// is drawn; CLI11's needs() wants every option it names).
void check_video_usage(const CLI::App* cmd);

/// Throws when the video output is a pipe or a device (before any work).
void check_video_outputs(const VideoOptions& o);

/// Renders what `backend` did in `dance` (its recorded trace) with the music of
/// `audio_path`; `beats` (nullable), the track's, gives the bars and the local tempo.
void render_dance(const dance::Choreography& dance, robot::Backend& backend, const robot::PoseSet& poses,
                  const std::string& audio_path, const std::string& title, const VideoOptions& o,
                  const beat::Beats* beats = nullptr);

/// All poses in a grid with their names.
void render_sheet(const robot::PoseSet& poses, const std::string& png_path, const std::string& gl = "auto");

void register_render_command(CLI::App& app);

}  // namespace robodance::cli
