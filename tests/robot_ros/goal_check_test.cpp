// Tests for src/sim_robot/goal_check.cpp: which goals the simulated JTAS
// refuses, with which error code, and how it reads the ones it accepts.
// No master needed: the check is a function of the goal and the arm's state.
#include "robodance/sim_robot/goal_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "robodance/robot/model.hpp"
#include "robodance/robot_ros/ros_convert.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
using Result = control_msgs::FollowJointTrajectoryResult;
using ros_bridge::check_goal;

constexpr double kNow = 1000.0;
constexpr std::size_t kMax = 10000;

class GoalCheck : public ::testing::Test {
 protected:
  // A two-point goal for the left arm from `q_` (+0.2 rad on every joint at 1 s), stamped now + 0.1 s.
  control_msgs::FollowJointTrajectoryGoal goal() const {
    control_msgs::FollowJointTrajectoryGoal g;
    g.trajectory.header.stamp = ros::Time(kNow + 0.1);
    g.trajectory.joint_names = ros_bridge::arm_joint_names(model_, Arm::left);
    for (int k = 0; k < 2; ++k) {
      trajectory_msgs::JointTrajectoryPoint p;
      for (int i = 0; i < 7; ++i) p.positions.push_back(q_[i] + 0.1 * (k + 1));
      p.time_from_start = ros::Duration(0.5 * (k + 1));
      g.trajectory.points.push_back(p);
    }
    return g;
  }
  ros_bridge::GoalVerdict check(const control_msgs::FollowJointTrajectoryGoal& g, std::size_t max = kMax) const {
    return check_goal(model_, Arm::left, g, q_, qdot_, kNow, max);
  }
  void expect_refused(const control_msgs::FollowJointTrajectoryGoal& g, int code, const std::string& text) const {
    const auto v = check(g);
    EXPECT_EQ(v.error_code, code) << v.error_string;
    EXPECT_NE(v.error_string.find(text), std::string::npos) << v.error_string;
    EXPECT_EQ(v.error_string.find('\n'), std::string::npos);
    EXPECT_TRUE(v.points.empty());
  }

  const Model model_ = baxter();
  // Baxter's neutral pose (BAXTER-FACTS.md), slowly moving.
  const JointVector q_ = (JointVector(7) << 0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0).finished();
  const JointVector qdot_ = JointVector::Constant(7, 0.01);
};

TEST_F(GoalCheck, AcceptsAGoalAndReachesItsFirstPointFromWhereTheArmIs) {
  const auto v = check(goal());
  ASSERT_TRUE(v.ok()) << v.error_string;
  EXPECT_DOUBLE_EQ(v.start_s, kNow + 0.1);
  // The first point is at 0.5 s: the arm's position is prepended at 0 (Baxter's server would jump to it).
  ASSERT_EQ(v.points.size(), 3u);
  EXPECT_EQ(v.points[0].time_from_start_s, 0.0);
  EXPECT_EQ(v.points[0].positions, q_);
  EXPECT_EQ(v.points[0].velocities.size(), 0);  // a positions-only goal stays one
  EXPECT_DOUBLE_EQ(v.points[2].positions[3], 0.75 + 0.2);
  EXPECT_DOUBLE_EQ(v.points[2].time_from_start_s, 1.0);
}

TEST_F(GoalCheck, PrependsTheMeasuredVelocityToAGoalWithVelocities) {
  auto g = goal();
  for (auto& p : g.trajectory.points) p.velocities.assign(7, 0.0);
  const auto v = check(g);
  ASSERT_TRUE(v.ok());
  ASSERT_EQ(v.points.size(), 3u);
  EXPECT_EQ(v.points[0].velocities, qdot_);
}

TEST_F(GoalCheck, AFirstPointAtZeroIsTakenAsItIs) {
  auto g = goal();
  g.trajectory.points[0].time_from_start = ros::Duration(0.0);
  const auto v = check(g);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v.points.size(), 2u);
}

TEST_F(GoalCheck, ReordersTheJointsAndHoldsTheOnesLeftOut) {
  control_msgs::FollowJointTrajectoryGoal g;
  g.trajectory.joint_names = {"left_e1", "left_s0"};
  trajectory_msgs::JointTrajectoryPoint p;
  p.positions = {1.0, 0.3};
  p.time_from_start = ros::Duration(2.0);
  g.trajectory.points = {p};
  const auto v = check(g);
  ASSERT_TRUE(v.ok()) << v.error_string;
  EXPECT_DOUBLE_EQ(v.start_s, kNow);  // stamp 0: now
  ASSERT_EQ(v.points.size(), 2u);
  const JointVector& end = v.points[1].positions;
  EXPECT_DOUBLE_EQ(end[0], 0.3);  // s0
  EXPECT_DOUBLE_EQ(end[3], 1.0);  // e1
  for (int i : {1, 2, 4, 5, 6}) EXPECT_DOUBLE_EQ(end[i], q_[i]) << "joint " << i << " does not hold";
}

TEST_F(GoalCheck, RefusesATrajectoryThatEndedBeforeItArrived) {
  auto g = goal();
  g.trajectory.header.stamp = ros::Time(kNow - 3.0);  // ended at now - 2 s
  expect_refused(g, Result::OLD_HEADER_TIMESTAMP, "ended 2.000 s before it arrived");
  // Partly in the past: still runs (from where it would be now, as the JTAS does).
  g.trajectory.header.stamp = ros::Time(kNow - 0.5);
  EXPECT_TRUE(check(g).ok());
}

TEST_F(GoalCheck, RefusesAPositionBeyondItsLimit) {
  auto g = goal();
  const double upper = model_.limits(model_.arm_offset(Arm::left)).upper;  // left_s0: 1.7017 rad
  g.trajectory.points[1].positions[0] = upper + 0.1;
  expect_refused(g, Result::INVALID_GOAL, "point 1: left_s0 at 1.802 rad is beyond its limits -1.702 .. 1.702");
  g.trajectory.points[1].positions[0] = upper;  // at the limit is allowed
  EXPECT_TRUE(check(g).ok());
}

TEST_F(GoalCheck, RefusesArraysOfTheWrongLength) {
  auto g = goal();
  g.trajectory.points[1].positions.pop_back();
  expect_refused(g, Result::INVALID_GOAL, "point 1 has 6 positions for 7 joint names");
  g = goal();
  g.trajectory.points[0].velocities.assign(3, 0.0);
  expect_refused(g, Result::INVALID_GOAL, "point 0 has 3 velocities for 7 joint names");
}

TEST_F(GoalCheck, BoundsTheNumberOfPoints) {
  auto g = goal();
  g.trajectory.points.clear();
  for (std::size_t k = 0; k < kMax + 1; ++k) {
    trajectory_msgs::JointTrajectoryPoint p;
    p.positions.assign(q_.data(), q_.data() + 7);
    p.time_from_start = ros::Duration(0.001 * double(k + 1));
    g.trajectory.points.push_back(p);
  }
  expect_refused(g, Result::INVALID_GOAL, "10001 points, at most 10000");
  g.trajectory.points.pop_back();
  EXPECT_TRUE(check(g).ok());
}

TEST_F(GoalCheck, KeepsRefusingNonFiniteValuesAndTimesThatDoNotIncrease) {
  auto g = goal();
  g.trajectory.points[0].positions[2] = std::numeric_limits<double>::quiet_NaN();
  expect_refused(g, Result::INVALID_GOAL, "point 0: left_e0 is NaN");
  g = goal();
  g.trajectory.points[1].positions[6] = -std::numeric_limits<double>::infinity();
  expect_refused(g, Result::INVALID_GOAL, "point 1: left_w2 is -inf");
  g = goal();
  for (auto& p : g.trajectory.points) p.velocities.assign(7, 0.0);
  g.trajectory.points[1].velocities[1] = std::numeric_limits<double>::infinity();
  expect_refused(g, Result::INVALID_GOAL, "left_s1's velocity is +inf");
  g = goal();
  g.trajectory.points[1].time_from_start = g.trajectory.points[0].time_from_start;
  expect_refused(g, Result::INVALID_GOAL, "point 1's time_from_start (0.500 s) is not after point 0's");
  g = goal();
  g.trajectory.points[0].time_from_start = ros::Duration(-0.5);
  expect_refused(g, Result::INVALID_GOAL, "negative time_from_start");
}

TEST_F(GoalCheck, KeepsRefusingUnknownDuplicateOrNoJointsAndEmptyTrajectories) {
  auto g = goal();
  g.trajectory.joint_names[4] = "right_w0";
  expect_refused(g, Result::INVALID_JOINTS, "'right_w0' is not a joint of the left arm");
  g = goal();
  g.trajectory.joint_names[4] = "left_s0";
  expect_refused(g, Result::INVALID_JOINTS, "left_s0 is named twice");
  g = goal();
  g.trajectory.joint_names.clear();
  expect_refused(g, Result::INVALID_JOINTS, "no joint names");
  g = goal();
  g.trajectory.points.clear();
  expect_refused(g, Result::INVALID_GOAL, "no points");
}

}  // namespace
