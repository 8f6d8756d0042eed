// Tests for robot/follower.cpp: the one trajectory server of the simulated
// plants (kinematic, MuJoCo, sim-robot) and the verdict they share.
#include "robodance/robot/follower.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/servo.hpp"
#include "robot/small_model.hpp"

namespace robodance::robot {
namespace {

using test::small_model;

JointVector vec(double a, double b, double c, double d) {
  JointVector q(4);
  q << a, b, c, d;
  return q;
}

// One arm's goal: a single point at `t` (the server prepends where the arm is).
std::vector<TrajectoryPoint> to(double x0, double x1, double t) {
  TrajectoryPoint p;
  p.positions = Eigen::VectorXd(2);
  p.positions << x0, x1;
  p.time_from_start_s = t;
  return {p};
}

TEST(TrajectoryFollower, HoldsUntilTheStampThenCommandsTheServersTicksThenHoldsTheLastPoint) {
  const Model m = small_model();
  FollowerConfig cfg;
  const JointVector q0 = vec(0.1, 0.2, 0.3, 0.4);
  TrajectoryFollower f(m, cfg, q0);
  f.update(0.0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(f.r()[std::size_t(i)], q0[i]);
  EXPECT_FALSE(f.active());

  f.start(Arm::left, q0.head(2), to(1.0, -1.0, 1.0), 0.5, cfg.jtas);
  const CommandedTrajectory same(q0.head(2), to(1.0, -1.0, 1.0), 0.5, cfg.jtas);
  f.update(0.2);  // before the stamp: still the hold, no path check
  EXPECT_EQ(f.r()[0], 0.1);
  EXPECT_TRUE(std::isinf(f.tolerance()[0]));
  EXPECT_DOUBLE_EQ(f.next_start_s(), 0.5);
  EXPECT_DOUBLE_EQ(f.next_change_s(0.2), 0.5);
  for (double t : {0.5, 0.734, 1.0, 1.499}) {
    f.update(t);
    double q[2], v[2];
    same.command_at_tick(same.tick_at(t), q, v);
    EXPECT_EQ(f.r()[0], q[0]) << t;
    EXPECT_EQ(f.v_ff()[1], v[1]) << t;
    EXPECT_EQ(f.r()[2], 0.3) << t;  // the right arm has no goal: it holds
    EXPECT_EQ(f.tolerance()[0], cfg.jtas.path_tolerance_rad);
    EXPECT_TRUE(std::isinf(f.tolerance()[2]));
  }
  EXPECT_DOUBLE_EQ(f.next_change_s(0.734), 0.5 + 0.24);  // the next 100 Hz tick
  // goal_time (0.1 s) after the last point the goal is over: the arm holds it.
  f.update(1.5 + cfg.jtas.goal_time_s - 1e-3);
  EXPECT_TRUE(f.active(Arm::left));
  f.update(1.5 + cfg.jtas.goal_time_s + 1e-3);
  EXPECT_FALSE(f.active());
  EXPECT_EQ(f.r()[0], 1.0);
  EXPECT_EQ(f.r()[1], -1.0);
  EXPECT_EQ(f.v_ff()[0], 0.0);
  EXPECT_EQ(f.held()[0], 1.0);
}

TEST(TrajectoryFollower, APathViolationAbortsOnlyThatArmWhichHoldsWhereItIs) {
  const Model m = small_model();
  FollowerConfig cfg;
  const JointVector q0 = JointVector::Zero(4);
  TrajectoryFollower f(m, cfg, q0);
  const MoveCommand cmd = make_move_command(m, q0, vec(1.0, 1.0, -1.0, -1.0), 0.0, 2.0);
  f.start(m, q0, cmd, 0.0);
  f.update(1.0);
  // The left j1 0.4 rad behind its command, the right arm on it.
  JointVector q(4);
  for (int i = 0; i < 4; ++i) q[i] = f.r()[std::size_t(i)];
  q[1] -= 0.4;
  std::string fault;
  EXPECT_TRUE(f.check_path(1.0, q.data(), fault));
  EXPECT_NE(fault.find("left arm: path tolerance violated, left_j1 0.4 rad"), std::string::npos) << fault;
  EXPECT_TRUE(f.aborted(Arm::left));
  EXPECT_FALSE(f.aborted(Arm::right));
  EXPECT_EQ(f.r()[1], q[1]);  // holds where it is
  EXPECT_EQ(f.v_ff()[1], 0.0);
  EXPECT_TRUE(std::isinf(f.tolerance()[0]));
  // Later ticks keep the aborted arm where it stopped and the other moving.
  const double right_before = f.r()[2];
  f.update(1.5);
  EXPECT_EQ(f.r()[0], q[0]);
  EXPECT_EQ(f.r()[1], q[1]);
  EXPECT_NE(f.r()[2], right_before);
  // Once over, the aborted arm stays where it stopped, the other holds its target.
  f.update(2.0 + cfg.jtas.goal_time_s + 0.01);
  EXPECT_FALSE(f.active());
  EXPECT_EQ(f.r()[1], q[1]);
  EXPECT_NEAR(f.r()[2], -1.0, 1e-12);
}

TEST(TrajectoryFollower, EachArmHasItsOwnGoalStampAndPreemption) {
  const Model m = small_model();
  FollowerConfig cfg;
  const JointVector q0 = JointVector::Zero(4);
  TrajectoryFollower f(m, cfg, q0);
  f.start(Arm::left, q0.head(2), to(1.0, 1.0, 1.0), 0.0, cfg.jtas);
  const std::vector<double> own_tolerance{0.01, std::numeric_limits<double>::infinity()};
  f.start(Arm::right, q0.tail(2), to(-1.0, -1.0, 1.0), 0.5, cfg.jtas, own_tolerance);
  f.update(0.25);
  EXPECT_GT(f.r()[0], 0.0);
  EXPECT_EQ(f.r()[2], 0.0);  // waiting for its stamp
  f.update(0.75);
  EXPECT_LT(f.r()[2], 0.0);
  EXPECT_EQ(f.tolerance()[2], 0.01);  // the goal's own path tolerance
  EXPECT_TRUE(std::isinf(f.tolerance()[3]));
  // A cancel holds the arm where it is; the other arm's goal goes on.
  f.hold(Arm::left, vec(0.3, 0.3, 0.0, 0.0));
  EXPECT_FALSE(f.active(Arm::left));
  EXPECT_TRUE(f.active(Arm::right));
  f.update(0.76);
  EXPECT_EQ(f.r()[0], 0.3);
  EXPECT_EQ(f.v_ff()[0], 0.0);
  const std::vector<double> too_few{0.1};
  EXPECT_THROW(f.start(Arm::left, q0.head(2), to(1.0, 1.0, 1.0), 0.0, cfg.jtas, too_few), Error);
}

// A config check names the one field at fault, with its value (util/check.hpp);
// a size check names the size it needs and the size it got.
TEST(Follower, AConfigOrSizeCheckNamesTheFieldAndTheValue) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  FollowerConfig cfg;
  cfg.reach_tolerance_rad = -0.5;  // once reported together with three other fields
  EXPECT_EQ(message([&] { cfg.validate("follower"); }), "follower: reach_tolerance_rad must be >= 0, got -0.5");
  ServoConfig servo;
  servo.servo_hz = 0.0;
  EXPECT_EQ(message([&] { servo.validate("servo"); }), "servo: servo_hz must be > 0, got 0");
  const Model m = small_model();
  EXPECT_EQ(message([&] { const TrajectoryFollower f(m, FollowerConfig{}, JointVector::Zero(3)); }),
            "trajectory follower: start position: expected 4 joint angles, got 3");
}

TEST(Follower, TheVerdictAndTheChecksEveryPlantShares) {
  const Model m = small_model();
  const JointVector target = vec(1.0, 1.0, -1.0, -1.0);
  auto r = reached(m, vec(1.04, 0.96, -1.0, -1.0), target, 0.05);
  EXPECT_TRUE(r[0]);
  EXPECT_TRUE(r[1]);
  r = reached(m, vec(1.0, 1.0, -1.0, -1.051), target, 0.05);
  EXPECT_TRUE(r[0]);
  EXPECT_FALSE(r[1]);

  MoveCommand cmd = make_move_command(m, JointVector::Zero(4), target, 1.0, 2.0);
  EXPECT_NO_THROW(check_move_command(m, cmd, 1.0, "plant"));
  EXPECT_THROW(check_move_command(m, cmd, 1.5, "plant"), Error);  // starts before the clock
  EXPECT_EQ(from_mismatch(m, cmd, JointVector::Zero(4), 1.0, 1e-6), "");
  EXPECT_NE(from_mismatch(m, cmd, vec(0.0, 0.1, 0.0, 0.0), 1.0, 1e-6).find("left_j1 is at 0.1"), std::string::npos);
  FollowerConfig bad;
  bad.goal_points = 1;
  EXPECT_THROW(TrajectoryFollower(m, bad, JointVector::Zero(4)), Error);
}

}  // namespace
}  // namespace robodance::robot
