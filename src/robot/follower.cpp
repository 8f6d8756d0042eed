// The trajectory server of the simulated plants and the verdict on a move (follower.hpp).
#include "robodance/robot/follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "robodance/error.hpp"

namespace robodance::robot {
namespace {
// Times are sums of beat times: two times this close are the same instant.
constexpr double kTimeEpsilon = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

void FollowerConfig::validate(const char* what) const {
  if (goal_points < 2) throw Error(what, "goal_points must be >= 2");
  if (!(jtas.rate_hz > 0.0) || !std::isfinite(jtas.rate_hz)) throw Error(what, "the JTAS rate must be positive");
  if (!(jtas.goal_time_s >= 0.0) || !(jtas.path_tolerance_rad > 0.0) || !(reach_tolerance_rad >= 0.0) ||
      !(from_tolerance_rad >= 0.0))
    throw Error(what, "goal_time_s, reach_tolerance_rad and from_tolerance_rad must be >= 0, path_tolerance_rad > 0");
}

std::array<bool, kArms> reached(const Model& model, const JointVector& q, const JointVector& target, Radians tol) {
  std::array<bool, kArms> out{false, false};
  for (int a = 0; a < kArms; ++a) {
    bool ok = true;
    const int begin = model.arm_offset(Arm(a)), end = begin + model.arm_dof(Arm(a));
    for (int i = begin; i < end; ++i) ok = ok && std::abs(q[i] - target[i]) <= tol;
    out[std::size_t(a)] = ok;
  }
  return out;
}

void check_move_command(const Model& model, const MoveCommand& cmd, Seconds clock_s, const char* what) {
  const int n = model.nq();
  if (cmd.target.size() != n) {
    std::ostringstream m;
    m << "move command has " << cmd.target.size() << " joint angles, expected " << n;
    throw Error(what, m.str());
  }
  if (!cmd.target.allFinite()) throw Error(what, "move command target is not finite");
  if (!std::isfinite(cmd.duration_s) || !(cmd.duration_s > 0.0)) throw Error(what, "move command has no duration");
  if (!std::isfinite(cmd.start_s) || cmd.start_s < clock_s - kTimeEpsilon) {
    std::ostringstream m;
    m << "move command starts at " << cmd.start_s << " s, before the clock (" << clock_s
      << " s): the JTAS would skip ahead";
    throw Error(what, m.str());
  }
  if (cmd.from.size() != 0 && cmd.from.size() != n) throw Error(what, "move command's start position has the wrong size");
}

std::string from_mismatch(const Model& model, const MoveCommand& cmd, const JointVector& q, Seconds t_s,
                          Radians tolerance) {
  if (cmd.from.size() == 0) return {};
  for (int i = 0; i < model.nq(); ++i)
    if (!(std::abs(cmd.from[i] - q[i]) <= tolerance)) {
      std::ostringstream m;
      m << "move command was checked from another position (" << model.joint(i).name << " is at " << q[i]
        << " rad at the stamp " << t_s << " s, the command assumed " << cmd.from[i]
        << "): make it from observe(), stamped when the arms have stopped";
      return m.str();
    }
  return {};
}

TrajectoryFollower::TrajectoryFollower(const Model& model, const FollowerConfig& cfg, const JointVector& q0)
    : cfg_(cfg) {
  cfg_.validate("trajectory follower");
  if (q0.size() != model.nq()) throw Error("trajectory follower", "start position of the wrong size");
  for (int i = 0; i < model.nq(); ++i) names_.push_back(model.joint(i).name);
  for (int a = 0; a < kArms; ++a) {
    begin_[std::size_t(a)] = model.arm_offset(Arm(a));
    end_[std::size_t(a)] = begin_[std::size_t(a)] + model.arm_dof(Arm(a));
  }
  const std::size_t n = std::size_t(model.nq());
  r_.assign(n, 0.0);
  v_ff_.assign(n, 0.0);
  tolerance_.assign(n, kInf);
  hold(q0);
}

void TrajectoryFollower::hold(const JointVector& q) {
  hold_ = q;
  for (int a = 0; a < kArms; ++a) {
    active_[std::size_t(a)] = aborted_[std::size_t(a)] = false;
    goal_[std::size_t(a)].tick = -2;
    refresh_tolerance(a, false);
  }
}

void TrajectoryFollower::hold(Arm arm, const JointVector& q) {
  const int a = int(arm);
  for (int i = begin_[std::size_t(a)]; i < end_[std::size_t(a)]; ++i) {
    hold_[i] = q[i];
    r_[std::size_t(i)] = q[i];
    v_ff_[std::size_t(i)] = 0.0;
  }
  active_[std::size_t(a)] = aborted_[std::size_t(a)] = false;
  goal_[std::size_t(a)].tick = -2;
  refresh_tolerance(a, false);
}

void TrajectoryFollower::start(const Model& model, const JointVector& current, const MoveCommand& cmd,
                               Seconds start_s) {
  const JointVector& from = cmd.from.size() != 0 ? cmd.from : current;
  for (int a = 0; a < kArms; ++a) {
    const int begin = begin_[std::size_t(a)], dof = end_[std::size_t(a)] - begin;
    if (dof == 0) continue;
    start(Arm(a), current.segment(begin, dof), goal_points(model, from, cmd, Arm(a), cfg_.goal_points), start_s,
          cfg_.jtas);
  }
}

void TrajectoryFollower::start(Arm arm, const JointVector& arm_current, std::vector<TrajectoryPoint> points,
                               Seconds start_s, const JtasConfig& jtas, std::vector<double> path_tolerance) {
  const int a = int(arm);
  const std::size_t dof = std::size_t(end_[std::size_t(a)] - begin_[std::size_t(a)]);
  if (path_tolerance.empty()) path_tolerance.assign(dof, jtas.path_tolerance_rad);
  if (path_tolerance.size() != dof || std::size_t(arm_current.size()) != dof)
    throw Error("trajectory", std::string(to_string(arm)) + " arm goal of the wrong size");
  ArmGoal g;
  g.traj = CommandedTrajectory(arm_current, std::move(points), start_s, jtas);
  g.start_s = start_s;
  g.tolerance_end_s = g.traj.tolerance_end_s();
  g.tolerance = std::move(path_tolerance);
  goal_[std::size_t(a)] = std::move(g);
  active_[std::size_t(a)] = true;
  aborted_[std::size_t(a)] = false;
  refresh_tolerance(a, false);
}

void TrajectoryFollower::refresh_tolerance(int a, bool on) {
  const std::size_t u = std::size_t(a);
  if (on == tol_on_[u] && !on) return;
  tol_on_[u] = on;
  for (int i = begin_[u]; i < end_[u]; ++i)
    tolerance_[std::size_t(i)] = on ? goal_[u].tolerance[std::size_t(i - begin_[u])] : kInf;
}

void TrajectoryFollower::update(Seconds t) {
  for (int a = 0; a < kArms; ++a) {
    const std::size_t u = std::size_t(a);
    ArmGoal& g = goal_[u];
    if (active_[u] && t > g.tolerance_end_s + kTimeEpsilon) {
      // The goal is over: the server holds its last point (an aborted arm where it stopped).
      if (!aborted_[u]) hold_.segment(begin_[u], end_[u] - begin_[u]) = g.traj.final_positions();
      active_[u] = aborted_[u] = false;
    }
    const bool started = active_[u] && t >= g.start_s - kTimeEpsilon;
    if (started) {
      const long k = std::max(0L, g.traj.tick_at(t));
      if (k != g.tick) {
        g.traj.command_at_tick(k, r_.data() + begin_[u], v_ff_.data() + begin_[u]);
        g.tick = k;
        if (aborted_[u])
          for (int i = begin_[u]; i < end_[u]; ++i) r_[std::size_t(i)] = hold_[i], v_ff_[std::size_t(i)] = 0.0;
      }
    } else {
      for (int i = begin_[u]; i < end_[u]; ++i) r_[std::size_t(i)] = hold_[i], v_ff_[std::size_t(i)] = 0.0;
      g.tick = -2;
    }
    const bool on = started && !aborted_[u] && t <= g.tolerance_end_s;
    if (on != tol_on_[u]) refresh_tolerance(a, on);
  }
}

bool TrajectoryFollower::check_path(Seconds t, const double* q, std::string& fault) {
  bool any = false;
  for (int a = 0; a < kArms; ++a) {
    const std::size_t u = std::size_t(a);
    if (!active_[u] || aborted_[u] || end_[u] == begin_[u]) continue;
    if (t < goal_[u].start_s - kTimeEpsilon || t > goal_[u].tolerance_end_s) continue;
    for (int i = begin_[u]; i < end_[u]; ++i) {
      const double err = r_[std::size_t(i)] - q[i];
      if (std::abs(err) < goal_[u].tolerance[std::size_t(i - begin_[u])]) continue;
      std::ostringstream m;
      m.precision(3);
      m << (fault.empty() ? "" : "; ") << to_string(Arm(a)) << " arm: path tolerance violated, " << names_[std::size_t(i)]
        << " " << std::abs(err) << " rad behind its command at " << t << " s (PATH_TOLERANCE_VIOLATED, holding)";
      fault += m.str();
      aborted_[u] = true;
      any = true;
      for (int j = begin_[u]; j < end_[u]; ++j) {
        hold_[j] = q[j];
        r_[std::size_t(j)] = q[j];
        v_ff_[std::size_t(j)] = 0.0;
      }
      refresh_tolerance(a, false);
      break;
    }
  }
  return any;
}

Seconds TrajectoryFollower::next_start_s(Seconds t) const {
  Seconds next = kInf;
  for (int a = 0; a < kArms; ++a)
    if (active_[std::size_t(a)] && t < goal_[std::size_t(a)].start_s - kTimeEpsilon)
      next = std::min(next, goal_[std::size_t(a)].start_s);
  return next;
}

Seconds TrajectoryFollower::next_change_s(Seconds t) const {
  Seconds next = kInf;
  for (int a = 0; a < kArms; ++a) {
    const ArmGoal& g = goal_[std::size_t(a)];
    if (!active_[std::size_t(a)]) continue;
    if (t < g.start_s - kTimeEpsilon)
      next = std::min(next, g.start_s);
    else
      next = std::min(next, g.start_s + double(g.traj.tick_at(t) + 1) / g.traj.config().rate_hz);
  }
  return next;
}

}  // namespace robodance::robot
