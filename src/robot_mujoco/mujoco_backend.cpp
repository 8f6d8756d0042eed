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
  if (cfg_.goal_points < 2) throw Error(kWhat, "goal_points must be >= 2");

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
  for (int a = 0; a < kArms; ++a) {
    arm_begin_[std::size_t(a)] = model_.arm_offset(Arm(a));
    arm_end_[std::size_t(a)] = arm_begin_[std::size_t(a)] + model_.arm_dof(Arm(a));
  }
  r_.assign(std::size_t(n), 0.0);
  v_ff_.assign(std::size_t(n), 0.0);
  JointVector mid(n);
  for (int i = 0; i < n; ++i) mid[i] = 0.5 * (model_.limits(i).lower + model_.limits(i).upper);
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
  hold_ = q;
  clock_s_ = 0.0;
  has_active_ = false;
  aborted_ = {false, false};
  next_record_k_ = 0.0;
}

void MujocoBackend::stop() {
  mju_zero(d_->qvel, m_->nv);
  mj_forward(m_.get(), d_.get());
  hold_ = observe();
  has_active_ = false;
  aborted_ = {false, false};
}

void MujocoBackend::set_recording(double hz) {
  if (!std::isfinite(hz) || hz < 0.0) throw Error(kWhat, "recording rate must be >= 0 Hz");
  record_hz_ = hz;
}

MoveResult MujocoBackend::execute(const MoveCommand& cmd) {
  const int n = model_.nq();
  if (cmd.target.size() != n) {
    std::ostringstream m;
    m << "move command has " << cmd.target.size() << " joint angles, expected " << n;
    throw Error(kWhat, m.str());
  }
  if (!cmd.target.allFinite()) throw Error(kWhat, "move command target is not finite");
  if (!std::isfinite(cmd.duration_s) || !(cmd.duration_s > 0.0)) throw Error(kWhat, "move command has no duration");
  if (!std::isfinite(cmd.start_s) || cmd.start_s < clock_s_ - kTimeEpsilon) {
    std::ostringstream m;
    m << "move command starts at " << cmd.start_s << " s, before the clock (" << clock_s_
      << " s): the JTAS would skip ahead";
    throw Error(kWhat, m.str());
  }
  const JointVector q_now = observe();
  if (cmd.from.size() != 0) {
    if (cmd.from.size() != n) throw Error(kWhat, "move command's start position has the wrong size");
    for (int i = 0; i < n; ++i)
      if (!(std::abs(cmd.from[i] - q_now[i]) <= cfg_.from_tolerance_rad)) {
        std::ostringstream m;
        m << "move command was checked from another position (" << model_.joint(i).name << " is at " << q_now[i]
          << " rad, the command assumed " << cmd.from[i] << "): make it from observe()";
        throw Error(kWhat, m.str());
      }
  }

  MoveResult res;
  std::vector<JointSample>* trace = record_hz_ > 0.0 ? &res.trace : nullptr;
  std::string fault;
  contact_ = false;
  last_contact_.clear();
  const Seconds start = std::max(cmd.start_s, clock_s_);
  advance_to(start, trace, fault);

  // The client computed the goals from the position it measured (cmd.from),
  // with the stamp it asked for: a late start shifts nothing but the stamp.
  MoveCommand stamped = cmd;
  stamped.start_s = start;
  active_ = commanded_trajectory(model_, observe(), stamped, cfg_.goal_points, cfg_.jtas);
  has_active_ = true;
  aborted_ = {false, false};
  tick_ = -2;
  advance_to(start + cmd.duration_s, trace, fault);

  res.q_end = observe();
  for (int a = 0; a < kArms; ++a) {
    bool ok = true;
    for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i)
      ok = ok && std::abs(res.q_end[i] - cmd.target[i]) <= cfg_.reach_tolerance_rad;
    res.reached[std::size_t(a)] = ok;
  }
  res.contact = contact_;
  res.fault = fault;
  return res;
}

void MujocoBackend::update_command() {
  const int n = model_.nq();
  if (has_active_ && clock_s_ >= active_.start_s() - kTimeEpsilon) {
    const long k = std::max(0L, active_.tick_at(clock_s_));
    if (k == tick_) return;
    active_.command_at_tick(k, r_.data(), v_ff_.data());
    tick_ = k;
    for (int a = 0; a < kArms; ++a)
      if (aborted_[std::size_t(a)])
        for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i) {
          r_[std::size_t(i)] = hold_[i];
          v_ff_[std::size_t(i)] = 0.0;
        }
    return;
  }
  for (int i = 0; i < n; ++i) {
    r_[std::size_t(i)] = hold_[i];
    v_ff_[std::size_t(i)] = 0.0;
  }
  tick_ = -2;
}

void MujocoBackend::check_path_tolerance(std::string& fault) {
  if (!has_active_ || clock_s_ < active_.start_s() - kTimeEpsilon) return;
  const double tol = cfg_.jtas.path_tolerance_rad;
  for (int a = 0; a < kArms; ++a) {
    if (aborted_[std::size_t(a)] || arm_end_[std::size_t(a)] == arm_begin_[std::size_t(a)]) continue;
    if (clock_s_ > active_.tolerance_end_s(arm_begin_[std::size_t(a)])) continue;
    for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i) {
      const double q = d_->qpos[qadr_[std::size_t(i)]];
      const double err = r_[std::size_t(i)] - q;
      if (std::abs(err) < tol) continue;
      std::ostringstream m;
      m.precision(3);
      m << (fault.empty() ? "" : "; ") << to_string(static_cast<Arm>(a)) << " arm: path tolerance violated, " << model_.joint(i).name
        << " " << std::abs(err) << " rad behind its command at " << clock_s_ << " s (PATH_TOLERANCE_VIOLATED, holding)";
      fault += m.str();
      aborted_[std::size_t(a)] = true;
      for (int j = arm_begin_[std::size_t(a)]; j < arm_end_[std::size_t(a)]; ++j) {
        hold_[j] = d_->qpos[qadr_[std::size_t(j)]];
        r_[std::size_t(j)] = hold_[j];
        v_ff_[std::size_t(j)] = 0.0;
      }
      break;
    }
  }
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
    const double e = r_[u] - d->qpos[qadr_[u]];
    const double edot = v_ff_[u] - d->qvel[dof];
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
    if (has_active_ && clock_s_ > active_.tolerance_end_s() + kTimeEpsilon) {
      const JointVector& last = active_.final_positions();
      for (int a = 0; a < kArms; ++a)
        if (!aborted_[std::size_t(a)])
          for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i) hold_[i] = last[i];
      has_active_ = false;
      aborted_ = {false, false};
    }
    // Steps end on the JTAS ticks and on t_end, so a command change falls on a step boundary.
    double next = std::min(t_end, clock_s_ + dt_max);
    if (has_active_) {
      if (clock_s_ < active_.start_s() - kTimeEpsilon) {
        next = std::min(next, active_.start_s());
      } else {
        const long k = active_.tick_at(clock_s_);
        next = std::min(next, active_.start_s() + double(k + 1) / cfg_.jtas.rate_hz);
      }
    }
    if (next - clock_s_ < 1e-7) next = std::min(t_end, clock_s_ + dt_max);  // never a degenerate step
    update_command();
    check_path_tolerance(fault);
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
