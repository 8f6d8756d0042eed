// Tests for src/robot_mujoco/mujoco_backend.cpp: the physics backend reaches,
// misses and collides where it should, and agrees with the kinematic backend.
#include "robodance/robot_mujoco/mujoco_backend.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <limits>
#include <optional>

#include "robodance/error.hpp"
#include "robodance/robot/collision.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/poses.hpp"
#include "robot/small_model.hpp"
#include "support/test_support.hpp"

namespace robodance::robot {
namespace {

constexpr Radians kReach = 0.05;  // FollowerConfig::reach_tolerance_rad

Seconds four_beats(Bpm bpm) { return 4.0 * 60.0 / bpm; }

int paper_reward(const MoveResult& r) {
  if (r.contact) return -1;
  const int n = int(r.reached[0]) + int(r.reached[1]);
  return n == 2 ? 2 : n == 1 ? 1 : -1;
}

class MujocoBackendTest : public ::testing::Test {
 protected:
  Model model = baxter();
  PoseSet poses = baxter_poses();
  MujocoBackend sim{model};
  const JointVector& pose(const char* name) { return poses.poses.at(std::size_t(poses.index_of(name))).q; }
};

TEST_F(MujocoBackendTest, StartsAtRestMidRangeAndPlacesTheArms) {
  EXPECT_EQ(sim.name(), "mujoco");
  const JointVector q0 = sim.observe();
  for (int i = 0; i < model.nq(); ++i)
    EXPECT_NEAR(q0[i], 0.5 * (model.limits(i).lower + model.limits(i).upper), 1e-12) << model.joint(i).name;
  sim.go_to(pose("home"));
  EXPECT_EQ(sim.now(), 0.0);
  EXPECT_LT((sim.observe() - pose("home")).cwiseAbs().maxCoeff(), 1e-12);
  JointVector outside = pose("home");
  outside[3] = 3.0;  // left_e1's upper limit is 2.618
  EXPECT_THROW(sim.go_to(outside), Error);
}

TEST_F(MujocoBackendTest, HoldsAPoseAgainstGravity) {
  sim.go_to(pose("arms_out"));  // outstretched: the largest gravity torque on s1
  MoveResult r = sim.execute(make_move_command(model, sim.observe(), pose("arms_out"), 0.0, 2.0));
  EXPECT_TRUE(r.reached[0] && r.reached[1]);
  EXPECT_LT((r.q_end - pose("arms_out")).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_FALSE(r.contact);
  EXPECT_NEAR(sim.now(), 2.0, 1e-9);
}

TEST_F(MujocoBackendTest, ReachesAReachablePoseAtSlowTempo) {
  sim.go_to(pose("home"));
  sim.set_recording(50.0);
  const MoveCommand cmd = make_move_command(model, sim.observe(), pose("arms_up"), 0.0, four_beats(80));
  ASSERT_LE(std::max(cmd.profile_s[0], cmd.profile_s[1]), cmd.duration_s + 1e-9);  // the gate did not slow it
  const MoveResult r = sim.execute(cmd);
  EXPECT_TRUE(r.reached[0]);
  EXPECT_TRUE(r.reached[1]);
  EXPECT_FALSE(r.contact);
  EXPECT_TRUE(r.fault.empty()) << r.fault;
  EXPECT_LT((r.q_end - pose("arms_up")).cwiseAbs().maxCoeff(), kReach);
  // The trace: 50 Hz over the 3 s move, starting at home, moving monotonically away.
  ASSERT_EQ(r.trace.size(), 150u);
  EXPECT_NEAR(r.trace.front().t_s, 0.0, 1e-9);
  EXPECT_NEAR(r.trace.back().t_s, 149.0 / 50.0, 1e-9);
  EXPECT_LT((r.trace.front().q - pose("home")).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT((r.trace[75].q - pose("home")).cwiseAbs().maxCoeff(), 0.3);
}

TEST_F(MujocoBackendTest, MissesAPoseTooFarForTheTempo) {
  // Left w0 (the forearm roll) across its range: 6 rad at <= 0.95 * 4 rad/s
  // needs a quintic of 1.875 * 6 / 3.8 = 2.96 s; 4 beats at 150 BPM are 1.6 s.
  JointVector from = pose("home"), to = pose("home");
  from[4] = -3.0;
  to[4] = 3.0;
  ASSERT_FALSE(find_path_collision(model, from, to).has_value());
  sim.go_to(from);
  const MoveCommand cmd = make_move_command(model, from, to, 0.0, four_beats(150));
  EXPECT_NEAR(cmd.profile_s[0], 1.875 * 6.0 / (0.95 * 4.0), 1e-6);
  const MoveResult r = sim.execute(cmd);
  EXPECT_FALSE(r.reached[0]);  // the left arm is still on its way
  EXPECT_TRUE(r.reached[1]);   // the right arm had nothing to do
  EXPECT_FALSE(r.contact);
  EXPECT_GT(std::abs(r.q_end[4] - to[4]), 1.0);
  // Given the time, it gets there.
  const MoveResult r2 = sim.execute(make_move_command(model, sim.observe(), to, sim.now(), 5.0));
  EXPECT_TRUE(r2.reached[0] && r2.reached[1]);
}

TEST_F(MujocoBackendTest, ACollidingMoveIsAContact) {
  // The left wrist swung into the torso. The gate refuses this move; a gate
  // told to let capsules overlap by a metre lets it through (commands come
  // only from the gate), and the physics must see what the gate foresaw.
  JointVector target = pose("home");
  target.head(4) << 1.08833, -0.322317, 2.32796, 2.08601;
  ASSERT_TRUE(find_collision(model, target, {.margin_m = 0.0}).has_value());
  EXPECT_THROW(make_move_command(model, pose("home"), target, 0.0, 2.5), Error);
  sim.go_to(pose("home"));
  CommandConfig blind;
  blind.collision.margin_m = -1.0;
  const MoveCommand cmd = make_move_command(model, pose("home"), target, 0.0, 3.5, blind);
  ASSERT_EQ(cmd.profile_s[0], 3.5);  // within the velocity rule
  const MoveResult r = sim.execute(cmd);
  EXPECT_TRUE(r.contact);
  EXPECT_EQ(paper_reward(r), -1);
  EXPECT_NE(sim.last_contact().find("left_w"), std::string::npos) << sim.last_contact();
  EXPECT_NE(sim.last_contact().find("torso"), std::string::npos) << sim.last_contact();
  EXPECT_FALSE(r.reached[0]);  // the torso is in the way
  // A free move afterwards has no contact.
  sim.go_to(pose("home"));
  EXPECT_FALSE(sim.execute(make_move_command(model, sim.observe(), pose("arms_up"), 0.0, 3.0)).contact);
}

TEST_F(MujocoBackendTest, RefusesWhatTheKinematicBackendRefuses) {
  sim.go_to(pose("home"));
  sim.execute(make_move_command(model, sim.observe(), pose("arms_up"), 1.0, 2.0));  // the clock is now 3 s
  EXPECT_THROW(sim.execute(make_move_command(model, sim.observe(), pose("arms_out"), 1.0, 2.0)), Error);  // in the past
  const MoveCommand other = make_move_command(model, pose("home"), pose("arms_out"), 5.0, 2.0);
  EXPECT_THROW(sim.execute(other), Error);  // checked from home, the arms are up
  // A command can only come from the gate; one made for another robot has the wrong size.
  const Model small = test::small_model();
  EXPECT_THROW(sim.execute(make_move_command(small, JointVector::Zero(small.nq()), JointVector::Zero(small.nq()), 5.0, 2.0)), Error);
}

// MuJoCo's own checks (a non-finite or huge velocity, acceleration, ...)
// reset the simulation and count a warning (mjData.warning): that is a fault
// of the move, named, never a silent jump of the arms.
TEST_F(MujocoBackendTest, MujocoWarningsAreAFaultOfTheMove) {
  sim.go_to(pose("home"));
  EXPECT_EQ(sim.execute(make_move_command(model, sim.observe(), pose("arms_up"), 0.0, 3.0)).fault, "");
  // Corrupt the physics state the way an unstable simulation does.
  auto* d = const_cast<mjData_*>(sim.mj_data());
  d->qvel[0] = std::numeric_limits<double>::quiet_NaN();
  const MoveResult r = sim.execute(make_move_command(model, sim.observe(), pose("home"), 3.0, 3.0));
  EXPECT_NE(r.fault.find("MuJoCo warning: "), std::string::npos) << r.fault;
  EXPECT_NE(r.fault.find("QVEL"), std::string::npos) << r.fault;
}

TEST_F(MujocoBackendTest, AgreesWithTheKinematicBackendOnAFixedSetOfMoves) {
  KinematicBackend kin(model);
  const std::vector<std::pair<const char*, const char*>> moves = {
      {"home", "arms_up"},     {"arms_up", "arms_out"},  {"arms_out", "clap"},     {"clap", "wave_left_a"},
      {"wave_left_a", "wave_left_b"}, {"home", "disco_left"}, {"disco_left", "disco_right"}, {"robot", "robot_twist"},
      {"airplane_left", "airplane_right"}, {"flex", "cross_front"}};
  int compared = 0;
  for (Bpm bpm : {80.0, 150.0})
    for (const auto& [a, b] : moves) {
      std::optional<MoveCommand> gated;
      try {
        gated.emplace(make_move_command(model, pose(a), pose(b), 0.0, four_beats(bpm)));
      } catch (const Error&) {
        continue;  // the gate refuses it for both backends
      }
      const MoveCommand& cmd = *gated;
      kin.go_to(pose(a));
      sim.go_to(pose(a));
      const MoveResult rk = kin.execute(cmd), rs = sim.execute(cmd);
      EXPECT_EQ(paper_reward(rk), paper_reward(rs)) << a << " -> " << b << " at " << bpm << " BPM";
      EXPECT_LT((rk.q_end - rs.q_end).cwiseAbs().maxCoeff(), 0.1) << a << " -> " << b << " at " << bpm << " BPM";
      ++compared;
    }
  EXPECT_GE(compared, 16);
}

TEST(MujocoUrdfTest, SimulatesTheReferenceUrdf) {
  ROBODANCE_REQUIRE_SHARED("robots/baxter_description/urdf/baxter.urdf");
  MujocoConfig cfg;
  cfg.urdf_path = (shared_path_).string();
  const Model model = load_urdf(cfg.urdf_path, {"base", "left_gripper", "right_gripper"});
  MujocoBackend sim(model, cfg);
  const PoseSet poses = baxter_poses();
  const JointVector& home = poses.poses.at(std::size_t(poses.index_of("home"))).q;
  const JointVector& up = poses.poses.at(std::size_t(poses.index_of("arms_up"))).q;
  sim.go_to(home);
  const MoveResult r = sim.execute(make_move_command(model, sim.observe(), up, 0.0, 3.0));
  EXPECT_TRUE(r.reached[0] && r.reached[1]);
  EXPECT_FALSE(r.contact) << sim.last_contact();
}

}  // namespace
}  // namespace robodance::robot
