// Headless MuJoCo rendering: an OpenGL context without a display (EGL or
// OSMesa, gl_context.hpp), MuJoCo's offscreen framebuffer, a camera that frames
// the whole robot, and 2-D overlays (text, boxes) drawn with mjr_* calls.
#pragma once
#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "gl_context.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot_mujoco/mujoco_backend.hpp"
#include "robodance/robot_mujoco/mujoco_model.hpp"

namespace robodance::render {

struct CameraPose {
  double lookat[3] = {0.35, 0.0, 0.05};
  double distance_m = 3.6;
  double azimuth_deg = 155.0;   ///< MuJoCo convention: 180 looks along -x, at the robot's front
  double elevation_deg = -12.0;
};

/// A camera that shows the whole robot of `sim` in every one of
/// `configurations` (a dance's poses or its trace): aimed at the centre of the
/// box around every geom drawn (the visual meshes, or the capsules where a
/// link has none; posed with MuJoCo's kinematics), far enough for the box's
/// height and width (at `aspect` = width / height) to fit MuJoCo's 45 degree
/// view. Fixed for a whole video.
CameraPose framing_camera(const robot::MujocoBackend& sim, const std::vector<robot::JointVector>& configurations,
                          double aspect);

class Offscreen {
 public:
  /// Own copy of `m` (its offscreen buffer sized to width x height), drawn
  /// through `gl`. Throws Error("video: no OpenGL ...") when no context can be made.
  Offscreen(const mjModel* m, int width, int height, dance::GlApi gl = dance::GlApi::automatic);
  ~Offscreen();
  Offscreen(const Offscreen&) = delete;
  Offscreen& operator=(const Offscreen&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }
  const mjModel* model() const { return m_.get(); }
  const GlContext& gl() const { return *gl_; }
  /// What draw_scene shows: geom groups (mjvOption::geomgroup, see the k*Group
  /// constants of mujoco_model.hpp) and the scene's flags (mjRND_SHADOW, ...).
  mjvOption& options() { return opt_; }
  mjvScene& scene() { return scn_; }

  /// Poses the model at qpos (the mjModel's nq entries) and draws the scene.
  void draw_scene(const std::vector<double>& qpos, const CameraPose& cam);
  /// 2-D overlays, after draw_scene (origin bottom-left, pixels).
  void text(const std::string& left, const std::string& right, int gridpos, bool big = true);
  void box(int x, int y, int w, int h, float r, float g, float b, float a);
  /// The frame as RGB rows, top row first (width * height * 3 bytes).
  void read_rgb(std::vector<unsigned char>& rgb);

 private:
  int width_, height_;
  robot::MjModelPtr m_;
  robot::MjDataPtr d_;
  std::unique_ptr<GlContext> gl_;
  std::vector<unsigned char> flip_;
  mjvScene scn_;
  mjvOption opt_;
  mjrContext con_;
  bool made_ = false;
};

}  // namespace robodance::render
