// Tests for learn/move.cpp: the one move step (gate -> backend -> reward)
// that learning, the choreography, the live dancer and the re-simulation share.
#include "robodance/learn/move.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <type_traits>

#include "robodance/error.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robot/small_model.hpp"

namespace robodance::learn {
namespace {

using robot::JointVector;
using test::small_model;
using test::small_q;

// The gate is the only door to a command: nothing else can make or change one.
static_assert(!std::is_default_constructible_v<robot::MoveCommand>);
static_assert(!std::is_copy_assignable_v<robot::MoveCommand>);
static_assert(!std::is_constructible_v<robot::MoveCommand, JointVector, Seconds, Seconds, JointVector,
                                       std::array<Seconds, robot::kArms>>);

TEST(PlayMove, AMoveThatFitsIsExecutedAndEarnsTwo) {
  const robot::Model m = small_model();
  robot::KinematicBackend b(m);
  const JointVector home = small_q(0, 0, 0, 0);
  b.go_to(home);
  robot::PathMemo paths(m);
  const MoveRecord r = play_move(b, home, small_q(0.3, 0.8, -0.3, -0.8), 0.5, 3.0, {}, paths);
  ASSERT_FALSE(r.refused());
  ASSERT_TRUE(r.command.has_value());
  EXPECT_EQ(r.command->start_s, 0.5);
  EXPECT_EQ(r.command->duration_s, 3.0);
  EXPECT_EQ(r.outcome, Outcome::both);
  EXPECT_EQ(r.reward, 2.0);
  EXPECT_DOUBLE_EQ(b.now(), 3.5);  // ran to its deadline
}

TEST(PlayMove, OneArmThatCannotArriveEarnsOne) {
  // home -> open moves each j0 by 1.4 rad: 1.84 s at the velocity rule. In
  // 1.33 s (4 beats at 180 BPM) neither arm arrives; with only the left arm
  // moving that far, the right arm's small move still does.
  const robot::Model m = small_model();
  robot::KinematicBackend b(m);
  const JointVector home = small_q(0, 0, 0, 0);
  b.go_to(home);
  robot::PathMemo paths(m);
  const MoveRecord r = play_move(b, home, small_q(1.4, 0.0, -0.3, 0.0), 0.0, 4.0 * 60.0 / 180.0, {}, paths);
  ASSERT_FALSE(r.refused());
  EXPECT_FALSE(r.result.reached[0]);
  EXPECT_TRUE(r.result.reached[1]);
  EXPECT_EQ(r.outcome, Outcome::one);
  EXPECT_EQ(r.reward, 1.0);
}

TEST(PlayMove, ACollidingPathIsRefusedNotSentAndEarnsMinusOne) {
  // The left arm along -y sweeping its link 1 through the right arm
  // (small_model.hpp): both ends free, the path not.
  const robot::Model m = small_model();
  robot::KinematicBackend b(m);
  const double h = std::numbers::pi / 2;
  const JointVector from = small_q(-h, h, 0, 0), to = small_q(-h, -h, 0, 0);
  b.go_to(from);
  robot::PathMemo paths(m);
  const MoveRecord r = play_move(b, from, to, 0.0, 3.0, {}, paths);
  ASSERT_TRUE(r.refused());
  EXPECT_FALSE(r.command.has_value());
  EXPECT_EQ(r.outcome, Outcome::refused);
  EXPECT_EQ(r.reward, -1.0);
  EXPECT_EQ(b.now(), 0.0);            // nothing ran
  EXPECT_EQ(b.observe(), from);
  // A wider gate refuses more: the user's margin is the one applied.
  robot::CommandConfig wide;
  wide.collision.margin_m = 0.5;
  robot::PathMemo wide_paths(m, wide.collision);
  EXPECT_TRUE(play_move(b, small_q(0, 0, 0, 0), small_q(0.3, 0.0, 0.0, 0.0), 0.0, 3.0, wide, wide_paths).refused());
}

TEST(PlayMove, WhatElseTheGateOrTheBackendRejectsIsAnError) {
  const robot::Model m = small_model();
  robot::KinematicBackend b(m);
  const JointVector home = small_q(0, 0, 0, 0);
  b.go_to(home);
  robot::PathMemo paths(m);
  EXPECT_THROW(play_move(b, home, small_q(3.0, 0, 0, 0), 0.0, 3.0, {}, paths), Error);  // outside the limits
  EXPECT_THROW(play_move(b, home, small_q(0.3, 0, 0, 0), 0.0, 0.0, {}, paths), Error);  // no duration
  robot::CommandConfig other;
  other.collision.margin_m = 0.1;
  EXPECT_THROW(play_move(b, home, small_q(0.3, 0, 0, 0), 0.0, 3.0, other, paths), Error);  // memo of another gate
  play_move(b, home, small_q(0.3, 0, 0, 0), 0.0, 3.0, {}, paths);
  EXPECT_THROW(play_move(b, b.observe(), home, 1.0, 3.0, {}, paths), Error);  // before the backend's clock
}

TEST(Backend, ASimulatorHasNoClockToTieAndNoSettleTime) {
  robot::KinematicBackend b(small_model());
  robot::Backend& any = b;
  EXPECT_FALSE(any.real_time());
  EXPECT_EQ(any.settle_s(), 0.0);
  EXPECT_THROW(any.set_clock([] { return 0.0; }), Error);
}

}  // namespace
}  // namespace robodance::learn
