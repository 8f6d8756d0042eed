// Tests for the answers of src/sim_robot/ros_sim_robot.cpp to goals over the
// wire (an actionlib client in this process): what it refuses, with which
// code, what the arm does then, and that memory comes back after a big goal.
// goal_check_test.cpp covers the rules one by one.
#include <actionlib/client/simple_action_client.h>
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "robodance/robot/poses.hpp"
#include "robodance/robot_ros/ros_convert.hpp"
#include "robodance/robot_ros/ros_node.hpp"
#include "robodance/sim_robot/ros_sim_robot.hpp"
#include "ros_test_env.hpp"

namespace {

using namespace robodance;
using namespace robodance::robot;
namespace rt = robodance::test::ros;
using Client = actionlib::SimpleActionClient<control_msgs::FollowJointTrajectoryAction>;
using Goal = control_msgs::FollowJointTrajectoryGoal;
using Result = control_msgs::FollowJointTrajectoryResult;

class SimGoals : public rt::WithBaxter {
 protected:
  void start(const std::string& ns) {
    robot_ = std::make_unique<RosSimRobot>(model_, rt::sim_config(ns), home_);
    client_ = std::make_unique<Client>(ros_bridge::action_name(ns + "/limb", Arm::left), true);
    ASSERT_TRUE(client_->waitForServer(ros::Duration(5.0)));
  }
  // The left arm's joints at `q` (arm order) at time t of a goal stamped now + lead_s.
  Goal goal(const std::vector<std::pair<double, JointVector>>& points, double lead_s = 0.1) const {
    Goal g;
    g.trajectory.header.stamp = ros::Time::now() + ros::Duration(lead_s);
    g.trajectory.joint_names = ros_bridge::arm_joint_names(model_, Arm::left);
    for (const auto& [t, q] : points) {
      trajectory_msgs::JointTrajectoryPoint p;
      p.positions.assign(q.data(), q.data() + q.size());
      p.time_from_start = ros::Duration(t);
      g.trajectory.points.push_back(p);
    }
    return g;
  }
  // Sends g and waits for its result.
  Result run(const Goal& g, double timeout_s = 10.0) {
    client_->sendGoal(g);
    EXPECT_TRUE(client_->waitForResult(ros::Duration(timeout_s)));
    const auto r = client_->getResult();
    return r ? *r : Result();
  }
  JointVector left() const { return robot_->q().head(7); }

  std::unique_ptr<RosSimRobot> robot_;
  std::unique_ptr<Client> client_;
};

// Baxter's server reports SUCCEEDED for a trajectory already over, and the
// arm jumps to its end; the simulated one refuses it and the arm stays.
TEST_F(SimGoals, ATrajectoryWhollyInThePastIsRefusedAndTheArmStays) {
  start("/past");
  JointVector target = left();
  target[0] += 0.34;
  const JointVector before = left();
  const Result r = run(goal({{3.0, target}}, -5.0));
  EXPECT_EQ(r.error_code, Result::OLD_HEADER_TIMESTAMP) << r.error_string;
  EXPECT_NE(r.error_string.find("before it arrived"), std::string::npos) << r.error_string;
  EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::ABORTED);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_LT((left() - before).cwiseAbs().maxCoeff(), 1e-6) << "the arm moved";
}

// A first point at 1 s, 0.5 rad away: reached from where the arm is (a jump
// to it would leave the arm 0.5 rad behind its command: PATH_TOLERANCE_VIOLATED).
TEST_F(SimGoals, AFirstPointLaterThanZeroIsReachedFromWhereTheArmIs) {
  start("/first");
  JointVector a = left(), b = left();
  a[1] += 0.5;
  b[1] += 0.6;
  const Result r = run(goal({{1.0, a}, {1.5, b}}));
  EXPECT_EQ(r.error_code, Result::SUCCESSFUL) << r.error_string;
  EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::SUCCEEDED);
  EXPECT_NEAR(left()[1], b[1], 0.02);
}

// Baxter's server clamps a position past a limit and succeeds; here it is refused.
TEST_F(SimGoals, APositionPastALimitIsRefused) {
  start("/limit");
  JointVector target = left();
  target[3] = model_.limits(3).upper + 0.1;  // left_e1
  const Result r = run(goal({{1.0, target}}));
  EXPECT_EQ(r.error_code, Result::INVALID_GOAL);
  EXPECT_NE(r.error_string.find("left_e1 at 2.718 rad is beyond its limits"), std::string::npos) << r.error_string;
  const JointVector q = left();
  for (int i = 0; i < 7; ++i) {
    EXPECT_GE(q[i], model_.limits(i).lower);
    EXPECT_LE(q[i], model_.limits(i).upper);
  }
}

// A goal for two of the arm's joints: they move, the other five hold.
TEST_F(SimGoals, AGoalForSomeJointsHoldsTheOthers) {
  start("/some");
  const JointVector before = left();
  Goal g;
  g.trajectory.joint_names = {"left_w1", "left_s0"};
  trajectory_msgs::JointTrajectoryPoint p;
  p.positions = {before[5] - 0.3, before[0] + 0.2};
  p.time_from_start = ros::Duration(1.0);
  g.trajectory.points = {p};
  const Result r = run(g);
  EXPECT_EQ(r.error_code, Result::SUCCESSFUL) << r.error_string;
  const JointVector q = left();
  EXPECT_NEAR(q[5], before[5] - 0.3, 0.02);
  EXPECT_NEAR(q[0], before[0] + 0.2, 0.02);
  for (int i : {1, 2, 3, 4, 6}) EXPECT_NEAR(q[i], before[i], 1e-3) << "joint " << i << " did not hold";
}

// What the server refused before, it still refuses, each with its code.
TEST_F(SimGoals, MalformedGoalsAreRefusedWithTheirCodes) {
  start("/malformed");
  JointVector a = left();
  a[0] += 0.1;
  const Goal ok = goal({{0.5, a}, {1.0, a}});
  struct Case {
    const char* what;
    std::function<void(Goal&)> spoil;
    int code;
  };
  const std::vector<Case> cases = {
      {"a NaN", [](Goal& g) { g.trajectory.points[0].positions[2] = std::nan(""); }, Result::INVALID_GOAL},
      {"an infinity", [](Goal& g) { g.trajectory.points[1].positions[2] = HUGE_VAL; }, Result::INVALID_GOAL},
      {"equal times", [](Goal& g) { g.trajectory.points[1].time_from_start = ros::Duration(0.5); },
       Result::INVALID_GOAL},
      {"a short array", [](Goal& g) { g.trajectory.points[1].positions.pop_back(); }, Result::INVALID_GOAL},
      {"no points", [](Goal& g) { g.trajectory.points.clear(); }, Result::INVALID_GOAL},
      {"an unknown joint", [](Goal& g) { g.trajectory.joint_names[0] = "head_pan"; }, Result::INVALID_JOINTS},
      {"a duplicate joint", [](Goal& g) { g.trajectory.joint_names[0] = "left_w2"; }, Result::INVALID_JOINTS},
  };
  const JointVector before = left();
  for (const Case& c : cases) {
    Goal g = ok;
    c.spoil(g);
    const Result r = run(g);
    EXPECT_EQ(r.error_code, c.code) << c.what << ": " << r.error_string;
    EXPECT_FALSE(r.error_string.empty()) << c.what;
    EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::ABORTED) << c.what;
  }
  EXPECT_LT((left() - before).cwiseAbs().maxCoeff(), 1e-6) << "the arm moved";
  EXPECT_EQ(run(ok).error_code, Result::SUCCESSFUL);  // and the server still serves
}

// 10^5 points are refused at once; 10^4 are run, and their memory comes back
// once the next goal has replaced them (actionlib keeps a finished goal's
// status for 5 s).
TEST_F(SimGoals, GoalSizeIsBoundedAndABigGoalsMemoryIsReleased) {
  start("/big");
  const JointVector q = left();
  auto many = [&](int n) {
    std::vector<std::pair<double, JointVector>> pts;
    for (int k = 0; k < n; ++k) pts.emplace_back(0.5 + 1e-4 * k, q);
    return goal(pts);
  };
  auto in_use = [] { return rt::heap_in_use_mb(); };
  const double before = in_use();
  const Result big = run(many(100000));
  EXPECT_EQ(big.error_code, Result::INVALID_GOAL);
  EXPECT_NE(big.error_string.find("100000 points, at most 10000"), std::string::npos) << big.error_string;

  client_->sendGoal(many(10000));
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const double running = in_use();
  EXPECT_TRUE(client_->waitForResult(ros::Duration(10.0)));
  EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::SUCCEEDED);
  EXPECT_EQ(run(goal({{0.2, q}})).error_code, Result::SUCCESSFUL);
  std::this_thread::sleep_for(std::chrono::milliseconds(6500));
  const double after = in_use();
  std::cout << "heap in use: " << before << " MB before, " << running << " MB running 10^4 points (the refused 10^5 still held by actionlib), " << after
            << " MB after\n";
  EXPECT_GT(running - before, 2.0) << "the goal did not take the memory it was expected to";
  EXPECT_LT(after - before, 1.0) << "a finished goal's memory was kept";
}

}  // namespace
