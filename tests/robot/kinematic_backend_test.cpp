// Tests for robot/kinematic_backend.cpp: the JTAS + saturated servos simulator.
#include "robodance/robot/kinematic_backend.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robot/small_model.hpp"

namespace robodance::robot {
namespace {

using test::small_model;
using test::small_q;

Seconds four_beats(double bpm) { return 4.0 * 60.0 / bpm; }

MoveResult move(KinematicBackend& b, const JointVector& target, Seconds start_s, Seconds duration_s) {
  return b.execute(make_move_command(b.model(), b.observe(), target, start_s, duration_s));
}

TEST(KinematicBackend, ASmallMoveIsReachedAt80Bpm) {
  KinematicBackend b(small_model());
  b.go_to(small_q(0, 0, 0, 0));
  const JointVector target = small_q(0.5, 0.8, -0.5, -0.8);
  const MoveResult r = move(b, target, 0.0, four_beats(80));
  EXPECT_TRUE(r.reached[0]);
  EXPECT_TRUE(r.reached[1]);
  EXPECT_TRUE(r.fault.empty()) << r.fault;
  EXPECT_LT((r.q_end - target).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_EQ(r.q_end, b.observe());
  EXPECT_DOUBLE_EQ(b.now(), 3.0);
}

TEST(KinematicBackend, ALargeShoulderMoveIsNotReachedAt180Bpm) {
  // 2.5 rad on a 1.5 rad/s joint needs 1.875 * 2.5 / 1.5 = 3.1 s; 4 beats at 180 BPM are 1.33 s.
  // Both arms turn the same way, 1 rad apart, so they never meet.
  KinematicBackend b(small_model());
  b.go_to(small_q(1.5, 0, 0.5, 0));
  const MoveResult r = move(b, small_q(-1.0, 0, -2.0, 0), 0.0, four_beats(180));
  EXPECT_FALSE(r.reached[0]);
  EXPECT_FALSE(r.reached[1]);
  EXPECT_TRUE(r.fault.empty()) << r.fault;  // slowed, not aborted: it is still on its way
  EXPECT_GT(r.q_end[0], 0.0);
  EXPECT_LT(r.q_end[0], 1.5);
}

TEST(KinematicBackend, OneArmOnlyReachesWhenOnlyItsMoveFits) {
  KinematicBackend b(small_model());
  b.go_to(small_q(0, 0, 0.5, 0));
  // Left: 0.3 rad (0.4 s); right: 2.5 rad (3.3 s) in 1.33 s.
  const MoveResult r = move(b, small_q(0.3, 0, -2.0, 0), 0.0, four_beats(180));
  EXPECT_TRUE(r.reached[0]);
  EXPECT_FALSE(r.reached[1]);
}

TEST(KinematicBackend, AMoveThatJustFitsIsReachedAndOneThatIsSlowedIsNot) {
  const Model m = small_model();
  // 1.7 rad on j0: the velocity rule needs 2.24 s.
  const JointVector from = small_q(1.2, 0, 0.5, 0), to = small_q(-0.5, 0, -1.2, 0);
  const double needed = min_profile_duration(m, from, to);
  EXPECT_NEAR(needed, 1.875 * 1.7 / (0.95 * 1.5), 1e-12);
  // 0.6 s short of the profile the quintic is at 88 % (0.21 rad to go); just
  // 0.3 s short it would be at 98 %, 0.03 rad from the pose: that counts as reached.
  for (double T : {needed + 0.05, needed - 0.6}) {
    KinematicBackend b(m);
    b.go_to(from);
    const MoveResult r = move(b, to, 0.5, T);
    EXPECT_EQ(r.reached[0], T > needed) << "T " << T;
    EXPECT_EQ(r.reached[1], T > needed) << "T " << T;
  }
}

TEST(KinematicBackend, TheServoNeverExceedsItsVelocityAccelerationOrPositionLimits) {
  const Model m = small_model();
  KinematicBackend b(m);
  b.set_recording(100.0);
  b.go_to(small_q(1.5, -2.0, -1.5, 2.0));
  std::vector<JointSample> trace;
  // A fast tempo (slowed profiles, moves cut off mid-way), a move to the joint limits, and back.
  for (const JointVector& t : {small_q(-0.5, 2.0, 0.5, -2.0), small_q(2.0, 0.0, -2.0, 0.0), small_q(0, 0, 0, 0)}) {
    const MoveResult r = move(b, t, b.now(), four_beats(180));
    trace.insert(trace.end(), r.trace.begin(), r.trace.end());
  }
  const MoveResult last = move(b, small_q(0, 0, 0, 0), b.now(), 3.0);
  trace.insert(trace.end(), last.trace.begin(), last.trace.end());
  ASSERT_GT(trace.size(), 500u);
  const double dt = 0.01;
  for (std::size_t k = 0; k < trace.size(); ++k) {
    for (int j = 0; j < m.nq(); ++j) {
      const JointLimits& l = m.limits(j);
      ASSERT_GE(trace[k].q[j], l.lower) << k;
      ASSERT_LE(trace[k].q[j], l.upper) << k;
      if (k >= 1) {
        const double v = (trace[k].q[j] - trace[k - 1].q[j]) / dt;
        ASSERT_LE(std::abs(v), l.velocity * (1 + 1e-9)) << "sample " << k << " joint " << j;
      }
      if (k >= 2) {
        const double a = (trace[k].q[j] - 2 * trace[k - 1].q[j] + trace[k - 2].q[j]) / (dt * dt);
        ASSERT_LE(std::abs(a), l.acceleration * (1 + 1e-6)) << "sample " << k << " joint " << j;
      }
    }
  }
  EXPECT_LT(trace.back().q.cwiseAbs().maxCoeff(), 1e-3);  // arrived, within the servo's lag
}

TEST(KinematicBackend, RecordsAContinuous100HzTraceAcrossMoves) {
  KinematicBackend b(small_model());
  b.set_recording(100.0);
  b.go_to(small_q(0, 0, 0, 0));
  const MoveResult r1 = move(b, small_q(0.3, 0.3, 0, 0), 0.5, 1.0);  // waits 0.5 s for the stamp
  const MoveResult r2 = move(b, small_q(0, 0, 0, 0), 1.5, 1.0);
  ASSERT_EQ(r1.trace.size(), 150u);  // [0, 1.5) s
  ASSERT_EQ(r2.trace.size(), 100u);  // [1.5, 2.5) s
  EXPECT_DOUBLE_EQ(r1.trace.front().t_s, 0.0);
  EXPECT_NEAR(r2.trace.front().t_s, 1.5, 1e-12);
  for (std::size_t k = 0; k < r1.trace.size(); ++k) EXPECT_NEAR(r1.trace[k].t_s, 0.01 * double(k), 1e-9);
  // Still while waiting for the stamp, moving after it.
  EXPECT_EQ(r1.trace[49].q, small_q(0, 0, 0, 0));
  EXPECT_GT(r1.trace[100].q[0], 0.1);
}

TEST(KinematicBackend, APathToleranceViolationAbortsTheArmWhichHolds) {
  // A shoulder that can barely accelerate lags its command by more than 0.35 rad.
  KinematicBackend b(small_model(0.2));
  b.go_to(small_q(0, 0, 0, 0));
  const MoveResult r = move(b, small_q(1.0, 0, 0, 0), 0.0, 1.5);
  EXPECT_NE(r.fault.find("left arm: path tolerance violated"), std::string::npos) << r.fault;
  EXPECT_NE(r.fault.find("left_j0"), std::string::npos) << r.fault;
  EXPECT_EQ(r.fault.find("right arm"), std::string::npos) << r.fault;
  EXPECT_FALSE(r.reached[0]);
  EXPECT_TRUE(r.reached[1]);
  // Holding: after the abort the arm stops near where it was, it does not go on to the target.
  const double at_end = r.q_end[0];
  const MoveResult wait = move(b, b.observe(), b.now(), 10.0);
  EXPECT_LT(std::abs(wait.q_end[0] - at_end), 0.2);
  EXPECT_LT(wait.q_end[0], 0.5);
}

TEST(KinematicBackend, RefusesCommandsFromThePastOrFromElsewhere) {
  const Model m = small_model();
  KinematicBackend b(m);
  b.go_to(small_q(0, 0, 0, 0));
  move(b, small_q(0.1, 0, 0, 0), 0.0, 1.0);
  EXPECT_THROW(b.execute(make_move_command(m, b.observe(), small_q(0, 0, 0, 0), 0.5, 1.0)), Error);  // before the clock
  const MoveCommand stale = make_move_command(m, small_q(0, 0, 0, 0), small_q(0.2, 0, 0, 0), 1.0, 1.0);
  try {
    b.execute(stale);
    FAIL() << "a command checked from another position was executed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("left_j0"), std::string::npos) << e.what();
  }
  // A command can only come from the gate; one made for another robot has the wrong size.
  const Model other = baxter();
  const JointVector rest = baxter_poses().poses[0].q;
  EXPECT_THROW(b.execute(make_move_command(other, rest, rest, 1.0, 1.0)), Error);
  EXPECT_THROW(b.go_to(small_q(0, 3.0, 0, 0)), Error);
}

TEST(KinematicBackend, AnUnreachedMoveCarriesOnUntilTheNextStamp) {
  // Like the JTAS: the goal in force runs on between the deadline and the next
  // goal's stamp. So a command made at the deadline but stamped 4 s later no
  // longer starts where it was checked from: refused, and nothing changes.
  const Model m = small_model();
  KinematicBackend b(m);
  b.go_to(small_q(1.5, 0, 0.5, 0));
  const JointVector target = small_q(-1.0, 0, -2.0, 0);
  const MoveResult r = move(b, target, 0.0, 1.0);
  ASSERT_FALSE(r.reached[0]);
  const JointVector at_deadline = b.observe();
  try {
    b.execute(make_move_command(m, at_deadline, target, 5.0, 1.0));
    FAIL() << "a command made while the arm was still moving was executed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at the stamp 5 s"), std::string::npos) << e.what();
  }
  EXPECT_EQ(b.observe(), at_deadline);
  EXPECT_DOUBLE_EQ(b.now(), 1.0);
  // Stamped now, it takes over from where the arm is.
  const MoveResult next = move(b, target, b.now(), 4.0);
  EXPECT_TRUE(next.reached[0]);
  EXPECT_TRUE(next.reached[1]);
}

TEST(KinematicBackend, TheSameCommandsGiveTheSameMotion) {
  auto run = [] {
    KinematicBackend b(small_model());
    b.go_to(small_q(0, 0, 0, 0));
    move(b, small_q(1.2, 0.4, -1.2, 0), 0.0, 1.2);
    return move(b, small_q(-0.5, 1.0, 0.5, -1.0), b.now(), 1.2).q_end;
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace robodance::robot
