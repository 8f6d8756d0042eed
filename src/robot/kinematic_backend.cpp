#include "robodance/robot/kinematic_backend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "robodance/error.hpp"

namespace robodance::robot {
namespace {

const char* const kWhat = "kinematic backend";
// Times are sums of beat times: two times this close are the same instant.
constexpr double kTimeEpsilon = 1e-9;
// Below these a joint commanded to stand still is at its command: snapping it
// there ends an endless exponential crawl (and makes "at the pose" exact for
// the next move). The jump, 1e-7 rad, is far below any sensor's resolution.
constexpr double kSnapRad = 1e-7;
constexpr double kSnapRadPerS = 1e-6;

/// One servo step of n joints (see the header's tracker) from q, qd into
/// q1, qd1, in one of two variants of the same law (below); returns how many
/// joints start the step at least their tolerance away from their command
/// (the path tolerance check, fused in: it reads the same error).
///
/// Branch-free loops over restrict-qualified parameters (GCC honours restrict
/// on parameters), which the compiler runs two joints at a time; on a CPU with
/// AVX2 a clone runs four: the same operations without FMA (not enabled here,
/// and ISO C++ does not contract a*b+c), so its results are bit-identical.
template <bool kRoots>
int servo_law(int n, double kp, double dt, const double* __restrict q, const double* __restrict qd,
              double* __restrict q_out, double* __restrict qd_out, const double* __restrict rr,
              const double* __restrict ff, const double* __restrict am, const double* __restrict vm,
              const double* __restrict lo, const double* __restrict hi, const double* __restrict tol,
              bool* __restrict roots_needed) {
  const double inv_dt = 1.0 / dt, half_dt2 = 0.5 * dt * dt;
  // By value, no short-circuits: what the vectoriser can turn into min/max/blend.
  const auto lo_of = [](double x, double y) { return x < y ? x : y; };
  const auto hi_of = [](double x, double y) { return x > y ? x : y; };
  // fl(y * y) <= fl(X) (1 - kRootMargin) implies y <= sqrt(X) despite the
  // rounding of the products (~1e-16 each): then min(y, sqrt(X)) is y.
  constexpr double kRootMargin = 1e-12;
  // Doubles, not ints: an int sum beside the doubles stops the vectoriser.
  double outside = 0.0, roots = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = rr[i], vff = ff[i], a = am[i], q0 = q[i], qd0 = qd[i];
    const double e = r - q0;
    const double ae = std::abs(e);
    outside += ae < tol[i] ? 0.0 : 1.0;
    // Linear near the command, the braking curve sqrt(2 a |e|) farther out.
    const double lin = kp * ae, x_fb = 2.0 * a * ae;
    double fb = lin;
    if constexpr (kRoots) fb = lo_of(lin, std::sqrt(x_fb));
    double v_des = hi_of(lo_of(vff + std::copysign(fb, e), vm[i]), -vm[i]);
    // Brake in time for the joint limits: |v| <= sqrt(2 a room) towards each.
    const double x_hi = 2.0 * a * hi_of(0.0, hi[i] - q0), x_lo = 2.0 * a * hi_of(0.0, q0 - lo[i]);
    if constexpr (kRoots) {
      v_des = lo_of(v_des, std::sqrt(x_hi));
      v_des = hi_of(v_des, -std::sqrt(x_lo));
    } else {
      // Moving away from a limit, or slowly enough for it, the root changes nothing.
      const double v2 = v_des * v_des;
      const double hi_fast = v2 <= x_hi * (1.0 - kRootMargin) ? 0.0 : 1.0;
      const double lo_fast = v2 <= x_lo * (1.0 - kRootMargin) ? 0.0 : 1.0;
      const double fb_fast = lin * lin <= x_fb * (1.0 - kRootMargin) ? 0.0 : 1.0;
      roots += fb_fast + (v_des > 0.0 ? hi_fast : lo_fast);  // v_des = 0 passes either test
    }
    const double acc = hi_of(lo_of((v_des - qd0) * inv_dt, a), -a);
    double q1 = q0 + qd0 * dt + acc * half_dt2;
    double qd1 = qd0 + acc * dt;
    const bool snap = (vff == 0.0) & (std::abs(r - q1) < kSnapRad) & (std::abs(qd1) < kSnapRadPerS);
    q1 = snap ? r : q1;
    qd1 = snap ? 0.0 : qd1;
    // Discrete braking can leave a hair of overshoot: the joint stops at its limit.
    qd1 = q1 > hi[i] ? lo_of(qd1, 0.0) : qd1;
    qd1 = q1 < lo[i] ? hi_of(qd1, 0.0) : qd1;
    q_out[i] = hi_of(lo_of(q1, hi[i]), lo[i]);
    qd_out[i] = qd1;
  }
  if (!kRoots) *roots_needed = roots > 0.0;
  return int(outside);
}

/// Most of a learning move's cost is this step, and most of that was three
/// square roots per joint that seldom decide anything: the braking curve
/// sqrt(2 a |e|) only far from the command, the limit braking sqrt(2 a room)
/// only when heading fast for a limit. The law runs without them first and
/// knows (conservatively) whether one would have mattered; only then is the
/// step taken again with every root. Bit-identical to always taking them:
/// where a root is skipped, the min it enters provably returns its other argument.
[[gnu::target_clones("avx2", "default"), gnu::flatten]] int servo_joints(
    int n, double kp, double dt, const double* __restrict q, const double* __restrict qd, double* __restrict q_out,
    double* __restrict qd_out, const double* __restrict rr, const double* __restrict ff,
    const double* __restrict am, const double* __restrict vm, const double* __restrict lo,
    const double* __restrict hi, const double* __restrict tol) {
  bool roots = false;
  const int outside = servo_law<false>(n, kp, dt, q, qd, q_out, qd_out, rr, ff, am, vm, lo, hi, tol, &roots);
  if (!roots) return outside;
  return servo_law<true>(n, kp, dt, q, qd, q_out, qd_out, rr, ff, am, vm, lo, hi, tol, nullptr);
}

}  // namespace

KinematicBackend::KinematicBackend(Model model, const KinematicConfig& cfg) : model_(std::move(model)), cfg_(cfg) {
  const int n = model_.nq();
  if (n == 0) throw Error(kWhat, "the model has no joints");
  if (!(cfg_.servo_hz > 0.0) || !(cfg_.position_gain_per_s > 0.0) || !(cfg_.default_acceleration > 0.0))
    throw Error(kWhat, "servo_hz, position_gain_per_s and default_acceleration must be positive");
  if (cfg_.position_gain_per_s / cfg_.servo_hz > 0.5)
    throw Error(kWhat, "position_gain_per_s / servo_hz above 0.5 makes the discrete servo oscillate");
  if (cfg_.goal_points < 2) throw Error(kWhat, "goal_points must be >= 2");
  for (int i = 0; i < n; ++i) {
    const JointLimits& l = model_.limits(i);
    if (!(l.velocity > 0.0)) throw Error(kWhat, "joint " + model_.joint(i).name + " has no positive velocity limit");
    if (!(l.upper >= l.lower)) throw Error(kWhat, "joint " + model_.joint(i).name + " has its limits reversed");
    v_max_.push_back(l.velocity);
    a_max_.push_back(l.acceleration > 0.0 ? l.acceleration : cfg_.default_acceleration);
    lower_.push_back(l.lower);
    upper_.push_back(l.upper);
  }
  for (int a = 0; a < kArms; ++a) {
    arm_begin_[std::size_t(a)] = model_.arm_offset(Arm(a));
    arm_end_[std::size_t(a)] = arm_begin_[std::size_t(a)] + model_.arm_dof(Arm(a));
  }
  q_ = JointVector(n);
  for (int i = 0; i < n; ++i) q_[i] = 0.5 * (lower_[std::size_t(i)] + upper_[std::size_t(i)]);
  qdot_ = JointVector::Zero(n);
  hold_ = q_;
  r_.assign(std::size_t(n), 0.0);
  v_ff_.assign(std::size_t(n), 0.0);
  tolerance_.assign(std::size_t(n), std::numeric_limits<double>::infinity());
  q_next_ = JointVector::Zero(n);
  qdot_next_ = JointVector::Zero(n);
}

void KinematicBackend::go_to(const JointVector& q) {
  model_.check_within_limits(q, std::string(kWhat) + ": go_to");
  q_ = q;
  qdot_.setZero();
  hold_ = q;
  clock_s_ = 0.0;
  has_active_ = false;
  aborted_ = {false, false};
}

void KinematicBackend::stop() {
  qdot_.setZero();
  hold_ = q_;
  has_active_ = false;
  aborted_ = {false, false};
}

void KinematicBackend::set_recording(double hz) {
  if (!std::isfinite(hz) || hz < 0.0) throw Error(kWhat, "recording rate must be >= 0 Hz");
  record_hz_ = hz;
}

MoveResult KinematicBackend::execute(const MoveCommand& cmd) {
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
  if (cmd.from.size() != 0 && cmd.from.size() != n) throw Error(kWhat, "move command's start position has the wrong size");

  MoveResult res;
  std::vector<JointSample>* trace = record_hz_ > 0.0 ? &res.trace : nullptr;
  std::string fault;
  const Seconds start = std::max(cmd.start_s, clock_s_);
  // The goal in force (or the hold) runs until the new stamp. Where the arms
  // are then must be where the command was checked from; if not, the backend
  // is put back as it was and the command refused.
  const JointVector q0 = q_, qdot0 = qdot_, hold0 = hold_;
  const Seconds clock0 = clock_s_;
  const bool active0 = has_active_;
  const std::array<bool, kArms> aborted0 = aborted_;
  advance_to(start, trace, fault);
  if (cmd.from.size() != 0) {
    for (int i = 0; i < n; ++i)
      if (!(std::abs(cmd.from[i] - q_[i]) <= cfg_.from_tolerance_rad)) {
        std::ostringstream m;
        m << "move command was checked from another position (" << model_.joint(i).name << " is at " << q_[i]
          << " rad at the stamp " << start << " s, the command assumed " << cmd.from[i]
          << "): make it from observe(), stamped when the arms have stopped";
        q_ = q0, qdot_ = qdot0, hold_ = hold0, clock_s_ = clock0, has_active_ = active0, aborted_ = aborted0;
        tick_ = -2;
        throw Error(kWhat, m.str());
      }
  }

  // The client computed the goals from the position it measured (cmd.from),
  // with the stamp it asked for: a late start shifts nothing but the stamp.
  MoveCommand stamped = cmd;
  stamped.start_s = start;
  active_ = commanded_trajectory(model_, q_, stamped, cfg_.goal_points, cfg_.jtas);
  // Asked at every servo step: kept rather than recomputed from the goals.
  tolerance_end_all_s_ = active_.tolerance_end_s();
  for (int a = 0; a < kArms; ++a)
    tolerance_end_s_[std::size_t(a)] = arm_end_[std::size_t(a)] > arm_begin_[std::size_t(a)]
                                           ? active_.tolerance_end_s(arm_begin_[std::size_t(a)])
                                           : tolerance_end_all_s_;
  has_active_ = true;
  aborted_ = {false, false};
  tick_ = -2;
  advance_to(start + cmd.duration_s, trace, fault);

  for (int a = 0; a < kArms; ++a) {
    bool ok = true;
    for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i)
      ok = ok && std::abs(q_[i] - cmd.target[i]) <= cfg_.reach_tolerance_rad;
    res.reached[std::size_t(a)] = ok;
  }
  res.q_end = q_;
  res.fault = fault;
  return res;
}

void KinematicBackend::update_command() {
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

void KinematicBackend::check_path_tolerance(std::string& fault) {
  if (!has_active_ || clock_s_ < active_.start_s() - kTimeEpsilon) return;
  const double tol = cfg_.jtas.path_tolerance_rad;
  for (int a = 0; a < kArms; ++a) {
    if (aborted_[std::size_t(a)] || arm_end_[std::size_t(a)] == arm_begin_[std::size_t(a)]) continue;
    if (clock_s_ > tolerance_end_s_[std::size_t(a)]) continue;
    // The common case, every joint within the tolerance, without a branch per joint.
    bool all_within = true;
    for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i)
      all_within &= std::abs(r_[std::size_t(i)] - q_[i]) < tol;
    if (all_within) continue;
    for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i) {
      const double err = r_[std::size_t(i)] - q_[i];
      if (std::abs(err) < tol) continue;
      std::ostringstream m;
      m.precision(3);
      m << (fault.empty() ? "" : "; ") << to_string(Arm(a)) << " arm: path tolerance violated, " << model_.joint(i).name
        << " " << std::abs(err) << " rad behind its command at " << clock_s_ << " s (PATH_TOLERANCE_VIOLATED, holding)";
      fault += m.str();
      aborted_[std::size_t(a)] = true;
      for (int j = arm_begin_[std::size_t(a)]; j < arm_end_[std::size_t(a)]; ++j) {
        hold_[j] = q_[j];
        r_[std::size_t(j)] = q_[j];
        v_ff_[std::size_t(j)] = 0.0;
      }
      break;
    }
  }
}

void KinematicBackend::update_tolerances() {
  const bool started = has_active_ && clock_s_ >= active_.start_s() - kTimeEpsilon;
  for (int a = 0; a < kArms; ++a) {
    const bool on = started && !aborted_[std::size_t(a)] && clock_s_ <= tolerance_end_s_[std::size_t(a)];
    if (on == tolerance_on_[std::size_t(a)]) continue;
    tolerance_on_[std::size_t(a)] = on;
    std::fill(tolerance_.begin() + arm_begin_[std::size_t(a)], tolerance_.begin() + arm_end_[std::size_t(a)],
              on ? cfg_.jtas.path_tolerance_rad : std::numeric_limits<double>::infinity());
  }
}

void KinematicBackend::servo_step(double dt, std::string& fault) {
  const int n = model_.nq();
  const auto step = [&] {
    return servo_joints(n, cfg_.position_gain_per_s, dt, q_.data(), qdot_.data(), q_next_.data(),
                        qdot_next_.data(), r_.data(), v_ff_.data(), a_max_.data(), v_max_.data(), lower_.data(),
                        upper_.data(), tolerance_.data());
  };
  // A joint outside its path tolerance aborts its arm's goal before this
  // step (the arm holds): the rare case, stepped again from the same state.
  if (step() > 0) {
    check_path_tolerance(fault);
    update_tolerances();
    step();
  }
  q_.swap(q_next_);
  qdot_.swap(qdot_next_);
}

void KinematicBackend::advance_to(Seconds t_end, std::vector<JointSample>* trace, std::string& fault) {
  while (clock_s_ < t_end - kTimeEpsilon) {
    if (has_active_ && clock_s_ > tolerance_end_all_s_ + kTimeEpsilon) {
      // The goal is over: the server holds its last point (aborted arms where they stopped).
      const JointVector& last = active_.final_positions();
      for (int a = 0; a < kArms; ++a)
        if (!aborted_[std::size_t(a)])
          for (int i = arm_begin_[std::size_t(a)]; i < arm_end_[std::size_t(a)]; ++i) hold_[i] = last[i];
      has_active_ = false;
      aborted_ = {false, false};
    }
    // Nothing moves any more: skip to the end, recording the stillness. (The
    // "+ 0.0" below turns ceil(-1e-9) = -0 into 0: no "-0" in a trace.)
    if (!has_active_ && qdot_.isZero(0.0) && q_ == hold_) {
      if (trace) {
        for (double k = (std::ceil(clock_s_ * record_hz_ - kTimeEpsilon) + 0.0); k / record_hz_ < t_end - kTimeEpsilon; k += 1.0)
          trace->push_back({k / record_hz_, q_});
      }
      clock_s_ = t_end;
      break;
    }
    double next = t_end;
    if (trace) {
      const double k = (std::ceil(clock_s_ * record_hz_ - kTimeEpsilon) + 0.0);
      const double t_rec = k / record_hz_;
      if (std::abs(t_rec - clock_s_) <= kTimeEpsilon) {
        trace->push_back({clock_s_, q_});
        next = std::min(next, (k + 1.0) / record_hz_);
      } else {
        next = std::min(next, t_rec);
      }
    }
    next = std::min(next, (std::floor(clock_s_ * cfg_.servo_hz + kTimeEpsilon) + 1.0) / cfg_.servo_hz);
    if (has_active_ && clock_s_ < active_.start_s() - kTimeEpsilon) next = std::min(next, active_.start_s());
    update_command();
    update_tolerances();
    servo_step(next - clock_s_, fault);
    clock_s_ = next;
  }
  if (clock_s_ < t_end) clock_s_ = t_end;
}

}  // namespace robodance::robot
