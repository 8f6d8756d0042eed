// RGB images out of the renderer: to PNG through cairo (atomically), and
// the per-frame overlays of a dance video.
#pragma once
#include <string>
#include <vector>

#include "offscreen.hpp"
#include "robodance/render/video.hpp"

namespace robodance::render {

/// An RGB image, rows top first.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  ///< width * height * 3
};

/// One caption drawn on an image before it is saved.
struct Caption {
  std::string text;
  double x = 0, y = 0;     ///< [px] centre of the text's baseline
  double size_px = 16;
  bool bold = false;
};

/// Writes `image` with `captions` (dark text) as a PNG, temp file + rename.
void write_png(const RgbImage& image, const std::vector<Caption>& captions, const std::string& png_path);

/// Everything needed to draw frames of one clip.
struct FrameContext {
  const robot::MujocoBackend* sim = nullptr;
  const dance::MotionClip* clip = nullptr;
  const dance::VideoConfig* cfg = nullptr;
  CameraPose camera;
  std::vector<double> qpos;  ///< scratch: the model's qpos0 with the arms set per frame
};

/// A camera for the clip: framing every sampled configuration of its motion.
CameraPose clip_camera(const robot::MujocoBackend& sim, const dance::MotionClip& clip, double aspect);
/// Draws the frame at t_s (scene + overlays) into `off` and reads it into `rgb`.
void draw_frame(Offscreen& off, FrameContext& fc, Seconds t_s, std::vector<unsigned char>& rgb);
/// The MuJoCo qpos for the Model joints q (the other joints at qpos0).
void set_arm_qpos(const robot::MujocoBackend& sim, const robot::JointVector& q, std::vector<double>& qpos);

}  // namespace robodance::render
