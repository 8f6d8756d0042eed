// The trajectory server of the simulated plants and the verdict on a move (follower.hpp).
#include "robodance/robot/follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::robot {
namespace {
// Times are sums of beat times: two times this close are the same instant.
constexpr double kTimeEpsilon = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();
// ArmGoal::tick when r_ and v_ff_ already hold hold_ for the arm (no goal in
// force): nothing to write until hold_ or the goal changes (which set -2).
constexpr long kHoldWritten = -3;
}  // namespace

void FollowerConfig::validate(const char* what) const {
  const util::Checks require{what};
  require(goal_points >= 2, "goal_points", ">= 2", goal_points);
  require(jtas.rate_hz > 0.0 && std::isfinite(jtas.rate_hz), "jtas.rate_hz", "finite and > 0", jtas.rate_hz);
  require(jtas.goal_time_s >= 0.0, "jtas.goal_time_s", ">= 0", jtas.goal_time_s);
  require(jtas.path_tolerance_rad > 0.0, "jtas.path_tolerance_rad", "> 0", jtas.path_tolerance_rad);
  require(reach_tolerance_rad >= 0.0, "reach_tolerance_rad", ">= 0", reach_tolerance_rad);
  require(from_tolerance_rad >= 0.0, "from_tolerance_rad", ">= 0", from_tolerance_rad);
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
  util::check_size(what, "move command target: expected", std::size_t(n), std::size_t(cmd.target.size()),
                   "joint angles");
  if (!cmd.target.allFinite()) throw Error(what, "move command target is not finite");
  if (!std::isfinite(cmd.duration_s) || !(cmd.duration_s > 0.0)) throw Error(what, "move command has no duration");
  if (!std::isfinite(cmd.start_s) || cmd.start_s < clock_s - kTimeEpsilon) {
    std::ostringstream m;
    m << "move command starts at " << cmd.start_s << " s, before the clock (" << clock_s
      << " s): the JTAS would skip ahead";
    throw Error(what, m.str());
  }
  if (cmd.from.size() != 0)
    util::check_size(what, "move command start position: expected", std::size_t(n), std::size_t(cmd.from.size()),
                     "joint angles");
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
  util::check_size("trajectory follower", "start position: expected", std::size_t(model.nq()), std::size_t(q0.size()),
                   "joint angles");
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
  end_move();
  hold_ = q;
  for (int a = 0; a < kArms; ++a) {
    active_[std::size_t(a)] = aborted_[std::size_t(a)] = false;
    goal_[std::size_t(a)].tick = -2;
    refresh_tolerance(a, false);
  }
}

void TrajectoryFollower::hold(Arm arm, const JointVector& q) {
  end_move();
  const int a = int(arm);
  hold_at(a, q.data());
  active_[std::size_t(a)] = aborted_[std::size_t(a)] = false;
  goal_[std::size_t(a)].tick = -2;
  refresh_tolerance(a, false);
}

void TrajectoryFollower::start(const Model& model, const JointVector& current, const MoveCommand& cmd,
                               Seconds start_s) {
  both_ = commanded_trajectory(model, current, cmd, start_s, cfg_.goal_points, cfg_.jtas);  // throws before anything changes
  int group = 0;
  for (int a = 0; a < kArms; ++a) {
    const std::size_t u = std::size_t(a);
    const int dof = end_[u] - begin_[u];
    if (dof == 0) continue;
    ArmGoal& g = goal_[u];
    g.shared = true;
    g.group = group++;
    g.start_s = start_s;
    g.tolerance_end_s = both_.tolerance_end_s(begin_[u]);
    g.tolerance.assign(std::size_t(dof), cfg_.jtas.path_tolerance_rad);
    g.tick = -2;
    active_[u] = true;
    aborted_[u] = false;
    refresh_tolerance(a, false);
  }
  move_ = true;
  move_tick_ = -2;
  move_start_s_ = start_s;
  move_end_s_ = both_.tolerance_end_s();
  pending_start_s_ = start_s;
}

void TrajectoryFollower::end_move() {
  // The arms go on as two goals (the shared trajectory kept for an arm still on it).
  if (!move_) return;
  move_ = false;
  for (ArmGoal& g : goal_) g.tick = move_tick_ < 0 ? -2 : move_tick_;
}

void TrajectoryFollower::update_move(Seconds t) {
  // What the two servers do with a move's goals, as one (see move_).
  if (t > move_end_s_ + kTimeEpsilon) {
    // Over: the servers hold the last points (an aborted arm where it stopped).
    const JointVector& last = both_.final_positions();
    for (int a = 0; a < kArms; ++a) {
      const std::size_t u = std::size_t(a);
      if (!aborted_[u]) hold_.segment(begin_[u], end_[u] - begin_[u]) = last.segment(begin_[u], end_[u] - begin_[u]);
      active_[u] = aborted_[u] = false;
      goal_[u].tick = -2;
    }
    move_ = false;
    return;
  }
  const bool started = t >= move_start_s_ - kTimeEpsilon;
  pending_start_s_ = started ? std::numeric_limits<double>::infinity() : move_start_s_;
  if (started) {
    const long k = std::max(0L, both_.tick_at(t));
    if (k != move_tick_) {
      both_.command_at_tick(k, r_.data(), v_ff_.data());
      move_tick_ = k;
      for (int a = 0; a < kArms; ++a)
        if (aborted_[std::size_t(a)]) command_hold(a);
    }
  } else if (move_tick_ != kHoldWritten) {
    for (std::size_t i = 0; i < r_.size(); ++i) r_[i] = hold_[Eigen::Index(i)], v_ff_[i] = 0.0;
    move_tick_ = kHoldWritten;
  }
  for (int a = 0; a < kArms; ++a) {
    const std::size_t u = std::size_t(a);
    const bool on = started && !aborted_[u] && t <= goal_[u].tolerance_end_s;
    if (on != tol_on_[u]) refresh_tolerance(a, on);
  }
}

void TrajectoryFollower::start(Arm arm, const JointVector& arm_current, std::vector<TrajectoryPoint> points,
                               Seconds start_s, const JtasConfig& jtas, const std::vector<double>& path_tolerance) {
  const int a = int(arm);
  const std::size_t dof = std::size_t(end_[std::size_t(a)] - begin_[std::size_t(a)]);
  // (The message is built only on failure: a move starts a goal per arm.)
  if (std::size_t(arm_current.size()) != dof)
    util::size_error("trajectory", std::string(to_string(arm)) + " arm goal: current position: expected", dof,
                     std::size_t(arm_current.size()), "joint angles");
  if (!path_tolerance.empty() && path_tolerance.size() != dof)
    util::size_error("trajectory", std::string(to_string(arm)) + " arm goal: expected", dof, path_tolerance.size(),
                     "path tolerances");
  // Built in place (a move a learning step): the goal's buffers are reused.
  ArmGoal& g = goal_[std::size_t(a)];
  g.own = CommandedTrajectory(arm_current, std::move(points), start_s, jtas);  // throws before anything changes
  end_move();
  g.shared = false;
  g.start_s = start_s;
  g.tolerance_end_s = g.own.tolerance_end_s();
  if (path_tolerance.empty())
    g.tolerance.assign(dof, jtas.path_tolerance_rad);
  else
    g.tolerance.assign(path_tolerance.begin(), path_tolerance.end());
  g.tick = -2;
  active_[std::size_t(a)] = true;
  aborted_[std::size_t(a)] = false;
  refresh_tolerance(a, false);
}

void TrajectoryFollower::command_hold(int a) {
  for (int i = begin_[std::size_t(a)]; i < end_[std::size_t(a)]; ++i)
    r_[std::size_t(i)] = hold_[i], v_ff_[std::size_t(i)] = 0.0;
}

void TrajectoryFollower::hold_at(int a, const double* q) {
  for (int i = begin_[std::size_t(a)]; i < end_[std::size_t(a)]; ++i) hold_[i] = q[i];
  command_hold(a);
}

void TrajectoryFollower::refresh_tolerance(int a, bool on) {
  const std::size_t u = std::size_t(a);
  if (on == tol_on_[u] && !on) return;
  tol_on_[u] = on;
  for (int i = begin_[u]; i < end_[u]; ++i)
    tolerance_[std::size_t(i)] = on ? goal_[u].tolerance[std::size_t(i - begin_[u])] : kInf;
}

void TrajectoryFollower::command_arm(int a, long k) {
  const std::size_t u = std::size_t(a);
  const ArmGoal& g = goal_[u];
  if (g.shared)
    both_.command_at_tick(k, g.group, r_.data(), v_ff_.data());
  else
    g.own.command_at_tick(k, r_.data() + begin_[u], v_ff_.data() + begin_[u]);
  if (aborted_[u])
    command_hold(a);
}

void TrajectoryFollower::update(Seconds t) {
  if (move_) {
    update_move(t);
    if (move_) return;
  }
  pending_start_s_ = std::numeric_limits<double>::infinity();
  for (int a = 0; a < kArms; ++a) {
    const std::size_t u = std::size_t(a);
    ArmGoal& g = goal_[u];
    if (active_[u] && t > g.tolerance_end_s + kTimeEpsilon) {
      // The goal is over: the server holds its last point (an aborted arm where it stopped).
      if (!aborted_[u]) {
        const JointVector& last = traj(g).final_positions();
        const int n = end_[u] - begin_[u];
        hold_.segment(begin_[u], n) = g.shared ? last.segment(begin_[u], n) : last.head(n);
      }
      active_[u] = aborted_[u] = false;
      g.tick = -2;
    }
    const bool started = active_[u] && t >= g.start_s - kTimeEpsilon;
    if (active_[u] && !started) pending_start_s_ = std::min(pending_start_s_, g.start_s);
    if (started) {
      const long k = std::max(0L, traj(g).tick_at(t));
      if (k != g.tick) {
        command_arm(a, k);
        g.tick = k;
      }
    } else if (g.tick != kHoldWritten) {
      command_hold(a);
      g.tick = kHoldWritten;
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
      hold_at(a, q);
      refresh_tolerance(a, false);
      break;
    }
  }
  return any;
}

void TrajectoryFollower::save(Snapshot& s) const {
  s.active = active_, s.aborted = aborted_, s.tol_on = tol_on_;
  for (int a = 0; a < kArms; ++a) s.tick[std::size_t(a)] = goal_[std::size_t(a)].tick;
  s.move = move_, s.move_tick = move_tick_, s.pending_start_s = pending_start_s_;
  s.hold = hold_, s.r = r_, s.v_ff = v_ff_, s.tolerance = tolerance_;
}

void TrajectoryFollower::restore(const Snapshot& s) {
  active_ = s.active, aborted_ = s.aborted, tol_on_ = s.tol_on;
  for (int a = 0; a < kArms; ++a) goal_[std::size_t(a)].tick = s.tick[std::size_t(a)];
  move_ = s.move, move_tick_ = s.move_tick, pending_start_s_ = s.pending_start_s;
  hold_ = s.hold, r_ = s.r, v_ff_ = s.v_ff, tolerance_ = s.tolerance;
}

Seconds TrajectoryFollower::next_change_s(Seconds t) const {
  Seconds next = kInf;
  for (int a = 0; a < kArms; ++a) {
    const ArmGoal& g = goal_[std::size_t(a)];
    if (!active_[std::size_t(a)]) continue;
    if (t < g.start_s - kTimeEpsilon)
      next = std::min(next, g.start_s);
    else
      next = std::min(next, g.start_s + double(traj(g).tick_at(t) + 1) / traj(g).config().rate_hz);
  }
  return next;
}

}  // namespace robodance::robot
