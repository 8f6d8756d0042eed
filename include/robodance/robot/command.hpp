/// \file command.hpp
/// The safety gate every move passes before any backend sees it, and the goal
/// a Joint Trajectory Action Server (JTAS) receives for it.
///
/// A move is a minimum-jerk (quintic) profile from the measured position to a
/// pose. make_move_command() refuses a target outside the joint limits, a
/// non-finite or wrongly sized vector, a non-positive duration, and any move
/// whose straight joint-space path (the path the JTAS follows whatever the
/// timing) touches the other arm or the body (find_path_collision).
///
/// The velocity rule. A quintic over T seconds peaks at 1.875 |dq| / T. When
/// that would exceed a joint's velocity limit (times CommandConfig::velocity_margin),
/// the commanded profile is slowed, not the limit: that arm's
/// MoveCommand::profile_s becomes max_j 1.875 |dq_j| / (margin * v_j) > duration_s
/// over the arm's joints, so the arm arrives after the deadline. That is exactly
/// a move the paper calls "not reached in 4 beats": the learner is told so by
/// the reward instead of the robot being driven faster than it may go. Each arm
/// has its own goal (Baxter has one trajectory server per arm), so an arm whose
/// part fits still arrives on the beat: the paper's +1 "only one arm reached".
/// A command therefore never asks for more than the velocity or position limits,
/// and the path checked is the one the arms sweep with these timings
/// (find_move_collision()).
///
/// \example
///   auto cmd = robot::make_move_command(model, backend.observe(), poses.poses[3].q, 1.5, 3.0);
///   robot::MoveResult r = backend.execute(cmd);
#pragma once
#include <cstddef>
#include <array>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/collision.hpp"
#include "robodance/robot/model.hpp"

namespace robodance::robot {

struct CommandConfig {
  CollisionConfig collision;        ///< how the path is checked
  /// Fraction of each joint's velocity limit the quintic may peak at. Below 1
  /// because the JTAS's Bezier spline through the sampled quintic ripples a
  /// little around it (about 1 % with 11 goal points; see goal_points()).
  double velocity_margin = 0.95;
};

/// The shortest duration [s] a quintic from -> target may have within the
/// velocity rule, for the joints of `arm` (0 when they do not move).
Seconds min_profile_duration(const Model& model, const JointVector& from, const JointVector& target, Arm arm,
                             const CommandConfig& cfg = {});
/// The same for the whole robot (the slower arm).
Seconds min_profile_duration(const Model& model, const JointVector& from, const JointVector& target,
                             const CommandConfig& cfg = {});

/// True when the quintic from -> target fits in T seconds for both arms within the velocity rule.
bool fits_in(const Model& model, const JointVector& from, const JointVector& target, Seconds T,
             const CommandConfig& cfg = {});

/// The first contact along the path a move's goals make the arms sweep: each
/// arm along its own straight joint-space line from -> target, on its own
/// quintic of length profile_s[arm]. With equal profiles that is the straight
/// path of find_path_collision(); with unequal ones (one arm slowed by the
/// velocity rule) the configurations pair an arm's late phase with the
/// other's early one, so the timed path is sampled instead, at most
/// cfg.path_step_rad of joint motion apart.
std::optional<Contact> find_move_collision(const Model& model, const JointVector& from, const JointVector& target,
                                           const std::array<Seconds, kArms>& profile_s, const CollisionConfig& cfg = {});

/// Each arm's profile length for a move from -> target due in duration_s:
/// duration_s, or longer as the velocity rule demands (MoveCommand::profile_s).
std::array<Seconds, kArms> move_profiles(const Model& model, const JointVector& from, const JointVector& target,
                                         Seconds duration_s, const CommandConfig& cfg = {});

/// True when the two models have the same chains, limits and collision
/// geometry (names included): a path checked on one holds on the other.
bool same_geometry(const Model& a, const Model& b);

/// Remembers find_move_collision() answers for exact (from, target, profile ratio),
/// so a learner that tries the same pose-to-pose moves again and again checks
/// each path once (a check costs about 1.5 ms on Baxter). An answer is reused
/// only for bit-identical inputs, or, when it is "free", for the same straight
/// path the other way (whose verdict find_path_collision makes the same to the
/// bit), so the memo never changes what the gate decides. Keeps its own copy of the model; make_move_command() refuses a
/// memo made for a model of other geometry or another collision config.
///
/// Thread-safe: a second thread may fill it ahead of a learner (learn::learn's
/// prefetch). A check runs outside the lock; two threads that compute the
/// same path keep the first answer (they are the same).
class PathMemo {
 public:
  explicit PathMemo(Model model, const CollisionConfig& cfg = {});
  /// The reference stays valid for the memo's life (entries are never erased).
  const std::optional<Contact>& check(const JointVector& from, const JointVector& target,
                                      const std::array<Seconds, kArms>& profile_s);
  std::size_t size() const;
  std::size_t hits() const;
  const Model& model() const { return model_; }
  const CollisionConfig& config() const { return cfg_; }

 private:
  Model model_;
  CollisionConfig cfg_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, std::optional<Contact>> memo_;  ///< key: the bytes of the inputs
  std::size_t hits_ = 0;
};

/// Checks and builds one move (see the file comment). `from` is the measured
/// position the move starts from (finite, model.nq(); not checked against the
/// limits, a measurement may sit a hair outside); `target` must lie within the
/// limits. start_s is on the backend's clock (>= 0), duration_s > 0 is the
/// time to the deadline (4 beats). Throws robodance::Error("move command: ...")
/// naming the joint or the contact, e.g. "move command: path to the target
/// touches left_w1 / torso (distance -0.013 m)".
MoveCommand make_move_command(const Model& model, const JointVector& from, const JointVector& target, Seconds start_s,
                              Seconds duration_s, const CommandConfig& cfg = {});
/// The same with the path check answered through `memo` (same model and collision config).
MoveCommand make_move_command(const Model& model, const JointVector& from, const JointVector& target, Seconds start_s,
                              Seconds duration_s, const CommandConfig& cfg, PathMemo& memo);

/// Points per arm goal: 11, where bezier.py's spline through the sampled
/// quintic is the plain natural spline (trajectory.hpp) and ripples about 1 %
/// around it (CommandConfig::velocity_margin). The one default every plant,
/// the ROS backend and the tests share.
inline constexpr int kGoalPoints = 11;

/// One point of a FollowJointTrajectory goal (trajectory_msgs/JointTrajectoryPoint).
struct TrajectoryPoint {
  JointVector positions;    ///< [rad] (model.nq())
  JointVector velocities;   ///< [rad/s] (model.nq()), or empty for a positions-only point
  Seconds time_from_start_s = 0.0;
};

/// The goal the JTAS of `arm` receives for `cmd` started from `from` (points
/// of the model.arm_dof(arm) joints of that arm, wire names
/// model.arms[arm].joints[i].name): the arm's quintic of length
/// cmd.profile_s[arm] sampled at n_points >= 2 evenly spaced times, the first
/// at time_from_start 0 (= from, so the server has no reason to prepend the
/// current position), the last at profile_s (= target, velocity 0).
/// commanded_trajectory() (trajectory.hpp) turns both arms' goals into what
/// the servers command.
std::vector<TrajectoryPoint> goal_points(const Model& model, const JointVector& from, const MoveCommand& cmd, Arm arm,
                                         int n_points = kGoalPoints);

/// The minimum-jerk profile's fraction of the way at phase s in [0, 1]
/// (10 s^3 - 15 s^4 + 6 s^5), and its derivative with respect to s.
double min_jerk_position(double s);
double min_jerk_velocity(double s);
/// Peak of min_jerk_velocity (at s = 0.5): a quintic over T moving dq peaks at this * dq / T.
inline constexpr double kMinJerkPeakVelocity = 1.875;

}  // namespace robodance::robot
