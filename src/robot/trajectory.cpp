#include "robodance/robot/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"
#include "target_clones.hpp"

namespace robodance::robot {
namespace {

const char* const kWhat = "trajectory";

// Ticks are computed from times that are sums of beat times; a tick that falls
// exactly on t must count as passed despite rounding.
constexpr double kTickEpsilon = 1e-9;

/// One segment of a group at u: q[j] = cubic_j(u) for its m joints, whose
/// coefficients are stored c0[0..m) c1[0..m) c2[0..m) c3[0..m), and qdot[j]
/// from the velocity cubics `cv` when the goal has velocities, else the
/// position cubics' derivative times inv_span. Restrict on parameters lets
/// the compiler evaluate two joints at a time (four in the AVX2 clone) without
/// run-time alias checks. The clone does the same operations: AVX2 without
/// FMA (not enabled here, and ISO C++ does not contract a*b+c), so its
/// results are bit-identical to the default's.
[[ROBODANCE_TARGET_CLONES]] void eval_segment(std::size_t m, double u, double inv_span,
                                                             const double* __restrict c,
                                                             const double* __restrict cv, double* __restrict q,
                                                             double* __restrict qdot) {
  for (std::size_t j = 0; j < m; ++j) q[j] = c[j] + u * (c[m + j] + u * (c[2 * m + j] + u * c[3 * m + j]));
  if (cv)
    for (std::size_t j = 0; j < m; ++j) qdot[j] = cv[j] + u * (cv[m + j] + u * (cv[2 * m + j] + u * cv[3 * m + j]));
  else
    for (std::size_t j = 0; j < m; ++j)
      qdot[j] = (c[m + j] + u * (2.0 * c[2 * m + j] + 3.0 * u * c[3 * m + j])) * inv_span;
}

}  // namespace

namespace {

// The spline's arithmetic on caller's storage (x: N + 1 points, d: N + 3, rhs
// and c: N - 1 scratch, b: 4 N): a goal builds 14 joints x 2 of them, and
// allocating per spline was a tenth of a learning move's cost.
void de_boor_into(const double* x, int N, double* d, double* rhs, double* c) {
  std::fill(d, d + N + 3, 0.0);
  if (N > 2) {
    // Tridiagonal (1 4 1) system for d[2..N]; Thomas algorithm (the matrix is
    // diagonally dominant, so no pivoting is needed).
    const int m = N - 1;
    for (int i = 0; i < m; ++i) rhs[i] = 6.0 * x[i + 1];
    rhs[0] -= x[0];
    rhs[m - 1] -= x[N];
    double denom = 4.0;
    c[0] = 1.0 / denom;
    rhs[0] /= denom;
    for (int i = 1; i < m; ++i) {
      denom = 4.0 - c[i - 1];
      c[i] = 1.0 / denom;
      rhs[i] = (rhs[i] - rhs[i - 1]) / denom;
    }
    for (int i = m - 2; i >= 0; --i) rhs[i] -= c[i] * rhs[i + 1];
    for (int i = 0; i < m; ++i) d[i + 2] = rhs[i];
  } else {
    // bezier.py's short case: one unknown from 6 x1 - x0 alone (for N = 2 the
    // natural spline would also subtract x2; the server does not).
    d[2] = (6.0 * x[1] - x[0]) / 4.0;
  }
  d[0] = x[0];
  d[N + 2] = x[N];
  d[1] = (2.0 / 3.0) * x[0] + (1.0 / 3.0) * d[2];
  // For N = 1 this overwrites d[2] with a value computed from the new d[1], as bezier.py does.
  d[N + 1] = (1.0 / 3.0) * d[N] + (2.0 / 3.0) * x[N];
}

void bezier_into(const double* x, const double* d, int N, double* b) {
  for (int i = 0; i < N; ++i) {
    double* s = b + 4 * i;
    const int j = i + 2;  // bezier.py's d_pts_i
    s[0] = x[i];
    s[3] = x[i + 1];
    if (i == 0) {
      s[1] = d[j - 1];
      s[2] = 0.5 * d[j - 1] + 0.5 * d[j];
    } else if (i == N - 1) {
      s[1] = 0.5 * d[j - 1] + 0.5 * d[j];
      s[2] = d[j];
    } else {
      s[1] = (2.0 / 3.0) * d[j - 1] + (1.0 / 3.0) * d[j];
      s[2] = (1.0 / 3.0) * d[j - 1] + (2.0 / 3.0) * d[j];
    }
  }
}

}  // namespace

std::vector<double> de_boor_control_points(const std::vector<double>& x) {
  const int N = int(x.size()) - 1;
  util::check_min_size(kWhat, "a spline needs at least", 2, x.size(), "points");
  std::vector<double> d(std::size_t(N + 3)), rhs(std::size_t(std::max(N - 1, 1))), c(rhs.size());
  de_boor_into(x.data(), N, d.data(), rhs.data(), c.data());
  return d;
}

std::vector<double> bezier_coefficients(const std::vector<double>& x, const std::vector<double>& d) {
  const int N = int(x.size()) - 1;
  if (N < 1 || d.size() != std::size_t(N + 3)) throw Error(kWhat, "bezier coefficients: sizes do not match");
  std::vector<double> b(static_cast<std::size_t>(4 * N));
  bezier_into(x.data(), d.data(), N, b.data());
  return b;
}

CommandedTrajectory::CommandedTrajectory(const JointVector& current, std::vector<TrajectoryPoint> goal, Seconds start_s,
                                         const JtasConfig& cfg)
    : nq_(int(current.size())), start_s_(start_s), cfg_(cfg) {
  if (nq_ == 0) throw Error(kWhat, "no joints");
  util::require(cfg_.rate_hz > 0.0, kWhat, "rate_hz", "> 0", cfg_.rate_hz);
  if (!std::isfinite(start_s)) throw Error(kWhat, "start time is not finite");
  final_ = JointVector(nq_);
  add_group(0, current, std::move(goal));
}

CommandedTrajectory::CommandedTrajectory(const Model& model, const JointVector& current,
                                         std::array<std::vector<TrajectoryPoint>, kArms> arm_goals, Seconds start_s,
                                         const JtasConfig& cfg)
    : nq_(int(current.size())), start_s_(start_s), cfg_(cfg) {
  util::check_size(kWhat, "current position: expected", std::size_t(model.nq()), std::size_t(nq_), "joint angles");
  util::require(cfg_.rate_hz > 0.0, kWhat, "rate_hz", "> 0", cfg_.rate_hz);
  if (!std::isfinite(start_s)) throw Error(kWhat, "start time is not finite");
  final_ = JointVector(nq_);
  for (int a = 0; a < kArms; ++a) {
    const int begin = model.arm_offset(Arm(a)), dof = model.arm_dof(Arm(a));
    if (dof == 0) continue;
    add_group(begin, current.segment(begin, dof), std::move(arm_goals[std::size_t(a)]));
  }
}

void CommandedTrajectory::add_group(int begin, const JointVector& current, std::vector<TrajectoryPoint> goal) {
  Group g;
  g.begin = begin;
  g.count = int(current.size());
  g.points = std::move(goal);
  if (g.points.empty()) throw Error(kWhat, "empty goal");
  // The server takes velocities only when the first and last points both have them.
  g.has_velocities = g.points.front().velocities.size() != 0 && g.points.back().velocities.size() != 0;
  if (g.points.size() == 1) {
    TrajectoryPoint first;
    first.positions = current;
    if (g.has_velocities) first.velocities = g.points.front().velocities;
    first.time_from_start_s = 0.0;
    g.points.insert(g.points.begin(), std::move(first));
  }
  for (std::size_t k = 0; k < g.points.size(); ++k) {
    const TrajectoryPoint& p = g.points[k];
    if (p.positions.size() != g.count || (g.has_velocities && p.velocities.size() != g.count)) {
      std::ostringstream m;
      m << "point " << k << " has " << p.positions.size() << " positions, expected " << g.count;
      throw Error(kWhat, m.str());
    }
    if (!p.positions.allFinite() || (g.has_velocities && !p.velocities.allFinite()))
      throw Error(kWhat, "point " + std::to_string(k) + " is not finite");
    if (!std::isfinite(p.time_from_start_s) ||
        (k > 0 && !(p.time_from_start_s > g.points[k - 1].time_from_start_s)))
      throw Error(kWhat, "point times must increase (point " + std::to_string(k) + ")");
  }
  if (g.points.front().time_from_start_s < 0.0) throw Error(kWhat, "a point has a negative time_from_start");
  // "Force velocities to zero at the final timestep" (the server).
  if (g.has_velocities) g.points.back().velocities.setZero();

  g.times.resize(g.points.size());
  for (std::size_t k = 0; k < g.points.size(); ++k) g.times[k] = g.points[k].time_from_start_s;

  const int n_seg = int(g.points.size()) - 1;
  const int n_dim = g.has_velocities ? 2 : 1;
  g.coeffs.assign(std::size_t(n_dim * g.count * n_seg * 4), 0.0);
  // One scratch for every joint's spline (see de_boor_into).
  const std::size_t n_pts = g.points.size();
  std::vector<double> scratch(n_pts + (n_pts + 2) + 2 * std::max<std::size_t>(n_pts - 2, 1) + 4 * (n_pts - 1));
  double* x = scratch.data();
  double* d = x + n_pts;
  double* rhs = d + n_pts + 2;
  double* cs = rhs + std::max<std::size_t>(n_pts - 2, 1);
  double* b = cs + std::max<std::size_t>(n_pts - 2, 1);
  for (int dim = 0; dim < n_dim; ++dim) {
    for (int j = 0; j < g.count; ++j) {
      for (std::size_t k = 0; k < n_pts; ++k) x[k] = dim == 0 ? g.points[k].positions[j] : g.points[k].velocities[j];
      de_boor_into(x, n_seg, d, rhs, cs);
      bezier_into(x, d, n_seg, b);
      // Stored in the power basis c0 + c1 u + c2 u^2 + c3 u^3 (the same cubic),
      // which costs three multiply-adds to evaluate at every tick, with the
      // joints innermost so that a tick evaluates all joints at once.
      for (int k = 0; k < n_seg; ++k) {
        const double* bk = &b[std::size_t(4 * k)];
        double* c = &g.coeffs[std::size_t(((dim * n_seg + k) * 4) * g.count + j)];
        const std::size_t stride = std::size_t(g.count);
        c[0] = bk[0];
        c[stride] = 3.0 * (bk[1] - bk[0]);
        c[2 * stride] = 3.0 * (bk[2] - 2.0 * bk[1] + bk[0]);
        c[3 * stride] = bk[3] - 3.0 * bk[2] + 3.0 * bk[1] - bk[0];
      }
    }
  }
  final_.segment(g.begin, g.count) = g.points.back().positions;
  groups_.push_back(std::move(g));
}

Seconds CommandedTrajectory::end_s() const {
  double t = 0.0;
  for (const Group& g : groups_) t = std::max(t, g.times.back());
  return start_s_ + t;
}

Seconds CommandedTrajectory::end_s(int joint) const {
  for (const Group& g : groups_)
    if (joint >= g.begin && joint < g.begin + g.count) return start_s_ + g.times.back();
  throw Error(kWhat, "no goal commands joint " + std::to_string(joint));
}

// Inlined into eval(): every servo tick goes through here.
[[gnu::always_inline]] inline void CommandedTrajectory::eval_group(const Group& g, double tau, double* q,
                                                                   double* qdot) const {
  const int n_points = int(g.times.size());
  const int n_seg = n_points - 1;
  double* gq = q + g.begin;
  double* gv = qdot + g.begin;
  // bisect.bisect(pnt_times, tau): the number of point times <= tau; from
  // the last point's time on, that is the last point.
  const double* t = g.times.data();
  int idx;
  if (g.hint + 1 < n_points && t[g.hint] <= tau && tau < t[g.hint + 1])
    idx = g.hint + 1;
  else if (g.hint + 2 < n_points && t[g.hint + 1] <= tau && tau < t[g.hint + 2])
    idx = g.hint + 2;
  else
    idx = int(std::upper_bound(g.times.begin(), g.times.end(), tau) - g.times.begin());
  g.hint = std::clamp(idx - 1, 0, std::max(n_points - 2, 0));
  if (idx <= 0 || idx >= n_points) {
    const TrajectoryPoint& p = idx <= 0 ? g.points.front() : g.points.back();
    for (int j = 0; j < g.count; ++j) {
      gq[j] = p.positions[j];
      gv[j] = g.has_velocities ? p.velocities[j] : 0.0;
    }
    return;
  }
  const int seg = idx - 1;
  const double span = g.times[std::size_t(seg + 1)] - g.times[std::size_t(seg)];
  const double u = std::clamp((tau - g.times[std::size_t(seg)]) / span, 0.0, 1.0);
  const double inv_span = 1.0 / span;
  const std::size_t m = std::size_t(g.count);
  const double* c = &g.coeffs[std::size_t(seg) * 4 * m];
  eval_segment(m, u, inv_span, c, g.has_velocities ? &g.coeffs[std::size_t(n_seg + seg) * 4 * m] : nullptr, gq, gv);
}

void CommandedTrajectory::eval(double tau, double* q, double* qdot) const {
  for (const Group& g : groups_) eval_group(g, tau, q, qdot);
}

void CommandedTrajectory::spline(Seconds t, double* q, double* qdot) const { eval(t - start_s_, q, qdot); }

CommandedPoint CommandedTrajectory::spline(Seconds t) const {
  CommandedPoint p{JointVector(nq_), JointVector(nq_)};
  spline(t, p.q.data(), p.qdot.data());
  return p;
}

long CommandedTrajectory::tick_at(Seconds t) const {
  const double tau = t - start_s_;
  if (tau < -kTickEpsilon) return -1;
  return long(std::floor(tau * cfg_.rate_hz + kTickEpsilon));
}

void CommandedTrajectory::command_at_tick(long k, double* q, double* qdot) const {
  eval(double(std::max(k, 0L)) / cfg_.rate_hz, q, qdot);
}

void CommandedTrajectory::command_at_tick(long k, int g, double* q, double* qdot) const {
  eval_group(groups_.at(std::size_t(g)), double(std::max(k, 0L)) / cfg_.rate_hz, q, qdot);
}

void CommandedTrajectory::command(Seconds t, double* q, double* qdot) const {
  const long k = tick_at(t);
  if (k < 0)
    eval(-1.0, q, qdot);
  else
    command_at_tick(k, q, qdot);
}

CommandedPoint CommandedTrajectory::command(Seconds t) const {
  CommandedPoint p{JointVector(nq_), JointVector(nq_)};
  command(t, p.q.data(), p.qdot.data());
  return p;
}

CommandedTrajectory commanded_trajectory(const Model& model, const JointVector& current, const MoveCommand& cmd,
                                         int n_points, const JtasConfig& cfg) {
  return commanded_trajectory(model, current, cmd, cmd.start_s, n_points, cfg);
}

CommandedTrajectory commanded_trajectory(const Model& model, const JointVector& current, const MoveCommand& cmd,
                                         Seconds start_s, int n_points, const JtasConfig& cfg) {
  const JointVector& from = cmd.from.size() != 0 ? cmd.from : current;
  std::array<std::vector<TrajectoryPoint>, kArms> goals;
  for (int a = 0; a < kArms; ++a) goals[std::size_t(a)] = goal_points(model, from, cmd, Arm(a), n_points);
  return CommandedTrajectory(model, current, std::move(goals), start_s, cfg);
}

}  // namespace robodance::robot
