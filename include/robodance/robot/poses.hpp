/// \file poses.hpp
/// The dance poses: the states of the paper's Q-learning (section 5.2).
/// A pose file is plain text, one pose a line:
///     # comment
///     home: 0 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0
/// name, a colon, then model.nq() angles in radians (left arm s0..w2, right arm s0..w2).
#pragma once
#include <iosfwd>
#include <string>
#include <vector>

#include "robodance/robot/collision.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot {

struct Pose {
  std::string name;
  JointVector q;   ///< [rad] (model.nq())
};

struct PoseSet {
  std::vector<Pose> poses;
  int size() const { return int(poses.size()); }
  int index_of(const std::string& name) const;   ///< -1 when absent
  /// The pose nearest to q (max-norm in joint space): how the learner observes its state.
  int nearest(const JointVector& q) const;
  /// A fingerprint of names and angles, so a Q table knows which pose set it was learned on.
  std::string fingerprint() const;
};

/// Parses and validates a pose file: syntax, joint count, limits, distinct
/// names and angles, no collision at any pose. Throws Error("PATH:LINE: pose
/// 'name' joint left_e1 = 2.9 is above its limit 2.618") and similar.
PoseSet load_poses(const std::string& path, const Model& model, const CollisionConfig& cfg = {});
/// load_poses() on a stream already open; `name` stands for the file in errors.
PoseSet read_poses(std::istream& in, const std::string& name, const Model& model, const CollisionConfig& cfg = {});
/// Same checks on poses already in memory (`origin` names them in errors).
void validate_poses(const PoseSet& set, const Model& model, const std::string& origin, const CollisionConfig& cfg = {});
/// The 21 poses the team designed for Baxter (also shipped as data/baxter_poses.txt).
PoseSet baxter_poses();
/// Writes a pose file (temp file + rename). Angles are written in their shortest
/// exact form, so load_poses() gives back the same numbers.
void save_poses(const std::string& path, const PoseSet& set, const Model& model);

/// Two poses closer than this at every joint [rad] (max-norm) count as the same pose.
inline constexpr double kMinPoseSeparation_rad = 0.05;

/// The peak joint velocity of a minimum-jerk (quintic) move is this times |dq|/T.
inline constexpr double kMinJerkPeakVelocityFactor = 1.875;

/// The shortest duration [s] of a minimum-jerk move q0 -> q1 that keeps every
/// joint within its velocity limit: max_j 1.875 |dq_j| / v_j (the move planner's rule).
Seconds transition_time_s(const Model& model, const JointVector& q0, const JointVector& q1);

}  // namespace robodance::robot
