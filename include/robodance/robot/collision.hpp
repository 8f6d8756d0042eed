/// \file collision.hpp
/// Self-collision of the capsule model: arm against arm, arm against body.
/// Checked at a configuration and along the swept path between two.
///
/// Not checked: links of the same arm against each other (Baxter's joint
/// limits keep a hand off its own upper arm in practice), and the link/body
/// pairs of Model::body_exemptions (they touch by construction).
#pragma once
#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "robodance/robot/model.hpp"

namespace robodance::robot {

struct CollisionConfig {
  double margin_m = 0.02;     ///< capsules closer than this count as touching
  double path_step_rad = 0.02;///< largest joint step between checked samples along a path
};

/// What touched what, for messages: "left_w1 link / torso".
struct Contact {
  std::string first;
  std::string second;
  double distance_m = 0.0;   ///< negative when penetrating
};

/// The contact at configuration q -- the closest pair, when it is within the
/// margin -- or nullopt when free.
std::optional<Contact> find_collision(const Model& model, const JointVector& q, const CollisionConfig& cfg = {});

/// The first contact along the straight joint-space path q0 -> q1 (the path a
/// JTAS move follows, whatever its timing), sampled so that no joint moves more
/// than cfg.path_step_rad between samples (both ends included): the contact at
/// the first sample that has one. Whether there is a contact does not depend
/// on the direction, to the bit: the path is sampled from its
/// lexicographically smaller end (and, when that finds a contact, again from
/// q0 for the first one), so a memo may answer q1 -> q0 with q0 -> q1's "free".
std::optional<Contact> find_path_collision(const Model& model, const JointVector& q0, const JointVector& q1,
                                           const CollisionConfig& cfg = {});

/// The first contact along a sampled path on which each arm moves along its own
/// straight joint-space line from -> target: sample k is configuration(k, q)
/// (k = 0 .. progress.size() - 1), at which arm a lies progress[k][a] of the way
/// (nondecreasing in k up to rounding, 1e-12; |progress[j][a] - progress[k][a]|
/// times |target - from| must bound how far each joint of arm a is between the
/// two samples). The answer is exactly find_collision() at the first sample
/// where it finds a contact, but found faster: a pair is measured again only
/// once its distance at the last sample it was measured, minus the most its
/// capsules can have moved since (joint step x lever arm, summed down the
/// chain), could have fallen below the margin. find_path_collision() and
/// find_move_collision() (command.hpp) are this with their own samples.
std::optional<Contact> find_sampled_path_collision(const Model& model, const JointVector& from,
                                                   const JointVector& target,
                                                   const std::vector<std::array<double, kArms>>& progress,
                                                   const std::function<void(int k, JointVector& q)>& configuration,
                                                   const CollisionConfig& cfg = {});

/// The closest pair of the checked pairs at q (surface distance, negative when
/// penetrating), whether or not it is within the margin: the clearance of a pose.
Contact closest_pair(const Model& model, const JointVector& q);

/// Surface distance between two capsules given in the same frame [m]
/// (negative when they overlap).
double capsule_distance(const Capsule& c0, const Capsule& c1);

/// Distance between the segments p0-p1 and q0-q1 [m].
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1);

}  // namespace robodance::robot
