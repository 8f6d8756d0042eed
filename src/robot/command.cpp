#include "robodance/robot/command.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::robot {

// The one door to MoveCommand's constructor (backend.hpp).
struct MoveCommandFactory {
  static MoveCommand make(JointVector target, Seconds start_s, Seconds duration_s, JointVector from,
                          std::array<Seconds, kArms> profile_s) {
    return MoveCommand(std::move(target), start_s, duration_s, std::move(from), profile_s);
  }
};

namespace {

const char* const kWhat = "move command";

void check_size_finite(const Model& model, const JointVector& q, const char* name) {
  if (q.size() != model.nq())  // (the message is built only on failure)
    util::size_error(kWhat, std::string(name) + ": expected", std::size_t(model.nq()), std::size_t(q.size()),
                     "joint angles");
  for (int i = 0; i < model.nq(); ++i)
    if (!std::isfinite(q[i])) throw Error(kWhat, std::string(name) + " joint " + model.joint(i).name + " is not a finite number");
}

void check_velocity_limits(const Model& model, const CommandConfig& cfg) {
  util::require(cfg.velocity_margin > 0.0 && cfg.velocity_margin <= 1.0, kWhat, "velocity_margin", "in (0, 1]",
                cfg.velocity_margin);
  for (int i = 0; i < model.nq(); ++i)
    if (!(model.limits(i).velocity > 0.0))
      throw Error(kWhat, "joint " + model.joint(i).name + " has no positive velocity limit");
}

std::string describe(const Contact& c) {
  std::ostringstream m;
  m.precision(3);
  m << "path to the target touches " << c.first << " / " << c.second << " (distance " << c.distance_m << " m)";
  return m.str();
}

std::string key_of(const JointVector& from, const JointVector& target, const std::array<Seconds, kArms>& profile_s) {
  const std::size_t nf = sizeof(double) * std::size_t(from.size()), nt = sizeof(double) * std::size_t(target.size());
  std::string key(nf + nt + sizeof profile_s, '\0');
  std::memcpy(key.data(), from.data(), nf);
  std::memcpy(key.data() + nf, target.data(), nt);
  // The swept path depends on the profiles' ratio only: equal profiles all
  // give the straight path, whatever the tempo.
  const Seconds longest = std::max(profile_s[0], profile_s[1]);
  const std::array<double, kArms> shape{profile_s[0] / longest, profile_s[1] / longest};
  std::memcpy(key.data() + nf + nt, shape.data(), sizeof shape);
  return key;
}

template <class PathCheck>
MoveCommand make_checked(const Model& model, const JointVector& from, const JointVector& target, Seconds start_s,
                         Seconds duration_s, const CommandConfig& cfg, PathCheck&& path_check) {
  check_size_finite(model, from, "start position");
  check_size_finite(model, target, "target");
  model.check_within_limits(target, std::string(kWhat) + ": target");
  if (!std::isfinite(start_s) || start_s < 0.0) {
    std::ostringstream m;
    m << "start time " << start_s << " s is not a time on the backend's clock (>= 0)";
    throw Error(kWhat, m.str());
  }
  if (!std::isfinite(duration_s) || !(duration_s > 0.0)) {
    std::ostringstream m;
    m << "duration " << duration_s << " s is not positive";
    throw Error(kWhat, m.str());
  }
  check_velocity_limits(model, cfg);
  const MoveCommand cmd = MoveCommandFactory::make(target, start_s, duration_s, from,
                                                   move_profiles(model, from, target, duration_s, cfg));
  if (const std::optional<Contact>& c = path_check(cmd.profile_s); c) throw Error(kWhat, describe(*c));
  return cmd;
}

}  // namespace

double min_jerk_position(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

double min_jerk_velocity(double s) {
  s = std::clamp(s, 0.0, 1.0);
  const double u = s * (1.0 - s);
  return 30.0 * u * u;
}

Seconds min_profile_duration(const Model& model, const JointVector& from, const JointVector& target, Arm arm,
                             const CommandConfig& cfg) {
  check_size_finite(model, from, "start position");
  check_size_finite(model, target, "target");
  check_velocity_limits(model, cfg);
  Seconds t = 0.0;
  const int begin = model.arm_offset(arm), end = begin + model.arm_dof(arm);
  for (int i = begin; i < end; ++i)
    t = std::max(t, kMinJerkPeakVelocity * std::abs(target[i] - from[i]) / (cfg.velocity_margin * model.limits(i).velocity));
  return t;
}

Seconds min_profile_duration(const Model& model, const JointVector& from, const JointVector& target,
                             const CommandConfig& cfg) {
  return std::max(min_profile_duration(model, from, target, Arm::left, cfg),
                  min_profile_duration(model, from, target, Arm::right, cfg));
}

bool fits_in(const Model& model, const JointVector& from, const JointVector& target, Seconds T,
             const CommandConfig& cfg) {
  return min_profile_duration(model, from, target, cfg) <= T;
}

std::optional<Contact> find_move_collision(const Model& model, const JointVector& from, const JointVector& target,
                                           const std::array<Seconds, kArms>& profile_s, const CollisionConfig& cfg) {
  if (profile_s[0] == profile_s[1]) return find_path_collision(model, from, target, cfg);
  constexpr util::Checks require{"path collision check"};
  util::check_size(require.component, "start: expected", std::size_t(model.nq()), std::size_t(from.size()),
                   "joint angles");
  util::check_size(require.component, "target: expected", std::size_t(model.nq()), std::size_t(target.size()),
                   "joint angles");
  require(cfg.path_step_rad > 0.0, "path_step_rad", "> 0", cfg.path_step_rad);
  require(profile_s[0] > 0.0, "the left arm's profile", "> 0 s", profile_s[0]);
  require(profile_s[1] > 0.0, "the right arm's profile", "> 0 s", profile_s[1]);
  const Seconds T = std::max(profile_s[0], profile_s[1]);
  // Over a time step T / n an arm's joint moves at most 1.875 |dq| (T / T_arm) / n.
  double worst = 0.0;
  for (int a = 0; a < kArms; ++a) {
    const int b = model.arm_offset(Arm(a)), d = model.arm_dof(Arm(a));
    if (d == 0) continue;
    const double span = (target.segment(b, d) - from.segment(b, d)).cwiseAbs().maxCoeff();
    worst = std::max(worst, kMinJerkPeakVelocity * span * T / profile_s[std::size_t(a)]);
  }
  if (!std::isfinite(worst)) throw Error("path collision check", "joint angles must be finite");
  const int n = std::max(1, int(std::ceil(worst / cfg.path_step_rad)));
  const JointVector dq = target - from;
  std::vector<std::array<double, kArms>> phase(std::size_t(n) + 1);
  for (int k = 0; k <= n; ++k) {
    const Seconds t = T * double(k) / double(n);
    for (int a = 0; a < kArms; ++a)
      phase[std::size_t(k)][std::size_t(a)] = k == n ? 1.0 : min_jerk_position(t / profile_s[std::size_t(a)]);
  }
  return find_sampled_path_collision(
      model, from, target, phase,
      [&](int k, JointVector& q) {
        if (k == n) {
          q = target;
          return;
        }
        for (int a = 0; a < kArms; ++a) {
          const int b = model.arm_offset(Arm(a)), d = model.arm_dof(Arm(a));
          q.segment(b, d) = from.segment(b, d) + phase[std::size_t(k)][std::size_t(a)] * dq.segment(b, d);
        }
      },
      cfg);
}

std::array<Seconds, kArms> move_profiles(const Model& model, const JointVector& from, const JointVector& target,
                                         Seconds duration_s, const CommandConfig& cfg) {
  std::array<Seconds, kArms> p{};
  for (int a = 0; a < kArms; ++a)
    p[std::size_t(a)] = std::max(duration_s, min_profile_duration(model, from, target, Arm(a), cfg));
  return p;
}

namespace {
bool same_capsules(const std::vector<Capsule>& a, const std::vector<Capsule>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].a != b[i].a || a[i].b != b[i].b || a[i].radius != b[i].radius) return false;
  return true;
}
}  // namespace

bool same_geometry(const Model& a, const Model& b) {
  if (&a == &b) return true;
  if (a.nq() != b.nq() || !same_capsules(a.body, b.body) || a.body_exemptions.size() != b.body_exemptions.size())
    return false;
  for (std::size_t i = 0; i < a.body_exemptions.size(); ++i)
    if (a.body_exemptions[i].link != b.body_exemptions[i].link || a.body_exemptions[i].body != b.body_exemptions[i].body)
      return false;
  for (int k = 0; k < kArms; ++k) {
    const ArmChain &ca = a.arms[std::size_t(k)], &cb = b.arms[std::size_t(k)];
    if (ca.joints.size() != cb.joints.size() || !ca.mount.isApprox(cb.mount, 0.0) || !ca.tool.isApprox(cb.tool, 0.0))
      return false;
    for (std::size_t j = 0; j < ca.joints.size(); ++j) {
      const Joint &ja = ca.joints[j], &jb = cb.joints[j];
      if (ja.name != jb.name || ja.origin.matrix() != jb.origin.matrix() || ja.axis != jb.axis ||
          ja.limits.lower != jb.limits.lower || ja.limits.upper != jb.limits.upper ||
          !same_capsules(ja.link_geometry, jb.link_geometry))
        return false;
    }
  }
  return true;
}

PathMemo::PathMemo(Model model, const CollisionConfig& cfg) : model_(std::move(model)), cfg_(cfg) {}

const std::optional<Contact>& PathMemo::check(const JointVector& from, const JointVector& target,
                                              const std::array<Seconds, kArms>& profile_s) {
  std::string key = key_of(from, target, profile_s);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = memo_.find(key);
    if (it != memo_.end()) {
      ++hits_;
      return it->second;
    }
    // Equal profiles sweep the straight path, whose verdict is the same both
    // ways to the bit (find_path_collision): the way back's "free" answers this
    // one. (A contact is looked for again: the first one depends on the direction.)
    if (profile_s[0] == profile_s[1]) {
      const auto back = memo_.find(key_of(target, from, profile_s));
      if (back != memo_.end() && !back->second) {
        ++hits_;
        return back->second;
      }
    }
  }
  std::optional<Contact> answer = find_move_collision(model_, from, target, profile_s, cfg_);
  std::lock_guard<std::mutex> lock(mutex_);
  return memo_.try_emplace(std::move(key), std::move(answer)).first->second;
}

std::size_t PathMemo::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return memo_.size();
}

std::size_t PathMemo::hits() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}

MoveCommand make_move_command(const Model& model, const JointVector& from, const JointVector& target, Seconds start_s,
                              Seconds duration_s, const CommandConfig& cfg) {
  std::optional<Contact> contact;
  return make_checked(model, from, target, start_s, duration_s, cfg,
                      [&](const std::array<Seconds, kArms>& p) -> const std::optional<Contact>& {
                        contact = find_move_collision(model, from, target, p, cfg.collision);
                        return contact;
                      });
}

MoveCommand make_move_command(const Model& model, const JointVector& from, const JointVector& target, Seconds start_s,
                              Seconds duration_s, const CommandConfig& cfg, PathMemo& memo) {
  if (!same_geometry(memo.model(), model) || memo.config().margin_m != cfg.collision.margin_m ||
      memo.config().path_step_rad != cfg.collision.path_step_rad)
    throw Error(kWhat, "the path memo was made for another model or collision config");
  return make_checked(model, from, target, start_s, duration_s, cfg,
                      [&](const std::array<Seconds, kArms>& p) -> const std::optional<Contact>& {
                        return memo.check(from, target, p);
                      });
}

std::vector<TrajectoryPoint> goal_points(const Model& model, const JointVector& from, const MoveCommand& cmd, Arm arm,
                                         int n_points) {
  util::require(n_points >= 2, "goal points", "n_points", ">= 2", n_points);
  check_size_finite(model, from, "start position");
  check_size_finite(model, cmd.target, "target");
  const Seconds T = std::max(cmd.profile_s[std::size_t(arm)], cmd.duration_s);
  if (!(T > 0.0)) throw Error("goal points", "the command has no duration (make it with make_move_command)");
  const int begin = model.arm_offset(arm), dof = model.arm_dof(arm);
  const JointVector q0 = from.segment(begin, dof), q1 = cmd.target.segment(begin, dof);
  const JointVector dq = q1 - q0;
  std::vector<TrajectoryPoint> points(static_cast<std::size_t>(n_points));
  for (int k = 0; k < n_points; ++k) {
    const double s = double(k) / double(n_points - 1);
    TrajectoryPoint& p = points[std::size_t(k)];
    p.time_from_start_s = s * T;
    if (k == n_points - 1) {  // exactly the target, not q0 + dq * 1.0 rounded
      p.positions = q1;
      p.velocities = JointVector::Zero(dof);
    } else {
      p.positions = q0 + dq * min_jerk_position(s);
      p.velocities = dq * (min_jerk_velocity(s) / T);
    }
  }
  return points;
}

}  // namespace robodance::robot
