/// \file model.hpp
/// The immutable description of a two-armed robot (MuJoCo's mjModel /
/// Pinocchio's Model): kinematic chains, limits, collision geometry. Nothing
/// that changes while the robot moves lives here; see State in backend.hpp.
#pragma once
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "robodance/units.hpp"

namespace robodance::robot {

enum class Arm : int { left = 0, right = 1 };
inline constexpr int kArms = 2;
inline const char* to_string(Arm a) { return a == Arm::left ? "left" : "right"; }

/// Joint positions of the whole robot [rad] (model.nq(): left arm joints, then right).
using JointVector = Eigen::VectorXd;

struct JointLimits {
  Radians lower = 0.0;
  Radians upper = 0.0;
  double velocity = 0.0;       ///< [rad/s]
  double acceleration = 0.0;   ///< [rad/s^2] the servo's documented limit (not in the URDF)
  double effort = 0.0;         ///< [N m]
};

/// A capsule: the segment a..b swept by a sphere of `radius` [m], in the frame
/// of the link it is attached to.
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// What a link looks like: drawn only, never collided with (the capsules are
/// the collision model). A mesh file (STL or OBJ: what MuJoCo 2.2 reads) or a
/// primitive, placed in the frame of the link it belongs to.
struct Visual {
  enum class Shape { mesh, box, cylinder, sphere };
  Shape shape = Shape::mesh;
  std::string mesh;     ///< mesh file: absolute, or relative to Model::visual_dir
  /// mesh: scale per axis; box: side lengths [m]; cylinder: (radius, length, -) [m]; sphere: (radius, -, -) [m]
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< link frame -> the shape's frame
  std::array<float, 4> rgba{0.5f, 0.5f, 0.5f, 1.0f};
  std::string link;     ///< the (URDF) link it came from, for messages
};

/// A revolute joint and the link that follows it.
struct Joint {
  std::string name;                                        ///< on the wire, e.g. "left_s0"
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity(); ///< parent link frame -> joint frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();          ///< in the joint frame
  JointLimits limits;
  std::vector<Capsule> link_geometry;                       ///< collision shapes of the child link
  double link_mass = 0.0;                                   ///< [kg]
  std::vector<Visual> link_visuals;                         ///< how the child link looks (empty: its capsules)
};

/// One arm: a serial chain from the robot's base frame.
struct ArmChain {
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();  ///< base -> first joint's parent frame
  std::vector<Joint> joints;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();   ///< last link -> gripper point
};

/// A link/body pair never checked for collision because the two touch by
/// construction (a shoulder and the torso it is bolted to). Applies to both arms.
struct BodyExemption {
  int link = 0;   ///< joint index within the arm (its child link)
  int body = 0;   ///< index into Model::body
};

struct Model {
  std::string name;
  std::array<ArmChain, kArms> arms;
  std::vector<Capsule> body;             ///< torso, head, pedestal: fixed, in the base frame
  std::vector<std::string> body_names;   ///< one per body capsule, for messages ("torso", "head")
  std::vector<BodyExemption> body_exemptions;
  std::vector<Visual> body_visuals;      ///< how the fixed body looks, in the base frame (empty: its capsules)
  std::string visual_dir;                ///< folder of the visuals' relative mesh names ("": none found)

  int nq() const { return int(arms[0].joints.size() + arms[1].joints.size()); }
  /// Index of the first joint of `arm` in a JointVector, and how many it has.
  int arm_offset(Arm arm) const { return arm == Arm::left ? 0 : int(arms[0].joints.size()); }
  int arm_dof(Arm arm) const { return int(arms[int(arm)].joints.size()); }
  const Joint& joint(int i) const {
    const int n0 = int(arms[0].joints.size());
    return i < n0 ? arms[0].joints[i] : arms[1].joints[i - n0];
  }
  const JointLimits& limits(int i) const { return joint(i).limits; }
  std::vector<std::string> joint_names() const;
  /// Throws robodance::Error unless q has nq() finite entries, each inside its limits
  /// (within `slack` [rad]). `what` names the caller in the message.
  void check_within_limits(const JointVector& q, const std::string& what, double slack = 1e-9) const;
};

/// Baxter as the project describes it (from the kinematic facts: origins, axes,
/// limits, velocity limits; capsules per link; torso, head and pedestal).
///
/// The gripper point (ArmChain::tool) is the URDF's `left_gripper`/`right_gripper`
/// frame: 0.13855 m along the w2 axis past the w2 joint (hand 0.11355 + the
/// gripper base's endpoint 0.025), so gripper_position() matches the SDK's
/// endpoint: (0.636, 0.831, 0.195) m for the left arm at the neutral pose.
///
/// Acceleration limits (not in the URDF): 5.0 rad/s^2 for s0..e1 and 12.5 rad/s^2
/// for the wrists. A minimum-jerk move peaks at an acceleration of 5.774*dq/T^2 =
/// 3.08 * (peak velocity) / T, so with these limits every move that respects the
/// velocity limits (1.5, 4.0 rad/s) in T >= 1.0 s (4 beats at 240 BPM) also
/// respects its acceleration limit: the velocity rule stays the one that decides.
/// 5 rad/s^2 is also what s1 can give with an outstretched arm: 100 N m minus
/// about 75 N m of gravity over roughly 5 kg m^2 (an estimate, not a datasheet value).
///
/// Collision geometry: one to three capsules per link (radius 4-9 cm), fitted to
/// the baxter_description STL meshes (each segment along the link's bulk, the
/// radius near the 90th percentile of the vertices' distance to it), and eight
/// body capsules in the base frame: the chest (two), the shoulder mounts, the
/// head's neck and screen, the pedestal column and its feet (two). The s0 and s1
/// links are exempt against the whole body: they sit on the shoulder mount, and
/// turning only about s0 they never come within 6 cm of anything else on it.
///
/// Looks: the visual meshes of baxter_description (simplified, shipped in
/// data/baxter_meshes/, see its README) per link as in the URDF, the head's
/// screen a flat coloured panel; visual_dir is baxter_mesh_dir(). Without the
/// folder the renderer draws the capsules (and warns once).
Model baxter();

/// The folder of Baxter's meshes, the first of: $ROBODANCE_DATA_DIR/baxter_meshes,
/// EXE_DIR/../share/robodance/baxter_meshes (an install), the install
/// prefix's share/robodance/baxter_meshes, the source tree's data/baxter_meshes
/// (a build tree). "" when none holds them. Looked up once per process.
std::string baxter_mesh_dir();

/// Two arms of any robot from a URDF (urdfdom): the chains from `base_link`
/// to `left_tip` and `right_tip`. Revolute and continuous joints become the
/// model's joints (continuous ones get -pi..pi); fixed joints fold into the next
/// joint's origin, or into the tool after the last joint; any other joint type
/// is an error. Limits come from the URDF; the acceleration limit, which URDF
/// cannot say, is `acceleration_rad_s2`, and a velocity limit of 0 (absent)
/// becomes `default_velocity_rad_s`. Each link gets one capsule from its joint
/// origin to the next joint's origin (the tool point for the last link) of
/// radius `capsule_radius_m`. The model has no body (torso) collision
/// geometry: only arm-vs-arm contacts are checked for it.
/// Visuals: every <visual> of the URDF (mesh, box, cylinder, sphere) with its
/// colour, on the arm link it moves with (links past fixed joints folded in,
/// the other joints at 0) or, for every other link (torso, head, pedestal), in
/// the base frame. Mesh paths (package://, file://, relative) are made
/// absolute; a Collada (.dae) mesh is replaced by an STL or OBJ twin beside it,
/// and one without a twin, or a missing file, is dropped with a one-line
/// warning (util::warn) naming the file: that link is drawn as capsules.
/// Throws Error("PATH: ...").
struct UrdfArms {
  std::string base_link;
  std::string left_tip;
  std::string right_tip;
  double capsule_radius_m = 0.05;
  double acceleration_rad_s2 = 5.0;     ///< what baxter() uses for its shoulders: see there
  double default_velocity_rad_s = 1.0;
};
Model load_urdf(const std::string& path, const UrdfArms& arms);
/// load_urdf() of a file's XML already in memory; `path` names it in errors
/// and is where relative and package:// mesh paths are looked up from.
Model parse_urdf(const std::string& xml, const std::string& path, const UrdfArms& arms);

}  // namespace robodance::robot
