/// \file mujoco_backend.hpp
/// The physics backend ("mujoco"): the same Joint Trajectory Action Server as
/// the kinematic backend (trajectory.hpp, goal_points() of each command)
/// driving torque-limited PD position servos on a MuJoCo 2.2.2 model of the
/// robot, with gravity, inertia, joint damping and contacts.
///
/// Per physics step (MujocoConfig::timestep_s, implicit integrator):
///     e    = commanded - q,   edot = commanded_velocity - qdot   (JTAS 100 Hz commands)
///     tau  = M_ii (w^2 e + 2 zeta w edot) + qfrc_bias             (PD + gravity/Coriolis compensation)
///     tau  = clamp(tau, +-effort limit)
/// applied as qfrc_applied (no MJCF actuators, so a URDF model works the
/// same). M_ii, the joint's own inertia from MuJoCo's mass matrix, makes every
/// joint, from the shoulder to the wrist, a second-order servo of the same
/// bandwidth w = 2 pi servo_bandwidth_hz. Gravity compensation as
/// qfrc_applied = qfrc_bias is how Baxter's own controllers behave (MuJoCo
/// 2.2.2 has no gravity-compensation flag).
///
/// Contacts: arm against arm and arm against body (see mujoco_model.hpp);
/// any contact during a move makes MoveResult::contact true (the learner
/// gives -1), last_contact() names the pair. The move goes on: the contact
/// forces push the arms apart as they would the real robot's.
///
/// "Reached", the JTAS path tolerance and the clock follow the kinematic
/// backend (kinematic_backend.hpp): same reach tolerance (0.05 rad), same
/// abort on a 0.35 rad tracking error, clock 0 after go_to().
///
/// \example
///   robot::MujocoBackend sim(robot::baxter());
///   sim.go_to(poses.poses[0].q);
///   auto r = sim.execute(robot::make_move_command(sim.model(), sim.observe(), poses.poses[3].q, 0.0, 2.0));
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "robodance/robot/backend.hpp"
#include "robodance/robot/follower.hpp"
#include "robodance/robot/trajectory.hpp"
#include "robodance/robot_mujoco/mujoco_model.hpp"

namespace robodance::robot {

struct MujocoConfig {
  MjcfConfig mjcf;                       ///< timestep, armature, damping of the generated model
  std::string urdf_path;                 ///< non-empty: simulate this URDF (MuJoCo's reader) instead of make_mjcf()
  double servo_bandwidth_hz = 5.0;       ///< w / 2 pi of each joint's PD servo
  double servo_damping_ratio = 1.0;      ///< zeta: critically damped, no overshoot at the pose
  FollowerConfig follower;               ///< the trajectory server and the verdict, as every plant's
  /// Contacts shallower than this [m] do not count (MuJoCo reports touching
  /// pairs at distance 0; a graze of a tenth of a millimetre is numerical).
  double contact_depth_m = 1e-4;
};

class MujocoBackend final : public Backend {
 public:
  /// Compiles the model (or cfg.urdf_path with `model` loaded from the same
  /// URDF). Starts at rest at the middle of every joint's range, clock 0.
  /// Throws Error naming the model and MuJoCo's message.
  explicit MujocoBackend(Model model, const MujocoConfig& cfg = {});
  ~MujocoBackend() override;
  MujocoBackend(const MujocoBackend&) = delete;
  MujocoBackend& operator=(const MujocoBackend&) = delete;

  std::string name() const override { return "mujoco"; }
  const Model& model() const override { return model_; }
  JointVector observe() override;
  /// Places the arms at q (within the limits, else Error), at rest; clock 0.
  void go_to(const JointVector& q) override;
  /// Throws Error("mujoco backend: ...") as KinematicBackend::execute does.
  MoveResult execute(const MoveCommand& cmd) override;
  /// The servos hold where the arms are now; velocities to zero.
  void stop() override;
  void set_recording(double hz) override;

  Seconds now() const;
  const MujocoConfig& config() const { return cfg_; }
  /// "left_w1 / body0_torso" for the first contact of the last move ("" if none).
  const std::string& last_contact() const { return last_contact_; }
  /// Simulated seconds stepped since construction (for speed measurements).
  Seconds simulated_s() const { return simulated_s_; }

  /// The MuJoCo model and data, for rendering (read-only use; mj_forward on
  /// a copy of the data is the caller's business).
  const mjModel_* mj_model() const { return m_.get(); }
  const mjData_* mj_data() const { return d_.get(); }
  /// qpos address of each Model joint (model.nq() entries).
  const std::vector<int>& qpos_address() const { return qadr_; }

 private:
  void advance_to(Seconds t_end, std::vector<JointSample>* trace, std::string& fault);
  void physics_step(double dt);
  void record_until(Seconds t, std::vector<JointSample>& trace);
  void measured(std::vector<double>& q) const;

  const Model model_;
  const MujocoConfig cfg_;
  MjModelPtr m_;
  MjDataPtr d_;
  std::vector<int> qadr_, dadr_;          ///< qpos / qvel address per Model joint
  std::vector<int> extra_qadr_, extra_dadr_;  ///< hinge/slide joints not in the Model (URDF: head, fingers)
  std::vector<double> extra_hold_;
  std::vector<double> effort_;

  // State (the physics state lives in d_).
  Seconds clock_s_ = 0.0;                 ///< exact clock (d_->time drifts by rounding)
  double record_hz_ = 0.0;
  std::unique_ptr<TrajectoryFollower> follower_;  ///< made once the model is compiled
  std::vector<double> q_meas_;            ///< scratch: the Model joints' positions
  bool contact_ = false;
  std::string last_contact_;
  Seconds simulated_s_ = 0.0;
  JointVector q_prev_;                    ///< before the last step, for interpolated recording
  Seconds t_prev_ = 0.0;
  double next_record_k_ = 0.0;
};

}  // namespace robodance::robot
