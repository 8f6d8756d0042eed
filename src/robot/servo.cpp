// The servo law of the plants without physics (servo.hpp).
#include "robodance/robot/servo.hpp"

#include <cmath>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"
#include "target_clones.hpp"

namespace robodance::robot {
namespace {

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
[[gnu::always_inline]] inline int servo_law(int n, double kp, double dt, const double* __restrict q, const double* __restrict qd,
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
    const int snap = int(vff == 0.0) & int(std::abs(r - q1) < kSnapRad) & int(std::abs(qd1) < kSnapRadPerS);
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
///
/// The clones are of a function of this file's own: clang accepts
/// target_clones only on a function's first declaration (not on one that
/// servo.hpp declares and its inline step() uses), and not beside flatten
/// (hence servo_law's always_inline).
[[ROBODANCE_TARGET_CLONES]] int servo_joints_cloned(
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

int detail::servo_joints(int n, double kp, double dt, const double* q, const double* qd, double* q_out,
                         double* qd_out, const double* rr, const double* ff, const double* am, const double* vm,
                         const double* lo, const double* hi, const double* tol) {
  return servo_joints_cloned(n, kp, dt, q, qd, q_out, qd_out, rr, ff, am, vm, lo, hi, tol);
}


void ServoConfig::validate(const char* what) const {
  const util::Checks require{what};
  require(servo_hz > 0.0, "servo_hz", "> 0", servo_hz);
  require(position_gain_per_s > 0.0, "position_gain_per_s", "> 0", position_gain_per_s);
  require(default_acceleration > 0.0, "default_acceleration", "> 0", default_acceleration);
  if (position_gain_per_s / servo_hz > 0.5)  // the rule names the bound: built only on failure
    require.fail("position_gain_per_s",
                 "<= 0.5 servo_hz = " + util::check_value(0.5 * servo_hz) + " (above, the discrete servo oscillates)",
                 position_gain_per_s);
}

ServoLaw::ServoLaw(const Model& model, const ServoConfig& cfg, const char* what) : cfg_(cfg) {
  cfg_.validate(what);
  for (int i = 0; i < model.nq(); ++i) {
    const JointLimits& l = model.limits(i);
    if (!(l.velocity > 0.0)) throw Error(what, "joint " + model.joint(i).name + " has no positive velocity limit");
    if (!(l.upper >= l.lower)) throw Error(what, "joint " + model.joint(i).name + " has its limits reversed");
    v_max_.push_back(l.velocity);
    a_max_.push_back(l.acceleration > 0.0 ? l.acceleration : cfg_.default_acceleration);
    lower_.push_back(l.lower);
    upper_.push_back(l.upper);
  }
}


}  // namespace robodance::robot
