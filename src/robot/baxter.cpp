// Baxter from Rethink Robotics' kinematic facts (baxter_description 1.2.0),
// written out here so the project needs no URDF to run.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "robodance/robot/kinematics.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::robot {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;

struct JointRow {
  const char* suffix;
  double x, y, z;           // origin in the parent link [m]
  double roll, pitch, yaw;  // origin rotation [rad]
  double lower, upper;      // [rad]
  double velocity;          // [rad/s]
  double acceleration;      // [rad/s^2] see baxter() in model.hpp
  double effort;            // [N m]
  double mass;              // of the child link [kg]
};

// The same for both arms; only the mount differs.
constexpr JointRow kArm[] = {
    {"s0", 0.055695, 0, 0.011038, 0, 0, 0, -1.70167993878, 1.70167993878, 1.5, 5.0, 50, 5.70},
    {"s1", 0.069, 0, 0.27035, -kHalfPi, 0, 0, -2.147, 1.047, 1.5, 5.0, 100, 3.23},
    {"e0", 0.102, 0, 0, kHalfPi, 0, kHalfPi, -3.05417993878, 3.05417993878, 1.5, 5.0, 50, 4.31},
    {"e1", 0.069, 0, 0.26242, -kHalfPi, -kHalfPi, 0, -0.05, 2.618, 1.5, 5.0, 50, 2.07},
    {"w0", 0.10359, 0, 0, kHalfPi, 0, kHalfPi, -3.059, 3.059, 4.0, 12.5, 15, 2.25},
    {"w1", 0.01, 0, 0.2707, -kHalfPi, -kHalfPi, 0, -1.57079632679, 2.094, 4.0, 12.5, 15, 1.61},
    {"w2", 0.115975, 0, 0, kHalfPi, 0, kHalfPi, -3.059, 3.059, 4.0, 12.5, 15, 0.35},
};

// Gripper point past w2 along its axis: URDF hand (0.11355) + endpoint (0.025).
constexpr double kGripperOffset_m = 0.13855;

Capsule cap(double ax, double ay, double az, double bx, double by, double bz, double r) {
  return Capsule{Eigen::Vector3d(ax, ay, az), Eigen::Vector3d(bx, by, bz), r};
}

// Capsules in each link's frame, fitted to the STL meshes of baxter_description
// (segments along the link's bulk, radius about the 90th percentile of the mesh
// vertices' distance to them; the sharp corners of the housings stick out a few mm).
std::vector<Capsule> link_capsules(int i) {
  switch (i) {
    case 0:  // upper shoulder: the column, the s1 housing across it, the mount ears
      return {cap(0, 0, 0.05, 0, 0, 0.24, 0.09), cap(0.10, -0.07, 0.29, 0.10, 0.07, 0.29, 0.08),
              cap(0.05, -0.10, 0.12, 0.05, 0.10, 0.12, 0.04)};
    case 1:  // lower shoulder: a block around the s1 axis
      return {cap(-0.01, 0, -0.03, -0.01, 0, 0.03, 0.09), cap(0.07, 0, -0.03, 0.07, 0, 0.03, 0.08)};
    case 2:  // upper elbow: the upper arm and the e1 housing at its end
      return {cap(0, 0, 0.04, 0, 0, 0.20, 0.08), cap(-0.03, 0, 0.262, 0.07, 0, 0.262, 0.075)};
    case 3:  // lower elbow: a block around the e1 axis
      return {cap(-0.015, 0, -0.025, -0.015, 0, 0.025, 0.085), cap(0.045, 0, -0.025, 0.045, 0, 0.025, 0.08)};
    case 4:  // upper forearm, narrowing towards w1
      return {cap(0, 0, 0.02, 0, 0, 0.16, 0.08), cap(0, 0, 0.16, 0.01, 0, 0.29, 0.07)};
    case 5:  // lower forearm: the w1 housing and the stub to w2
      return {cap(0, 0, -0.02, 0, 0, 0.02, 0.08), cap(0.05, 0, 0, 0.11, 0, 0, 0.075)};
    default:  // wrist, hand and a short gripper, to just past the gripper point
      return {cap(0, 0, 0.08, 0, 0, 0.16, 0.06)};
  }
}

// Looks, from baxter_description's URDF: each link's mesh (data/baxter_meshes/,
// the URDF's STL meshes simplified) in the link's frame, and its colour.
constexpr std::array<float, 4> kDarkRed{0.5f, 0.1f, 0.1f, 1.0f};     // the URDF's "darkred" housings
constexpr std::array<float, 4> kBlack{0.1f, 0.1f, 0.1f, 1.0f};       // the wrist ("lightgrey" .1 .1 .1)
constexpr std::array<float, 4> kDarkGray{0.2f, 0.2f, 0.2f, 1.0f};    // head, pedestal, sonar ring
constexpr std::array<float, 4> kTorsoGray{0.26f, 0.26f, 0.28f, 1.0f}; // the torso (its Collada colours)
constexpr std::array<float, 4> kScreen{0.85f, 0.72f, 0.35f, 1.0f};    // the face screen, lit
constexpr std::array<float, 4> kEyes{0.08f, 0.08f, 0.1f, 1.0f};

Visual mesh_visual(const char* file, std::array<float, 4> rgba, const char* link,
                   const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  Visual v;
  v.shape = Visual::Shape::mesh;
  v.mesh = file;
  v.pose = pose;
  v.rgba = rgba;
  v.link = link;
  return v;
}

Visual box_visual(const Eigen::Vector3d& sides, const Eigen::Isometry3d& pose, std::array<float, 4> rgba,
                  const char* link) {
  Visual v;
  v.shape = Visual::Shape::box;
  v.size = sides;
  v.pose = pose;
  v.rgba = rgba;
  v.link = link;
  return v;
}

std::vector<Visual> link_visuals(int i) {
  switch (i) {
    case 0: return {mesh_visual("S0.stl", kDarkRed, "upper_shoulder")};
    case 1: return {mesh_visual("S1.stl", kDarkRed, "lower_shoulder")};
    case 2: return {mesh_visual("E0.stl", kDarkRed, "upper_elbow")};
    case 3: return {mesh_visual("E1.stl", kDarkRed, "lower_elbow")};
    case 4: return {mesh_visual("W0.stl", kDarkRed, "upper_forearm")};
    case 5: return {mesh_visual("W1.stl", kDarkRed, "lower_forearm")};
    default: {
      // The wrist, and the gripper base on the hand (0.11355 m along w2's axis).
      const Eigen::Isometry3d gripper_base = xyz_rpy(Eigen::Vector3d(0, 0, 0.11355 - 0.02), Eigen::Vector3d::Zero());
      return {mesh_visual("W2.stl", kBlack, "wrist"),
              box_visual(Eigen::Vector3d(0.025, 0.075, 0.035), gripper_base, kDarkRed, "gripper_base")};
    }
  }
}

std::vector<Visual> body_visuals() {
  const Eigen::Isometry3d head = xyz_rpy(Eigen::Vector3d(0.06, 0, 0.686), Eigen::Vector3d::Zero());  // head_pan at 0
  const Eigen::Isometry3d screen = head * xyz_rpy(Eigen::Vector3d(0.1227, 0, 0), Eigen::Vector3d(1.75057, 0, kHalfPi));
  const Eigen::Isometry3d display = screen * xyz_rpy(Eigen::Vector3d(0, -0.016, 0), Eigen::Vector3d::Zero()) *
                                    xyz_rpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.2617993877991494, 0, 0));
  std::vector<Visual> v = {
      mesh_visual("base_link.stl", kTorsoGray, "torso"),
      mesh_visual("PEDESTAL.stl", kDarkGray, "pedestal"),
      mesh_visual("H0.stl", kDarkGray, "head", head * xyz_rpy(Eigen::Vector3d(0, 0, 0.00953), Eigen::Vector3d::Zero())),
      mesh_visual("H1.stl", kDarkRed, "screen",
                  screen * xyz_rpy(Eigen::Vector3d(0, -0.00953, -0.0347), Eigen::Vector3d(0, -kHalfPi, 0))),
      // The display (a flat panel 0.218 x 0.16 m) lit, with two eyes on it.
      box_visual(Eigen::Vector3d(0.218, 0.16, 0.002), display, kScreen, "display"),
      box_visual(Eigen::Vector3d(0.03, 0.045, 0.002),
                 display * xyz_rpy(Eigen::Vector3d(-0.045, 0.01, 0.0015), Eigen::Vector3d::Zero()), kEyes, "display"),
      box_visual(Eigen::Vector3d(0.03, 0.045, 0.002),
                 display * xyz_rpy(Eigen::Vector3d(0.045, 0.01, 0.0015), Eigen::Vector3d::Zero()), kEyes, "display"),
  };
  Visual sonar;
  sonar.shape = Visual::Shape::cylinder;
  sonar.size = Eigen::Vector3d(0.085, 0.01, 0);
  sonar.pose = xyz_rpy(Eigen::Vector3d(0.0947 - 0.0347, 0, 0.817 + 0.00953), Eigen::Vector3d::Zero());
  sonar.rgba = kDarkGray;
  sonar.link = "sonar_ring";
  v.push_back(sonar);
  return v;
}

std::string find_mesh_dir() {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("ROBODANCE_DATA_DIR"); env && *env) candidates.push_back(fs::path(env) / "baxter_meshes");
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "robodance" / "baxter_meshes");
#ifdef ROBODANCE_INSTALL_DATA_DIR
  candidates.push_back(fs::path(ROBODANCE_INSTALL_DATA_DIR) / "baxter_meshes");
#endif
#ifdef ROBODANCE_SOURCE_DATA_DIR
  candidates.push_back(fs::path(ROBODANCE_SOURCE_DATA_DIR) / "baxter_meshes");
#endif
  for (const fs::path& p : candidates)
    if (fs::is_regular_file(p / "base_link.stl", ec)) return p.lexically_normal().string();
  return {};
}

ArmChain make_arm(const char* side, double mount_y, double mount_yaw) {
  ArmChain arm;
  arm.mount = xyz_rpy(Eigen::Vector3d(0.024645, mount_y, 0.118588), Eigen::Vector3d(0, 0, mount_yaw));
  for (int i = 0; i < int(std::size(kArm)); ++i) {
    const JointRow& r = kArm[i];
    Joint j;
    j.name = std::string(side) + "_" + r.suffix;
    j.origin = xyz_rpy(Eigen::Vector3d(r.x, r.y, r.z), Eigen::Vector3d(r.roll, r.pitch, r.yaw));
    j.axis = Eigen::Vector3d::UnitZ();
    j.limits = JointLimits{r.lower, r.upper, r.velocity, r.acceleration, r.effort};
    j.link_geometry = link_capsules(i);
    j.link_mass = r.mass;
    j.link_visuals = link_visuals(i);
    arm.joints.push_back(std::move(j));
  }
  arm.tool = Eigen::Isometry3d::Identity();
  arm.tool.translation() = Eigen::Vector3d(0, 0, kGripperOffset_m);
  return arm;
}

}  // namespace

std::string baxter_mesh_dir() {
  static const std::string dir = find_mesh_dir();
  return dir;
}

Model baxter() {
  Model m;
  m.name = "baxter";
  m.arms[int(Arm::left)] = make_arm("left", 0.219645, 0.7854);
  m.arms[int(Arm::right)] = make_arm("right", -0.219645, -0.7854);

  // Fixed body in the base frame (= the URDF's torso frame), fitted to the
  // torso, head and pedestal meshes.
  auto add = [&m](const char* name, Capsule c) {
    m.body.push_back(c);
    m.body_names.emplace_back(name);
  };
  add("torso", cap(-0.045, -0.03, 0.05, -0.045, -0.03, 0.50, 0.17));    // 0: the chest, right half
  add("torso", cap(-0.045, 0.03, 0.05, -0.045, 0.03, 0.50, 0.17));      // 1: the chest, left half
  add("shoulder mounts", cap(-0.03, -0.20, 0.09, -0.03, 0.20, 0.09, 0.13));  // 2
  add("head", cap(0.06, 0, 0.62, 0.06, 0, 0.80, 0.08));                 // 3: pan housing and neck
  add("head screen", cap(0.165, -0.06, 0.675, 0.165, 0.06, 0.675, 0.09));  // 4
  add("pedestal", cap(0, 0, -0.60, 0, 0, -0.08, 0.19));                 // 5: the column
  add("pedestal base", cap(-0.30, -0.20, -0.75, 0.25, -0.20, -0.75, 0.17));  // 6: the feet
  add("pedestal base", cap(-0.30, 0.20, -0.75, 0.25, 0.20, -0.75, 0.17));    // 7

  // The upper and lower shoulder sit on the shoulder mount, against the chest;
  // they only turn about s0 and stay over 6 cm from the head and the pedestal
  // (sampled over the joint ranges), so no check against the body would ever tell.
  for (int link : {0, 1})
    for (int body = 0; body < int(m.body.size()); ++body) m.body_exemptions.push_back({link, body});
  m.body_visuals = body_visuals();
  m.visual_dir = baxter_mesh_dir();
  return m;
}

// The dance poses, also shipped as data/baxter_poses.txt (a test checks the two
// agree). Designed so the 420 ordered transitions spread over the tempi: with
// the planner's minimum-jerk rule (transition_time_s), 24% fit in 4 beats at
// 180 BPM (1.33 s), 62% at 113 BPM (2.12 s), 89% at 80 BPM (3.0 s), and 11%
// never (more than 3 s). The flex (upper arms rolled 2.6 rad) is reached in
// 4 beats only from the T poses (2.2 s), whose straight arms are rolled 0.8 rad
// towards it -- a roll a straight arm does not show.
// Mirrored poses flip the sign of s0, e0, w0 and w2.
PoseSet baxter_poses() {
  struct Row {
    const char* name;
    double q[14];
  };
  static constexpr Row kRows[] = {
      {"home",  // Baxter's neutral pose: upper arms a little raised, elbows bent, hands in front
       {0, -0.55, 0, 0.75, 0, 1.26, 0,
        0, -0.55, 0, 0.75, 0, 1.26, 0}},
      {"wrist_roll",  // the neutral arms with both wrists turned out: a quick hand flourish
       {0, -0.55, 0, 0.75, 1.6, 0.3, 1.5,
        0, -0.55, 0, 0.75, -1.6, 0.3, -1.5}},
      {"arms_up",  // both arms straight up, a touchdown
       {0.2, -1.45, 0, 0.1, 0, 0.3, 0,
        -0.2, -1.45, 0, 0.1, 0, 0.3, 0}},
      {"wave_left_a",  // left arm raised out to the side, hand tilted out; right arm at neutral
       {0.6, -1.1, 0, 0.6, 0, 0.9, 0,
        0, -0.55, 0, 0.75, 0, 1.26, 0}},
      {"wave_left_b",  // the same wave with the hand tilted back in (wrists only: a fast pair)
       {0.6, -1.1, 0, 0.6, 0.8, -0.9, 0.5,
        0, -0.55, 0, 0.75, 0, 1.26, 0}},
      {"wave_right_a",  // the mirror of wave_left_a
       {0, -0.55, 0, 0.75, 0, 1.26, 0,
        -0.6, -1.1, 0, 0.6, 0, 0.9, 0}},
      {"wave_right_b",  // the mirror of wave_left_b
       {0, -0.55, 0, 0.75, 0, 1.26, 0,
        -0.6, -1.1, 0, 0.6, -0.8, -0.9, -0.5}},
      {"arms_out",  // a T: both arms straight out to the sides (rolled 0.8 rad towards the flex)
       {0.78, -0.1, 0.8, 0, 0, 0, 0,
        -0.78, -0.1, -0.8, 0, 0, 0, 0}},
      {"airplane_left",  // the T banked: left arm up, right arm down
       {0.78, -0.6, 0.8, 0, 0, 0, 0,
        -0.78, 0.4, -0.8, 0, 0, 0, 0}},
      {"airplane_right",  // the T banked the other way
       {0.78, 0.4, 0.8, 0, 0, 0, 0,
        -0.78, -0.6, -0.8, 0, 0, 0, 0}},
      {"robot",  // upper arms out to the sides, forearms hanging: the robot
       {0.7, 0, 0, 1.57, 0, 0, 0,
        -0.7, 0, 0, 1.57, 0, 0, 0}},
      {"robot_twist",  // the robot with the left forearm swung forward and the hands tilted
       {0.2, 0, -1.57, 1.57, 0, 0.6, 0,
        -0.7, 0, 0, 1.57, 0, -0.6, 0}},
      {"arms_forward",  // both arms straight forward
       {-0.7, -0.1, 0, 0.05, 0, 0, 0,
        0.7, -0.1, 0, 0.05, 0, 0, 0}},
      {"clap",  // hands close together in front, not touching
       {-0.95, -0.2, 0, 0.9, 0, 0, 0,
        0.95, -0.2, 0, 0.9, 0, 0, 0}},
      {"cross_front",  // forearms crossed in front, left over right, without touching
       {-1.3, -0.45, 0, 0.5, 0, 0, 0,
        1.3, 0.5, 0, 0.4, 0, 0, 0}},
      {"left_up_right_down",  // left arm up, right arm down
       {0.3, -1.55, 0, 0.1, 0, 0, 0,
        -0.3, 0.95, 0, 0.1, 0, 0, 0}},
      {"right_up_left_down",  // right arm up, left arm down
       {-0.3, 0.95, 0, 0.1, 0, 0, 0,
        0.3, -1.55, 0, 0.1, 0, 0, 0}},
      {"disco_left",  // disco point: left arm up and out, right hand across to the left hip
       {0.7, -1.2, 0, 0, 0, 0, 0,
        1, 0.95, 0, 0.2, 0, 0, 0}},
      {"disco_right",  // disco point the other way
       {-1, 0.95, 0, 0.2, 0, 0, 0,
        -0.7, -1.2, 0, 0, 0, 0, 0}},
      {"twist_left",  // both arms swung to the left: left behind, right across the chest
       {1.5, -0.3, 0, 0.3, 0, 0, 0,
        1.2, -0.1, 0, 0.6, 0, 0, 0}},
      {"flex",  // both upper arms out, forearms raised behind the head: a flex
       {0.78, -0.3, 2.6, 1.7, 0, 0, 0,
        -0.78, -0.3, -2.6, 1.7, 0, 0, 0}},
  };
  PoseSet set;
  for (const Row& r : kRows) set.poses.push_back(Pose{r.name, Eigen::Map<const JointVector>(r.q, 14)});
  return set;
}

}  // namespace robodance::robot
