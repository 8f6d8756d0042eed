#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "robodance/error.hpp"
#include "robodance/robot/kinematics.hpp"
#include "robodance/robot/model.hpp"
#include "support/test_support.hpp"

namespace robodance::robot {
namespace {

// Two 2-joint arms on a box. The left arm: a fixed mount 0.2 m to the left, a
// yaw joint 0.1 m up, a 0.3 m link, a pitch joint (velocity 0: not given), and a
// 0.25 m link ending at a fixed tip. The right arm mirrors it with a
// continuous yaw joint (axis given unnormalised).
const char* kTinyUrdf = R"(<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="l_mount"/>
  <link name="l_link1"><inertial><mass value="1.5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="l_link2"><inertial><mass value="0.5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="l_tip"><inertial><mass value="0.25"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="r_mount"/>
  <link name="r_link1"/>
  <link name="r_link2"/>
  <link name="r_tip"/>
  <joint name="l_mount_joint" type="fixed"><parent link="base"/><child link="l_mount"/><origin xyz="0 0.2 0" rpy="0 0 0"/></joint>
  <joint name="l_yaw" type="revolute"><parent link="l_mount"/><child link="l_link1"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1.2" velocity="2" effort="10"/></joint>
  <joint name="l_pitch" type="revolute"><parent link="l_link1"/><child link="l_link2"/><origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="0" effort="5"/></joint>
  <joint name="l_tip_joint" type="fixed"><parent link="l_link2"/><child link="l_tip"/><origin xyz="0.25 0 0" rpy="0 0 0"/></joint>
  <joint name="r_mount_joint" type="fixed"><parent link="base"/><child link="r_mount"/><origin xyz="0 -0.2 0" rpy="0 0 0"/></joint>
  <joint name="r_yaw" type="continuous"><parent link="r_mount"/><child link="r_link1"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 2"/></joint>
  <joint name="r_pitch" type="revolute"><parent link="r_link1"/><child link="r_link2"/><origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="3" effort="5"/></joint>
  <joint name="r_tip_joint" type="fixed"><parent link="r_link2"/><child link="r_tip"/><origin xyz="0.25 0 0" rpy="0 0 0"/></joint>
</robot>
)";

const UrdfArms kTinyArms{"base", "l_tip", "r_tip"};

std::string write(const test::TempDir& dir, const std::string& text, const std::string& name = "robot.urdf") {
  const std::string path = dir.file(name);
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& path, const UrdfArms& arms) {
  try {
    load_urdf(path, arms);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(LoadUrdf, TinyTwoArmRobot) {
  test::TempDir dir;
  const Model m = load_urdf(write(dir, kTinyUrdf), kTinyArms);
  EXPECT_EQ(m.name, "tiny");
  ASSERT_EQ(m.nq(), 4);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"l_yaw", "l_pitch", "r_yaw", "r_pitch"}));
  EXPECT_DOUBLE_EQ(m.limits(0).lower, -1.0);
  EXPECT_DOUBLE_EQ(m.limits(0).upper, 1.2);
  EXPECT_DOUBLE_EQ(m.limits(0).velocity, 2.0);
  EXPECT_DOUBLE_EQ(m.limits(0).effort, 10.0);
  EXPECT_DOUBLE_EQ(m.limits(1).velocity, kTinyArms.default_velocity_rad_s);  // 0: not given
  EXPECT_DOUBLE_EQ(m.limits(1).acceleration, kTinyArms.acceleration_rad_s2);
  EXPECT_DOUBLE_EQ(m.limits(2).lower, -std::numbers::pi);  // continuous
  EXPECT_DOUBLE_EQ(m.limits(2).upper, std::numbers::pi);
  EXPECT_DOUBLE_EQ(m.joint(2).axis.norm(), 1.0);
  EXPECT_DOUBLE_EQ(m.joint(0).link_mass, 1.5);
  EXPECT_DOUBLE_EQ(m.joint(1).link_mass, 0.75);  // the fixed tip link folds into the last link
  EXPECT_TRUE(m.body.empty());

  // Forward kinematics, by hand.
  auto tip = [&](double a, double b, Arm arm) {
    JointVector q = JointVector::Zero(4);
    q[m.arm_offset(arm)] = a;
    q[m.arm_offset(arm) + 1] = b;
    return gripper_position(m, q, arm);
  };
  EXPECT_LT((tip(0, 0, Arm::left) - Eigen::Vector3d(0.55, 0.2, 0.1)).norm(), 1e-12);
  EXPECT_LT((tip(std::numbers::pi / 2, 0, Arm::left) - Eigen::Vector3d(0, 0.75, 0.1)).norm(), 1e-12);
  // Pitch about +y turns +x towards -z.
  EXPECT_LT((tip(0, std::numbers::pi / 2, Arm::left) - Eigen::Vector3d(0.3, 0.2, -0.15)).norm(), 1e-12);
  EXPECT_LT((tip(-std::numbers::pi / 2, 0, Arm::right) - Eigen::Vector3d(0, -0.75, 0.1)).norm(), 1e-12);

  // One capsule per link, along the bone to the next joint / the tip.
  ASSERT_EQ(m.joint(0).link_geometry.size(), 1u);
  EXPECT_LT((m.joint(0).link_geometry[0].b - Eigen::Vector3d(0.3, 0, 0)).norm(), 1e-12);
  EXPECT_LT((m.joint(1).link_geometry[0].b - Eigen::Vector3d(0.25, 0, 0)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(m.joint(1).link_geometry[0].radius, kTinyArms.capsule_radius_m);
}

TEST(LoadUrdf, PrismaticJointIsAClearError) {
  test::TempDir dir;
  std::string text = kTinyUrdf;
  const std::string from = R"(<joint name="l_pitch" type="revolute">)";
  text.replace(text.find(from), from.size(), R"(<joint name="l_pitch" type="prismatic">)");
  const std::string path = write(dir, text);
  EXPECT_EQ(error_of(path, kTinyArms),
            path + ": joint 'l_pitch' is prismatic: only revolute, continuous and fixed joints are supported");
}

TEST(LoadUrdf, MalformedUrdfNamesTheFile) {
  test::TempDir dir;
  const std::string path = write(dir, "<robot name=\"broken\"><link name=\"base\"></robot>");
  const std::string msg = error_of(path, kTinyArms);
  EXPECT_EQ(msg.rfind(path + ": not a valid URDF (urdfdom: ", 0), 0u) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  // urdfdom's own reason comes along: here a joint limit without a velocity.
  std::string text = kTinyUrdf;
  const std::string from = R"(velocity="2" )";
  text.replace(text.find(from), from.size(), "");
  const std::string no_velocity = write(dir, text, "no_velocity.urdf");
  EXPECT_EQ(error_of(no_velocity, kTinyArms), no_velocity + ": not a valid URDF (urdfdom: joint limit: no velocity)");
  EXPECT_EQ(error_of(dir.file("absent.urdf"), kTinyArms), dir.file("absent.urdf") + ": cannot open the URDF file (No such file or directory)");
}

TEST(LoadUrdf, UnknownOrUnrelatedLinks) {
  test::TempDir dir;
  const std::string path = write(dir, kTinyUrdf);
  EXPECT_EQ(error_of(path, UrdfArms{"base", "l_hand", "r_tip"}), path + ": no link named 'l_hand' (an arm's tip)");
  EXPECT_EQ(error_of(path, UrdfArms{"torso", "l_tip", "r_tip"}), path + ": no link named 'torso' (the base)");
  EXPECT_EQ(error_of(path, UrdfArms{"l_mount", "l_tip", "r_tip"}), path + ": link 'r_tip' is not below link 'l_mount'");
  EXPECT_EQ(error_of(path, UrdfArms{"base", "l_mount", "r_tip"}),
            path + ": no revolute joint between 'base' and 'l_mount'");
}

TEST(LoadUrdf, ReferenceBaxterGivesTheSameModelAsBaxter) {
  ROBODANCE_REQUIRE_SHARED("robots/baxter_description");
  const std::string path = (shared_path_ / "urdf" / "baxter.urdf").string();
  // The URDF's *_gripper frames are our gripper point; *_hand is 25 mm short of it.
  const Model u = load_urdf(path, UrdfArms{"base", "left_gripper", "right_gripper"});
  const Model b = baxter();
  ASSERT_EQ(u.joint_names(), b.joint_names());
  for (int i = 0; i < b.nq(); ++i) {
    EXPECT_NEAR(u.limits(i).lower, b.limits(i).lower, 1e-9) << b.joint(i).name;
    EXPECT_NEAR(u.limits(i).upper, b.limits(i).upper, 1e-9) << b.joint(i).name;
    EXPECT_DOUBLE_EQ(u.limits(i).velocity, b.limits(i).velocity) << b.joint(i).name;
    // The URDF's hand and gripper links (fixed, after w2) add 0.19 kg to the w2 link.
    if (i % 7 != 6) {
      EXPECT_NEAR(u.joint(i).link_mass, b.joint(i).link_mass, 0.02) << b.joint(i).name;
    }
  }
  std::mt19937 rng(17);
  for (int trial = 0; trial < 50; ++trial) {
    JointVector q(b.nq());
    for (int i = 0; i < b.nq(); ++i)
      q[i] = std::uniform_real_distribution<double>(b.limits(i).lower, b.limits(i).upper)(rng);
    for (Arm arm : {Arm::left, Arm::right}) {
      const auto fu = arm_link_placements(u, q, arm), fb = arm_link_placements(b, q, arm);
      ASSERT_EQ(fu.size(), fb.size());
      for (std::size_t k = 0; k < fb.size(); ++k) {
        EXPECT_LT((fu[k].translation() - fb[k].translation()).norm(), 1e-6) << "frame " << k;
        EXPECT_LT((fu[k].linear() - fb[k].linear()).norm(), 1e-6) << "frame " << k;
      }
    }
  }
  const Model hands = load_urdf(path, UrdfArms{"base", "left_hand", "right_hand"});
  EXPECT_NEAR(hands.arms[0].tool.translation().z(), 0.11355, 1e-12);
}

// The visuals land on the link they move with, in its frame (fixed joints
// folded in), and the rest (pedestal, torso, head) in the base frame.
TEST(UrdfTest, VisualsAreOnTheLinksTheyMoveWith) {
  const std::string urdf = std::string(ROBODANCE_SOURCE_DIR) + "/tests/fixtures/toy_robot/urdf/toy.urdf";
  const Model m = load_urdf(urdf, {"base", "left_hand", "right_hand"});
  ASSERT_EQ(m.arms[0].joints.size(), 3u);
  // Body: the pedestal mesh at the base, the torso box 0.7 + 0.25 m up, the head sphere and screen.
  ASSERT_EQ(m.body_visuals.size(), 4u);
  int meshes = 0;
  for (const Visual& v : m.body_visuals) {
    if (v.link == "torso") {
      EXPECT_EQ(v.shape, Visual::Shape::box);
      EXPECT_NEAR((v.pose.translation() - Eigen::Vector3d(0, 0, 0.95)).norm(), 0.0, 1e-12);
      EXPECT_NEAR((v.size - Eigen::Vector3d(0.25, 0.4, 0.5)).norm(), 0.0, 1e-12);
    }
    if (v.shape == Visual::Shape::mesh) {
      ++meshes;
      EXPECT_TRUE(std::filesystem::path(v.mesh).is_absolute()) << v.mesh;  // package:// resolved
      EXPECT_TRUE(std::filesystem::exists(v.mesh)) << v.mesh;
    }
  }
  EXPECT_EQ(meshes, 1);
  // The elbow's link: the forearm cylinder 0.14 m down and the hand box past the fixed wrist.
  const std::vector<Visual>& forearm = m.arms[0].joints[2].link_visuals;
  ASSERT_EQ(forearm.size(), 2u);
  EXPECT_NEAR(forearm[0].pose.translation().z() + forearm[1].pose.translation().z(), -0.14 - 0.3, 1e-12);
  const Visual& upper = m.arms[1].joints[1].link_visuals.at(0);
  EXPECT_EQ(upper.shape, Visual::Shape::mesh);
  EXPECT_NEAR(upper.rgba[2], 0.7f, 1e-6);  // the URDF's "blue" material, by name
  EXPECT_TRUE(m.arms[1].joints[1].link_visuals.at(0).pose.isApprox(Eigen::Isometry3d::Identity()));
}

}  // namespace
}  // namespace robodance::robot
