// Tests for robot/command.cpp: the safety gate and the JTAS goal of a move.
#include "robodance/robot/command.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "robodance/error.hpp"
#include "robot/small_model.hpp"
#include "support/test_support.hpp"

namespace robodance::robot {
namespace {

using test::error_of;
using test::small_model;
using test::small_q;

constexpr double kHalfPi = 1.5707963267948966;

TEST(MakeMoveCommand, AcceptsAFreeMoveWithinTheLimits) {
  const Model m = small_model();
  const JointVector from = small_q(0, 0, 0, 0), to = small_q(0.3, 0.8, -0.3, -0.8);
  const MoveCommand cmd = make_move_command(m, from, to, 1.5, 3.0);
  EXPECT_EQ(cmd.target, to);
  EXPECT_EQ(cmd.from, from);
  EXPECT_DOUBLE_EQ(cmd.start_s, 1.5);
  EXPECT_DOUBLE_EQ(cmd.duration_s, 3.0);
  EXPECT_DOUBLE_EQ(cmd.profile_s[0], 3.0);  // fits: not slowed
  EXPECT_DOUBLE_EQ(cmd.profile_s[1], 3.0);
}

TEST(MakeMoveCommand, RefusesATargetOutsideTheLimitsNamingTheJoint) {
  const Model m = small_model();
  const std::string e = error_of([&] { make_move_command(m, small_q(0, 0, 0, 0), small_q(0, 2.5, 0, 0), 0, 3); });
  EXPECT_NE(e.find("move command"), std::string::npos) << e;
  EXPECT_NE(e.find("left_j1"), std::string::npos) << e;
  EXPECT_NE(e.find("above its limit 2"), std::string::npos) << e;
}

TEST(MakeMoveCommand, RefusesNonFiniteAndWronglySizedVectors) {
  const Model m = small_model();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { make_move_command(m, small_q(0, 0, 0, 0), small_q(0, 0, nan, 0), 0, 3); }).find("right_j0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { make_move_command(m, small_q(0, nan, 0, 0), small_q(0, 0, 0, 0), 0, 3); }).find("start position"),
            std::string::npos);
  EXPECT_NE(error_of([&] { make_move_command(m, small_q(0, 0, 0, 0), JointVector::Zero(3), 0, 3); }).find("expected 4"),
            std::string::npos);
}

TEST(MakeMoveCommand, RefusesANonPositiveDurationOrAStartOffTheClock) {
  const Model m = small_model();
  const JointVector q = small_q(0, 0, 0, 0);
  EXPECT_NE(error_of([&] { make_move_command(m, q, q, 0, 0.0); }).find("not positive"), std::string::npos);
  EXPECT_NE(error_of([&] { make_move_command(m, q, q, 0, -1.0); }).find("not positive"), std::string::npos);
  EXPECT_NE(error_of([&] { make_move_command(m, q, q, -0.5, 1.0); }).find("start time"), std::string::npos);
}

TEST(MakeMoveCommand, RefusesAPathThatCollidesMidwayNamingTheContact) {
  const Model m = small_model();
  // Both ends are free; at the left j1 = 0 the left link 1 crosses the right arm.
  const JointVector from = small_q(-kHalfPi, kHalfPi, 0, 0), to = small_q(-kHalfPi, -kHalfPi, 0, 0);
  ASSERT_FALSE(find_collision(m, from));
  ASSERT_FALSE(find_collision(m, to));
  const std::string e = error_of([&] { make_move_command(m, from, to, 0, 3); });
  EXPECT_NE(e.find("touches"), std::string::npos) << e;
  EXPECT_NE(e.find("left_j1 link"), std::string::npos) << e;
  EXPECT_NE(e.find("right_j0 link"), std::string::npos) << e;
}

TEST(VelocityRule, SlowsTheProfileWhenTheQuinticWouldExceedTheLimit) {
  const Model m = small_model();
  const JointVector from = small_q(1.5, 0, 0, 0), to = small_q(-0.5, 0, 0, 0);  // 2 rad on a 1.5 rad/s joint
  const double needed = 1.875 * 2.0 / (0.95 * 1.5);                          // 2.63 s
  EXPECT_NEAR(min_profile_duration(m, from, to), needed, 1e-12);
  EXPECT_FALSE(fits_in(m, from, to, 2.0));
  EXPECT_TRUE(fits_in(m, from, to, 2.7));
  const MoveCommand cmd = make_move_command(m, from, to, 0, 2.0);
  EXPECT_DOUBLE_EQ(cmd.duration_s, 2.0);     // the deadline stays
  EXPECT_NEAR(cmd.profile_s[0], needed, 1e-12);  // the left arm arrives later
  EXPECT_DOUBLE_EQ(cmd.profile_s[1], 2.0);       // the right arm does not move: on time
  // The commanded quintic then peaks exactly at the margin.
  const auto pts = goal_points(m, from, cmd, Arm::left, 201);
  double peak = 0.0;
  for (const auto& p : pts) peak = std::max(peak, std::abs(p.velocities[0]));
  EXPECT_NEAR(peak, 0.95 * 1.5, 1e-9);
}

TEST(VelocityRule, EachArmIsSlowedOnItsOwn) {
  const Model m = small_model();
  // Left: 0.3 rad, 0.39 s; right: 2.5 rad, 3.29 s.
  const JointVector from = small_q(0, 0, 0.5, 0), to = small_q(0.3, 0, -2.0, 0);
  EXPECT_NEAR(min_profile_duration(m, from, to, Arm::left), 1.875 * 0.3 / 1.425, 1e-12);
  EXPECT_NEAR(min_profile_duration(m, from, to, Arm::right), 1.875 * 2.5 / 1.425, 1e-12);
  EXPECT_NEAR(min_profile_duration(m, from, to), 1.875 * 2.5 / 1.425, 1e-12);
  const MoveCommand cmd = make_move_command(m, from, to, 0, 1.0);
  EXPECT_DOUBLE_EQ(cmd.profile_s[0], 1.0);
  EXPECT_NEAR(cmd.profile_s[1], 1.875 * 2.5 / 1.425, 1e-12);
  const auto right = goal_points(m, from, cmd, Arm::right, 11);
  ASSERT_EQ(right.front().positions.size(), 2);
  EXPECT_NEAR(right.back().time_from_start_s, cmd.profile_s[1], 1e-12);
  EXPECT_DOUBLE_EQ(right.back().positions[0], -2.0);
}

TEST(VelocityRule, TheWristsFastLimitCountsForItsJoint) {
  const Model m = small_model();
  // 1.6 rad on j1 (4 rad/s): 1.875 * 1.6 / 3.8 = 0.789 s.
  EXPECT_NEAR(min_profile_duration(m, small_q(0, -0.8, 0, 0), small_q(0, 0.8, 0, 0)), 1.875 * 1.6 / 3.8, 1e-12);
  EXPECT_DOUBLE_EQ(min_profile_duration(m, small_q(0, 0, 0, 0), small_q(0, 0, 0, 0)), 0.0);
}

TEST(GoalPoints, AQuinticFromTheStartToTheTarget) {
  const Model m = small_model();
  const JointVector from = small_q(0, 0, 0, 0), to = small_q(0.4, -0.8, 0, 0.2);
  const MoveCommand cmd = make_move_command(m, from, to, 2.0, 3.0);
  const auto pts = goal_points(m, from, cmd, Arm::left, 11);
  ASSERT_EQ(pts.size(), 11u);
  EXPECT_DOUBLE_EQ(pts.front().time_from_start_s, 0.0);
  EXPECT_EQ(pts.front().positions, from.head(2));
  EXPECT_TRUE(pts.front().velocities.isZero(0.0));
  EXPECT_DOUBLE_EQ(pts.back().time_from_start_s, 3.0);
  EXPECT_EQ(pts.back().positions, to.head(2));
  EXPECT_TRUE(pts.back().velocities.isZero(0.0));
  // Point 5 is half way: the quintic at s = 1/2 is half the step, at 1.875 dq / T.
  EXPECT_NEAR(pts[5].time_from_start_s, 1.5, 1e-12);
  EXPECT_NEAR(pts[5].positions[1], -0.4, 1e-12);
  EXPECT_NEAR(pts[5].velocities[1], 1.875 * -0.8 / 3.0, 1e-12);
  // s = 0.1: 10 s^3 - 15 s^4 + 6 s^5 = 0.00856.
  EXPECT_NEAR(pts[1].positions[0], 0.4 * 0.00856, 1e-12);
  EXPECT_EQ(goal_points(m, from, cmd, Arm::right, 11).back().positions, to.tail(2));
  EXPECT_THROW(goal_points(m, from, cmd, Arm::left, 1), Error);
}

TEST(MoveCollision, ChecksThePathTheArmsSweepWithTheirOwnTimings) {
  const Model m = small_model();
  // The left arm starts low, pointing across below its mount (j0 -1.25), and
  // swings up to +1.5 (2.75 rad, slowed to 3.6 s); the right arm turns from
  // -1 up to 0 (1 rad). On the straight path the left arm is out of the way
  // when the right one comes up; timed, the right arm is done in 1.33 s while
  // the left one still points across: they meet.
  const JointVector from = small_q(-1.25, 0, -1.0, 0), to = small_q(1.5, 0, 0.0, 0);
  ASSERT_FALSE(find_collision(m, from));
  ASSERT_FALSE(find_collision(m, to));
  const double T = 4 * 60.0 / 180, slowed = 1.875 * 2.75 / (0.95 * 1.5);
  const std::array<Seconds, kArms> equal{slowed, slowed}, timed{slowed, T};
  EXPECT_FALSE(find_move_collision(m, from, to, equal));
  EXPECT_EQ(find_move_collision(m, from, to, equal).has_value(), find_path_collision(m, from, to).has_value());
  const auto c = find_move_collision(m, from, to, timed);
  ASSERT_TRUE(c);
  // make_move_command checks the timed path: at 180 BPM this move is refused.
  EXPECT_NE(error_of([&] { make_move_command(m, from, to, 0, T); }).find("touches"), std::string::npos);
  EXPECT_NO_THROW(make_move_command(m, from, to, 0, 4.0));  // slow enough for both: the straight path
}

TEST(PathMemo, GivesTheAnswersOfTheCheckAndChecksEachPairOnce) {
  const Model m = small_model();
  PathMemo memo(m);
  const JointVector free0 = small_q(0, 0, 0, 0), free1 = small_q(0.3, 0.8, -0.3, -0.8);
  const JointVector hit0 = small_q(-kHalfPi, kHalfPi, 0, 0), hit1 = small_q(-kHalfPi, -kHalfPi, 0, 0);
  const std::array<Seconds, kArms> p{2.0, 2.0};
  EXPECT_FALSE(memo.check(free0, free1, p));
  EXPECT_TRUE(memo.check(hit0, hit1, p));
  EXPECT_EQ(memo.check(hit0, hit1, p)->first, find_path_collision(m, hit0, hit1)->first);
  EXPECT_EQ(memo.size(), 2u);
  EXPECT_EQ(memo.hits(), 1u);
  EXPECT_NO_THROW(make_move_command(m, free0, free1, 0, 2, {}, memo));
  EXPECT_THROW(make_move_command(m, hit0, hit1, 0, 2, {}, memo), Error);
  EXPECT_EQ(memo.size(), 2u);
  EXPECT_EQ(memo.hits(), 3u);
  EXPECT_NO_THROW(make_move_command(Model(m), free0, free1, 0, 2, {}, memo));  // a copy is the same model
  Model other = small_model();
  other.arms[1].joints[1].link_geometry[0].radius = 0.08;
  EXPECT_FALSE(same_geometry(m, other));
  EXPECT_THROW(make_move_command(other, free0, free1, 0, 2, {}, memo), Error);  // bound to its geometry
  CommandConfig finer;
  finer.collision.path_step_rad = 0.01;
  EXPECT_THROW(make_move_command(m, free0, free1, 0, 2, finer, memo), Error);  // and to its collision config
}

TEST(MinJerk, ProfileValues) {
  EXPECT_DOUBLE_EQ(min_jerk_position(0.0), 0.0);
  EXPECT_DOUBLE_EQ(min_jerk_position(1.0), 1.0);
  EXPECT_DOUBLE_EQ(min_jerk_position(0.5), 0.5);
  EXPECT_DOUBLE_EQ(min_jerk_velocity(0.5), kMinJerkPeakVelocity);
  EXPECT_DOUBLE_EQ(min_jerk_velocity(0.0), 0.0);
  EXPECT_DOUBLE_EQ(min_jerk_velocity(1.0), 0.0);
}

}  // namespace
}  // namespace robodance::robot
