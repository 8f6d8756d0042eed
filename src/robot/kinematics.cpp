#include "robodance/robot/kinematics.hpp"

#include <cmath>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::robot {

Eigen::Isometry3d xyz_rpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = xyz;
  t.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

Eigen::Isometry3d joint_frame(const Eigen::Isometry3d& parent, const Joint& j, double q) {
  Eigen::Isometry3d t = parent * j.origin;
  if (j.axis == Eigen::Vector3d::UnitZ()) {
    const double c = std::cos(q), s = std::sin(q);
    auto r = t.linear();
    const Eigen::Vector3d x = r.col(0), y = r.col(1);
    r.col(0) = c * x + s * y;
    r.col(1) = c * y - s * x;
    return t;
  }
  return t * Eigen::AngleAxisd(q, j.axis);
}

void arm_link_placements(const Model& model, const JointVector& q, Arm arm, std::vector<Eigen::Isometry3d>& out) {
  util::check_size("forward kinematics", "expected", std::size_t(model.nq()), std::size_t(q.size()), "joint angles");
  const ArmChain& chain = model.arms[int(arm)];
  const int offset = model.arm_offset(arm);
  out.resize(chain.joints.size() + 1);
  Eigen::Isometry3d t = chain.mount;
  for (std::size_t i = 0; i < chain.joints.size(); ++i) {
    const Joint& j = chain.joints[i];
    t = joint_frame(t, j, q[offset + int(i)]);
    out[i] = t;
  }
  out.back() = t * chain.tool;
}

std::vector<Eigen::Isometry3d> arm_link_placements(const Model& model, const JointVector& q, Arm arm) {
  std::vector<Eigen::Isometry3d> out;
  arm_link_placements(model, q, arm, out);
  return out;
}

Eigen::Vector3d gripper_position(const Model& model, const JointVector& q, Arm arm) {
  return arm_link_placements(model, q, arm).back().translation();
}

}  // namespace robodance::robot
