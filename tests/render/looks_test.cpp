// Tests for what the renderer shows (src/render/camera.cpp, the visuals of
// src/robot_mujoco/mjcf.cpp), by pixels: the robot's silhouette (what
// differs from the same view without it) is framed with a margin and fills a
// good part of the height, the robot stands upright (its head high in the
// picture, its pedestal's foot low), Baxter's meshes are what is drawn, and a
// user's URDF is drawn from its own visuals.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <filesystem>

#include "robodance/robot/poses.hpp"
#include "robodance/robot_mujoco/mujoco_backend.hpp"
#include "silhouette.hpp"
#include "support/test_support.hpp"

namespace robodance::render {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 640, kHeight = 360;  // the quick start's video size
constexpr int kMargin = 4;                  // [px] free on every side
constexpr double kMinFill = 0.5, kMaxFill = 0.95;  // of the frame's height

std::vector<robot::JointVector> all_of(const robot::PoseSet& poses) {
  std::vector<robot::JointVector> qs;
  for (const robot::Pose& p : poses.poses) qs.push_back(p.q);
  return qs;
}

/// Framed, filling the height, upright: `head` (a world point on the head)
/// is drawn and lands in the top fifth of the silhouette, `foot` (on the
/// pedestal's foot) is drawn and lands in its bottom fifth, `torso` is drawn.
void expect_framed_and_upright(const robot::MujocoBackend& sim, const robot::PoseSet& poses,
                               const Eigen::Vector3d& head, const Eigen::Vector3d& torso, const Eigen::Vector3d& foot) {
  const CameraPose cam = framing_camera(sim, all_of(poses), double(kWidth) / kHeight);
  Offscreen off(sim.mj_model(), kWidth, kHeight);
  for (const robot::Pose& pose : poses.poses) {
    const test::Silhouette s = test::robot_silhouette(off, sim, pose.q, cam);
    SCOPED_TRACE(pose.name);
    ASSERT_GT(s.pixels, 1000);
    EXPECT_TRUE(s.inside(kMargin)) << "box " << s.left << ".." << s.right << " x " << s.top << ".." << s.bottom;
    EXPECT_GE(s.height_fraction(), kMinFill);
    EXPECT_LE(s.height_fraction(), kMaxFill);
    const Eigen::Vector2d h = test::project(cam, head, kWidth, kHeight);
    const Eigen::Vector2d t = test::project(cam, torso, kWidth, kHeight);
    const Eigen::Vector2d f = test::project(cam, foot, kWidth, kHeight);
    EXPECT_TRUE(s.near(h.x(), h.y(), 3)) << "no head at " << h.transpose();
    EXPECT_TRUE(s.near(t.x(), t.y(), 3)) << "no torso at " << t.transpose();
    EXPECT_TRUE(s.near(f.x(), f.y(), 3)) << "no pedestal at " << f.transpose();
    const double rows = s.bottom - s.top + 1;
    EXPECT_LT(h.y(), f.y());                          // the head above the foot: upright
    EXPECT_LT(f.y() - h.y(), rows + 2);               // both within the silhouette
    EXPECT_GT(f.y(), s.bottom - 0.2 * rows);          // the pedestal reaches the bottom part
    if (pose.name == poses.poses.front().name) {      // arms low: the head is the top
      EXPECT_LT(h.y(), s.top + 0.2 * rows);
    }
  }
}

robot::PoseSet some_baxter_poses() {
  const robot::PoseSet all = robot::baxter_poses();
  robot::PoseSet some;
  for (const char* name : {"home", "arms_up", "arms_out", "flex", "cross_front"})
    some.poses.push_back(all.poses[std::size_t(all.index_of(name))]);
  return some;
}

// Baxter in the base frame (= the URDF's torso frame): the head screen, the chest, the pedestal's foot.
const Eigen::Vector3d kBaxterHead(0.16, 0.0, 0.69), kBaxterTorso(0.0, 0.0, 0.3), kBaxterFoot(0.0, 0.0, -0.88);

TEST(LooksTest, BaxterIsFramedAndUpright) {
  robot::MujocoBackend sim(robot::baxter());
  expect_framed_and_upright(sim, some_baxter_poses(), kBaxterHead, kBaxterTorso, kBaxterFoot);
}

TEST(LooksTest, BaxterFromMeshesDiffersFromItsCapsules) {
  robot::MujocoConfig caps;
  caps.mjcf.visuals = false;
  robot::MujocoBackend meshes(robot::baxter()), capsules(robot::baxter(), caps);
  EXPECT_GT(meshes.mj_model()->nmesh, 0);
  EXPECT_EQ(capsules.mj_model()->nmesh, 0);
  const robot::PoseSet poses = some_baxter_poses();
  const CameraPose cam = framing_camera(meshes, all_of(poses), double(kWidth) / kHeight);
  std::vector<unsigned char> a, b;
  Offscreen off_meshes(meshes.mj_model(), kWidth, kHeight), off_capsules(capsules.mj_model(), kWidth, kHeight);
  const test::Silhouette sa = test::robot_silhouette(off_meshes, meshes, poses.poses[0].q, cam, &a);
  const test::Silhouette sb = test::robot_silhouette(off_capsules, capsules, poses.poses[0].q, cam, &b);
  long differ = 0, either = 0;
  for (std::size_t i = 0; i < sa.mask.size(); ++i) {
    differ += sa.mask[i] != sb.mask[i];
    either += sa.mask[i] || sb.mask[i];
  }
  EXPECT_GT(double(differ) / double(either), 0.1);  // other shapes, not the capsules again
  double colour = 0;
  for (std::size_t i = 0; i < a.size(); ++i) colour += std::abs(int(a[i]) - int(b[i]));
  EXPECT_GT(colour / double(a.size()), 2.0);
}

const robot::UrdfArms kToyArms{"base", "left_hand", "right_hand"};

TEST(LooksTest, ToyUrdfIsDrawnFromItsVisualsFramedAndUpright) {
  const fs::path dir = fs::path(ROBODANCE_SOURCE_DIR) / "tests/fixtures/toy_robot";
  const robot::Model model = robot::load_urdf((dir / "urdf/toy.urdf").string(), kToyArms);
  robot::MujocoBackend sim(model);
  EXPECT_EQ(sim.mj_model()->nmesh, 2);
  const robot::PoseSet poses = robot::load_poses((dir / "poses.txt").string(), model);
  // The toy's head (a sphere at 1.33 m), its torso box, its pedestal's foot.
  expect_framed_and_upright(sim, poses, {0.0, 0.0, 1.36}, {0.0, 0.0, 0.95}, {0.0, 0.0, 0.03});
}

TEST(LooksTest, ReferenceBaxterUrdfIsDrawnFromItsMeshesFramedAndUpright) {
  ROBODANCE_REQUIRE_SHARED("robots/baxter_description/urdf/baxter.urdf");
  const robot::Model model = robot::load_urdf(shared_path_.string(), {"base", "left_hand", "right_hand"});
  robot::MujocoBackend sim(model);
  EXPECT_GE(sim.mj_model()->nmesh, 11);  // torso, pedestal, head, screen and the arms' links
  const robot::PoseSet baxter = some_baxter_poses();
  robot::PoseSet poses;
  for (const robot::Pose& p : baxter.poses) poses.poses.push_back(p);  // same joints, same order
  expect_framed_and_upright(sim, poses, kBaxterHead, kBaxterTorso, kBaxterFoot);
}

}  // namespace
}  // namespace robodance::render
