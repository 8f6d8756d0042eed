// The robot in a rendered frame, by pixels: what differs from the same view
// without the robot (the floor and the sky alone), and where a 3-D point of
// the scene lands in the picture. Thresholds, never exact Mesa colours.
#pragma once
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "image.hpp"
#include "offscreen.hpp"
#include "robodance/robot_mujoco/mujoco_model.hpp"

namespace robodance::test {

struct Silhouette {
  int width = 0, height = 0;
  std::vector<unsigned char> mask;  ///< 1 where the robot is (width * height, top row first)
  long pixels = 0;
  int top = -1, bottom = -1, left = -1, right = -1;  ///< bounding box [px], -1 if empty

  bool at(int x, int y) const {
    return x >= 0 && y >= 0 && x < width && y < height && mask[std::size_t(y) * std::size_t(width) + std::size_t(x)];
  }
  /// Any robot pixel within `r` px of (x, y).
  bool near(double x, double y, int r) const {
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (at(int(std::lround(x)) + dx, int(std::lround(y)) + dy)) return true;
    return false;
  }
  double height_fraction() const { return pixels ? double(bottom - top + 1) / height : 0.0; }
  /// Inside the frame with `margin` px free on every side.
  bool inside(int margin) const {
    return pixels && top >= margin && left >= margin && bottom < height - margin && right < width - margin;
  }
};

/// Pixels whose colour differs from `background` by more than `threshold`
/// (sum over R, G, B).
inline Silhouette silhouette(const std::vector<unsigned char>& frame, const std::vector<unsigned char>& background,
                             int width, int height, int threshold = 36) {
  Silhouette s;
  s.width = width;
  s.height = height;
  s.mask.assign(std::size_t(width) * std::size_t(height), 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(width) + std::size_t(x);
      const int d = std::abs(int(frame[3 * i]) - int(background[3 * i])) +
                    std::abs(int(frame[3 * i + 1]) - int(background[3 * i + 1])) +
                    std::abs(int(frame[3 * i + 2]) - int(background[3 * i + 2]));
      if (d <= threshold) continue;
      s.mask[i] = 1;
      ++s.pixels;
      if (s.top < 0) s.top = y;
      s.bottom = y;
      s.left = s.left < 0 ? x : std::min(s.left, x);
      s.right = std::max(s.right, x);
    }
  return s;
}

/// The robot of `sim` at arm configuration q seen from `cam` (no shadows, so
/// the silhouette is the robot's alone) and the same view without the robot.
/// `off` renders sim's model (its groups and shadows are set here).
inline Silhouette robot_silhouette(render::Offscreen& off, const robot::MujocoBackend& sim,
                                   const robot::JointVector& q, const render::CameraPose& cam,
                                   std::vector<unsigned char>* frame_out = nullptr) {
  const int width = off.width(), height = off.height();
  off.scene().flags[mjRND_SHADOW] = 0;
  off.options().geomgroup[robot::kCapsuleGroup] = 1;
  off.options().geomgroup[robot::kVisualGroup] = 1;
  std::vector<double> qpos;
  render::set_arm_qpos(sim, q, qpos);
  std::vector<unsigned char> frame, background;
  off.draw_scene(qpos, cam);
  off.read_rgb(frame);
  off.options().geomgroup[robot::kCapsuleGroup] = 0;
  off.options().geomgroup[robot::kVisualGroup] = 0;
  off.draw_scene(qpos, cam);
  off.read_rgb(background);
  if (frame_out) *frame_out = frame;
  return silhouette(frame, background, width, height);
}

/// Where the world point p lands in the picture (x right, y down, pixels) for
/// MuJoCo's free camera `cam` (its fovy: the model's vis.global.fovy).
inline Eigen::Vector2d project(const render::CameraPose& cam, const Eigen::Vector3d& p, int width, int height,
                               double fovy_deg = 45.0) {
  const double az = cam.azimuth_deg * std::numbers::pi / 180.0, el = cam.elevation_deg * std::numbers::pi / 180.0;
  const Eigen::Vector3d forward(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Eigen::Vector3d up(-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el));
  const Eigen::Vector3d right = forward.cross(up);
  const Eigen::Vector3d eye = Eigen::Vector3d(cam.lookat[0], cam.lookat[1], cam.lookat[2]) - cam.distance_m * forward;
  const Eigen::Vector3d v = p - eye;
  const double t = std::tan(0.5 * fovy_deg * std::numbers::pi / 180.0);
  const double x = right.dot(v) / forward.dot(v) / (t * double(width) / height);
  const double y = up.dot(v) / forward.dot(v) / t;
  return {0.5 * (x + 1.0) * width, 0.5 * (1.0 - y) * height};
}

}  // namespace robodance::test
