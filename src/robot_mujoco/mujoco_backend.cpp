#include "robodance/robot_mujoco/mujoco_backend.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "robodance/error.hpp"
#include "robot_groups.hpp"

namespace robodance::robot {
namespace {

const char* const kWhat = "mujoco backend";
constexpr double kTimeEpsilon = 1e-9;  // as the kinematic backend: sums of beat times

}  // namespace

MujocoBackend::MujocoBackend(Model model, const MujocoConfig& cfg) : model_(std::move(model)), cfg_(cfg) {
  const int n = model_.nq();
  if (n == 0) throw Error(kWhat, "the model has no joints");
  if (!(cfg_.mjcf.timestep_s > 0.0) || !(cfg_.servo_bandwidth_hz > 0.0) || !(cfg_.servo_damping_ratio > 0.0))
    throw Error(kWhat, "timestep_s, servo_bandwidth_hz and servo_damping_ratio must be positive");
  if (2.0 * std::numbers::pi * cfg_.servo_bandwidth_hz * cfg_.mjcf.timestep_s > 0.2)
    throw Error(kWhat, "servo bandwidth too high for the timestep (w dt above 0.2 makes the explicit PD ring)");
  cfg_.follower.validate(kWhat);

  m_ = cfg_.urdf_path.empty() ? compile_model(model_, cfg_.mjcf) : compile_urdf(cfg_.urdf_path, model_, cfg_.mjcf);
  d_.reset(mj_makeData(m_.get()));
  if (!d_) throw Error(kWhat, "MuJoCo cannot allocate its data");

  std::vector<char> is_model_joint(std::size_t(m_->njnt), 0);
  for (int i = 0; i < n; ++i) {
    const Joint& j = model_.joint(i);
    const int id = mj_name2id(m_.get(), mjOBJ_JOINT, j.name.c_str());
    if (id < 0 || (m_->jnt_type[id] != mjJNT_HINGE))
      throw Error(kWhat, "the MuJoCo model has no hinge joint " + j.name);
    is_model_joint[std::size_t(id)] = 1;
    qadr_.push_back(m_->jnt_qposadr[id]);
    dadr_.push_back(m_->jnt_dofadr[id]);
    effort_.push_back(j.limits.effort > 0.0 ? j.limits.effort : 1e9);
  }
  for (int id = 0; id < m_->njnt; ++id)
    if (!is_model_joint[std::size_t(id)] && (m_->jnt_type[id] == mjJNT_HINGE || m_->jnt_type[id] == mjJNT_SLIDE)) {
      extra_qadr_.push_back(m_->jnt_qposadr[id]);
      extra_dadr_.push_back(m_->jnt_dofadr[id]);
      extra_hold_.push_back(m_->qpos0[m_->jnt_qposadr[id]]);
    }
  q_meas_.assign(std::size_t(n), 0.0);
  JointVector mid(n);
  for (int i = 0; i < n; ++i) mid[i] = 0.5 * (model_.limits(i).lower + model_.limits(i).upper);
  follower_ = std::make_unique<TrajectoryFollower>(model_, cfg_.follower, mid);
  go_to(mid);
}

MujocoBackend::~MujocoBackend() = default;

JointVector MujocoBackend::observe() {
  JointVector q(model_.nq());
  for (int i = 0; i < model_.nq(); ++i) q[i] = d_->qpos[qadr_[std::size_t(i)]];
  return q;
}

Seconds MujocoBackend::now() const { return clock_s_; }

void MujocoBackend::go_to(const JointVector& q) {
  model_.check_within_limits(q, std::string(kWhat) + ": go_to");
  mj_resetData(m_.get(), d_.get());
  for (int i = 0; i < model_.nq(); ++i) d_->qpos[qadr_[std::size_t(i)]] = q[i];
  mj_forward(m_.get(), d_.get());
  follower_->hold(q);
  clock_s_ = 0.0;
  next_record_k_ = 0.0;
}

void MujocoBackend::stop() {
  mju_zero(d_->qvel, m_->nv);
  mj_forward(m_.get(), d_.get());
  follower_->hold(observe());
}

void MujocoBackend::measured(std::vector<double>& q) const {
  for (std::size_t i = 0; i < qadr_.size(); ++i) q[i] = d_->qpos[qadr_[i]];
}

void MujocoBackend::set_recording(double hz) {
  if (!std::isfinite(hz) || hz < 0.0) throw Error(kWhat, "recording rate must be >= 0 Hz");
  record_hz_ = hz;
}

MoveResult MujocoBackend::execute(const MoveCommand& cmd) {
  check_move_command(model_, cmd, clock_s_, kWhat);
  // Checked now, not at the stamp as the kinematic backend does: MuJoCo's
  // state cannot be put back cheaply if the arms were elsewhere by then.
  if (const std::string why = from_mismatch(model_, cmd, observe(), clock_s_, cfg_.follower.from_tolerance_rad);
      !why.empty())
    throw Error(kWhat, why);

  MoveResult res;
  std::vector<JointSample>* trace = record_hz_ > 0.0 ? &res.trace : nullptr;
  std::string fault;
  contact_ = false;
  last_contact_.clear();
  // MuJoCo counts its warnings (a bad acceleration resets the simulation):
  // any new one during this move is a fault of the move.
  std::array<int, mjNWARNING> warnings0{};
  for (int w = 0; w < mjNWARNING; ++w) warnings0[std::size_t(w)] = d_->warning[w].number;
  const Seconds start = std::max(cmd.start_s, clock_s_);
  advance_to(start, trace, fault);

  // The client computed the goals from the position it measured (cmd.from),
  // with the stamp it asked for: a late start shifts nothing but the stamp.
  follower_->start(model_, observe(), cmd, start);
  advance_to(start + cmd.duration_s, trace, fault);

  res.q_end = observe();
  res.reached = reached(model_, res.q_end, cmd.target, cfg_.follower.reach_tolerance_rad);
  for (int w = 0; w < mjNWARNING; ++w) {
    const int more = d_->warning[w].number - warnings0[std::size_t(w)];
    if (more <= 0) continue;
    std::ostringstream m;
    m << (fault.empty() ? "" : "; ") << "MuJoCo warning: " << mju_warningText(w, d_->warning[w].lastinfo)
      << " (" << more << (more == 1 ? " time)" : " times)");
    fault += m.str();
  }
  res.contact = contact_;
  res.fault = fault;
  return res;
}

void MujocoBackend::physics_step(double dt) {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  m->opt.timestep = dt;
  mj_step1(m, d);  // positions and velocities: qM and qfrc_bias at this state
  const double w = 2.0 * std::numbers::pi * cfg_.servo_bandwidth_hz;
  const double kp = w * w, kd = 2.0 * cfg_.servo_damping_ratio * w;
  const int n = model_.nq();
  for (int i = 0; i < n; ++i) {
    const std::size_t u = std::size_t(i);
    const int dof = dadr_[u];
    const double inertia = d->qM[m->dof_Madr[dof]];
    const double e = follower_->r()[u] - d->qpos[qadr_[u]];
    const double edot = follower_->v_ff()[u] - d->qvel[dof];
    const double tau = inertia * (kp * e + kd * edot) + d->qfrc_bias[dof];
    d->qfrc_applied[dof] = std::clamp(tau, -effort_[u], effort_[u]);
  }
  for (std::size_t k = 0; k < extra_dadr_.size(); ++k) {  // joints the dance does not move hold still
    const int dof = extra_dadr_[k];
    const double inertia = d->qM[m->dof_Madr[dof]];
    d->qfrc_applied[dof] = inertia * (kp * (extra_hold_[k] - d->qpos[extra_qadr_[k]]) - kd * d->qvel[dof]) +
                           d->qfrc_bias[dof];
  }
  mj_step2(m, d);
  simulated_s_ += dt;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if (con.exclude != 0 || con.dist > -cfg_.contact_depth_m) continue;
    if (!contact_) {
      const char* b1 = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[con.geom1]);
      const char* b2 = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[con.geom2]);
      last_contact_ = std::string(b1 ? b1 : "?") + " / " + (b2 ? b2 : "?");
    }
    contact_ = true;
  }
}

void MujocoBackend::record_until(Seconds t, std::vector<JointSample>& trace) {
  // Samples at k / hz in [t_prev_, t), interpolated between the two states.
  const double hz = record_hz_;
  next_record_k_ = std::max(next_record_k_, std::ceil(t_prev_ * hz - kTimeEpsilon));
  for (; next_record_k_ / hz < t - kTimeEpsilon; next_record_k_ += 1.0) {
    const double ts = next_record_k_ / hz;
    const double f = t > t_prev_ ? std::clamp((ts - t_prev_) / (t - t_prev_), 0.0, 1.0) : 0.0;
    JointSample s{ts, JointVector(model_.nq())};
    for (int i = 0; i < model_.nq(); ++i)
      s.q[i] = (1.0 - f) * q_prev_[i] + f * d_->qpos[qadr_[std::size_t(i)]];
    trace.push_back(std::move(s));
  }
}

void MujocoBackend::advance_to(Seconds t_end, std::vector<JointSample>* trace, std::string& fault) {
  const double dt_max = cfg_.mjcf.timestep_s;
  q_prev_.resize(model_.nq());
  while (clock_s_ < t_end - kTimeEpsilon) {
    // Steps end on the JTAS ticks and on t_end, so a command change falls on a step boundary.
    follower_->update(clock_s_);
    double next = std::min({t_end, clock_s_ + dt_max, follower_->next_change_s(clock_s_)});
    if (next - clock_s_ < 1e-7) next = std::min(t_end, clock_s_ + dt_max);  // never a degenerate step
    measured(q_meas_);
    follower_->check_path(clock_s_, q_meas_.data(), fault);
    t_prev_ = clock_s_;
    if (trace)
      for (int i = 0; i < model_.nq(); ++i) q_prev_[i] = d_->qpos[qadr_[std::size_t(i)]];
    physics_step(next - clock_s_);
    clock_s_ = next;
    if (trace) record_until(clock_s_, *trace);
  }
  m_->opt.timestep = dt_max;
  if (clock_s_ < t_end) clock_s_ = t_end;
}

}  // namespace robodance::robot
