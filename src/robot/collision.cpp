#include "robodance/robot/collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "robodance/error.hpp"
#include "robodance/robot/kinematics.hpp"
#include "robodance/util/check.hpp"

namespace robodance::robot {
namespace {

/// "path collision check: start: expected 14 joint angles, got 7" (or "target: ...").
void check_ends(const Model& model, const JointVector& from, const JointVector& target) {
  util::check_size("path collision check", "start: expected", std::size_t(model.nq()), std::size_t(from.size()),
                   "joint angles");
  util::check_size("path collision check", "target: expected", std::size_t(model.nq()), std::size_t(target.size()),
                   "joint angles");
}

/// A capsule moved to the base frame, remembering which link it belongs to.
struct Placed {
  Eigen::Vector3d a, b;
  double radius;
  int link;
};

struct Scratch {
  std::vector<Eigen::Isometry3d> frames;
  std::array<std::vector<Placed>, kArms> arm;
};

void place_arm(const Model& model, const JointVector& q, Arm arm, Scratch& s) {
  arm_link_placements(model, q, arm, s.frames);
  auto& out = s.arm[int(arm)];
  out.clear();
  const auto& joints = model.arms[int(arm)].joints;
  for (int i = 0; i < int(joints.size()); ++i)
    for (const Capsule& c : joints[i].link_geometry)
      out.push_back(Placed{s.frames[i] * c.a, s.frames[i] * c.b, c.radius, i});
}

bool exempt(const Model& model, int link, int body) {
  return std::any_of(model.body_exemptions.begin(), model.body_exemptions.end(),
                     [&](const BodyExemption& e) { return e.link == link && e.body == body; });
}

std::string link_name(const Model& model, Arm arm, int link) {
  return model.arms[int(arm)].joints[link].name + " link";
}

std::string body_name(const Model& model, int body) {
  return body < int(model.body_names.size()) ? model.body_names[body] : "body " + std::to_string(body);
}

/// The closest checked pair at q. (All pairs are always measured: a path check
/// spends nearly all its time on free samples, where no early exit could help.)
Contact closest(const Model& model, const JointVector& q, Scratch& s) {
  util::check_size("collision check", "expected", std::size_t(model.nq()), std::size_t(q.size()), "joint angles");
  place_arm(model, q, Arm::left, s);
  place_arm(model, q, Arm::right, s);
  double best = std::numeric_limits<double>::infinity();
  int kind = -1, i0 = 0, i1 = 0;  // kind: 0 arm/arm (left link, right link); 1 + arm: arm/body (link, body)
  for (const Placed& l : s.arm[0]) {
    for (const Placed& r : s.arm[1]) {
      const double d = segment_distance(l.a, l.b, r.a, r.b) - l.radius - r.radius;
      if (d < best) best = d, kind = 0, i0 = l.link, i1 = r.link;
    }
  }
  for (int arm = 0; arm < kArms; ++arm) {
    for (const Placed& p : s.arm[arm]) {
      for (int b = 0; b < int(model.body.size()); ++b) {
        if (exempt(model, p.link, b)) continue;
        const Capsule& c = model.body[b];
        const double d = segment_distance(p.a, p.b, c.a, c.b) - p.radius - c.radius;
        if (d < best) best = d, kind = 1 + arm, i0 = p.link, i1 = b;
      }
    }
  }
  Contact c;
  c.distance_m = best;
  if (kind == 0) {
    c.first = link_name(model, Arm::left, i0);
    c.second = link_name(model, Arm::right, i1);
  } else if (kind > 0) {
    c.first = link_name(model, Arm(kind - 1), i0);
    c.second = body_name(model, i1);
  }
  return c;
}

/// The checked capsule pairs of one link pair of a path check, measured only when due.
struct PathGroup {
  int arm0, link0;   // link link0 of arm arm0
  int arm1, link1;   // arm1 >= 0: link link1 of arm arm1; arm1 < 0: body capsule link1
  double speed0, speed1;  // bound on the capsules' motion per unit of their arm's progress [m]
  int begin, end;    // its capsule pairs in the members list
};

/// The most any point of each link's capsules can move per unit of progress
/// along an arm's line: sum over the joints m up to the link of |dq_m| times
/// the lever arm, bounded without q by the joint-origin offsets down the chain
/// plus the capsule end's distance from its link frame (convexity: the ends
/// bound the whole segment).
std::vector<double> link_speeds(const ArmChain& chain, const JointVector& dq, int offset) {
  const int n = int(chain.joints.size());
  std::vector<double> speed(std::size_t(n), 0.0);
  for (int i = 0; i < n; ++i) {
    double reach = 0.0;
    for (const Capsule& c : chain.joints[i].link_geometry) reach = std::max({reach, c.a.norm(), c.b.norm()});
    double s = 0.0, lever = reach;  // lever: bound on |p - origin of joint m|, growing as m goes up the chain
    for (int m = i; m >= 0; --m) {
      s += std::abs(dq[offset + m]) * lever;
      lever += chain.joints[m].origin.translation().norm();
    }
    speed[std::size_t(i)] = s;
  }
  return speed;
}

std::optional<Contact> check(const Model& model, const JointVector& q, const CollisionConfig& cfg, Scratch& s) {
  Contact c = closest(model, q, s);
  if (c.distance_m < cfg.margin_m) return c;
  return std::nullopt;
}

/// One arm's link frames and placed capsules at the current path sample,
/// computed only as far as the due pairs need them. Same joint_frame() products,
/// in the same order, as arm_link_placements() and place_arm(): the values are bit-identical.
struct LazyArm {
  const ArmChain* chain = nullptr;
  int offset = 0;
  int sample = -1;        // the sample the cached values belong to
  int frames_done = 0;    // frames[0 .. frames_done - 1] are valid for `sample`
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Placed> placed;
  std::vector<int> placed_at;  // sample at which placed[c] was computed
  std::vector<const Capsule*> capsule;

  std::vector<Eigen::Vector3d> center;  // per link: bounding sphere of its capsules, in the link frame
  std::vector<double> sphere_m;

  void init(const Model& model, Arm arm) {
    chain = &model.arms[std::size_t(arm)];
    offset = model.arm_offset(arm);
    frames.resize(chain->joints.size());
    for (const Joint& j : chain->joints) {
      Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
      for (std::size_t c = 0; c < j.link_geometry.size(); ++c) {
        const Capsule& g = j.link_geometry[c];
        if (c == 0) lo = hi = g.a;
        lo = lo.cwiseMin(g.a).cwiseMin(g.b);
        hi = hi.cwiseMax(g.a).cwiseMax(g.b);
      }
      const Eigen::Vector3d mid = 0.5 * (lo + hi);
      double r = 0.0;
      for (const Capsule& g : j.link_geometry) r = std::max(r, std::max((g.a - mid).norm(), (g.b - mid).norm()) + g.radius);
      center.push_back(mid);
      sphere_m.push_back(r);
    }
    for (int i = 0; i < int(chain->joints.size()); ++i)
      for (const Capsule& c : chain->joints[std::size_t(i)].link_geometry) {
        placed.push_back(Placed{c.a, c.b, c.radius, i});
        capsule.push_back(&c);
      }
    placed_at.assign(placed.size(), -1);
  }
  const Eigen::Isometry3d& frame(int link, int k, const JointVector& q) {
    if (sample != k) sample = k, frames_done = 0;
    for (; frames_done <= link; ++frames_done) {
      const Joint& j = chain->joints[std::size_t(frames_done)];
      const Eigen::Isometry3d& t = frames_done > 0 ? frames[std::size_t(frames_done - 1)] : chain->mount;
      frames[std::size_t(frames_done)] = joint_frame(t, j, q[offset + frames_done]);
    }
    return frames[std::size_t(link)];
  }
  const Placed& get(int cap, int k, const JointVector& q) {
    if (sample != k) sample = k, frames_done = 0;
    Placed& p = placed[std::size_t(cap)];
    if (placed_at[std::size_t(cap)] == k) return p;
    for (; frames_done <= p.link; ++frames_done) {
      const Joint& j = chain->joints[std::size_t(frames_done)];
      const Eigen::Isometry3d& t = frames_done > 0 ? frames[std::size_t(frames_done - 1)] : chain->mount;
      frames[std::size_t(frames_done)] = joint_frame(t, j, q[offset + frames_done]);
    }
    const Eigen::Isometry3d& f = frames[std::size_t(p.link)];
    const Capsule& c = *capsule[std::size_t(cap)];
    p.a = f * c.a;
    p.b = f * c.b;
    placed_at[std::size_t(cap)] = k;
    return p;
  }
};

}  // namespace

double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1) {
  // Minimise |p0 + s d1 - (q0 + t d2)| over s, t in [0, 1]: solve the
  // unconstrained problem, clamp s, recompute t for it, clamp t, recompute s.
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-18;
  double s = 0.0, t = 0.0;
  if (a <= kTiny && e <= kTiny) return r.norm();  // two points
  if (a <= kTiny) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > kTiny * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;  // parallel: any s
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

double capsule_distance(const Capsule& c0, const Capsule& c1) {
  return segment_distance(c0.a, c0.b, c1.a, c1.b) - c0.radius - c1.radius;
}

std::optional<Contact> find_sampled_path_collision(const Model& model, const JointVector& from,
                                                   const JointVector& target,
                                                   const std::vector<std::array<double, kArms>>& progress,
                                                   const std::function<void(int k, JointVector& q)>& configuration,
                                                   const CollisionConfig& cfg) {
  check_ends(model, from, target);
  // A quintic's phase, rounded, may step back by an ulp: allow kBack of it. Then
  // for j > k, |p_j - p_k| <= (running max of p up to j) - p_k + kBack, a bound
  // that only grows with j, so the next due sample can be searched for.
  constexpr double kBack = 1e-12;
  std::vector<std::array<double, kArms>> reach(progress.size());
  for (std::size_t k = 0; k < progress.size(); ++k)
    for (int a = 0; a < kArms; ++a) {
      const double p = progress[k][std::size_t(a)];
      const double before = k > 0 ? reach[k - 1][std::size_t(a)] : p;
      if (!std::isfinite(p) || p < before - kBack)
        throw Error("path collision check", "progress must be finite and nondecreasing");
      reach[k][std::size_t(a)] = std::max(before, p);
    }
  const JointVector dq = target - from;
  if (!dq.allFinite()) throw Error("path collision check", "joint angles must be finite");
  const int n = int(progress.size());
  if (n == 0) return std::nullopt;

  // Rounding in q and in the distances is ~1e-15 m; this slack keeps the skip
  // conservative by orders of magnitude more than that.
  constexpr double kSlack_m = 1e-9;
  // A link's bounding sphere is much looser than its capsules: once it comes
  // this near, measuring the pairs buys more skipped samples than it costs
  // (measured on the 21 shipped poses: 0.05-0.1 m best).
  constexpr double kSphereNear_m = 0.1;
  Scratch s;
  std::array<std::vector<double>, kArms> speed;
  for (int a = 0; a < kArms; ++a) {
    const ArmChain& chain = model.arms[std::size_t(a)];
    speed[std::size_t(a)] = link_speeds(chain, dq, model.arm_offset(Arm(a)));
    std::size_t count = 0;
    for (const Joint& j : chain.joints) count += j.link_geometry.size();
    s.arm[std::size_t(a)].reserve(count);
  }
  // The same pairs closest() measures, grouped by link pair (the link's
  // bounding sphere tests a whole group at once).
  std::array<std::vector<std::vector<int>>, kArms> caps;  // per link: capsule indices in the placed list
  for (int a = 0; a < kArms; ++a) {
    int idx = 0;
    const auto& joints = model.arms[std::size_t(a)].joints;
    caps[std::size_t(a)].resize(joints.size());
    for (std::size_t i = 0; i < joints.size(); ++i)
      for (std::size_t c = 0; c < joints[i].link_geometry.size(); ++c) caps[std::size_t(a)][i].push_back(idx++);
  }
  std::vector<PathGroup> groups;
  std::vector<std::pair<int, int>> members;  // (capsule of arm0, capsule of arm1 or body capsule)
  const auto add_group = [&](int a0, int l0, int a1, int l1) {
    PathGroup g{a0, l0, a1, l1, speed[std::size_t(a0)][std::size_t(l0)],
                a1 >= 0 ? speed[std::size_t(a1)][std::size_t(l1)] : 0.0, int(members.size()), 0};
    for (int c0 : caps[std::size_t(a0)][std::size_t(l0)]) {
      if (a1 >= 0)
        for (int c1 : caps[std::size_t(a1)][std::size_t(l1)]) members.push_back({c0, c1});
      else
        members.push_back({c0, l1});
    }
    g.end = int(members.size());
    if (g.end > g.begin) groups.push_back(g);
  };
  for (int l0 = 0; l0 < int(caps[0].size()); ++l0)
    for (int l1 = 0; l1 < int(caps[1].size()); ++l1) add_group(0, l0, 1, l1);
  const int n_links = int(std::max(model.arms[0].joints.size(), model.arms[1].joints.size()));
  const int n_body = int(model.body.size());
  std::vector<char> exempt_pair(std::size_t(n_links * n_body), 0);
  for (const BodyExemption& e : model.body_exemptions)
    if (e.link >= 0 && e.link < n_links && e.body >= 0 && e.body < n_body) exempt_pair[std::size_t(e.link * n_body + e.body)] = 1;
  for (int a = 0; a < kArms; ++a)
    for (int l = 0; l < int(caps[std::size_t(a)].size()); ++l)
      for (int b = 0; b < n_body; ++b)
        if (!exempt_pair[std::size_t(l * n_body + b)]) add_group(a, l, -1, b);
  std::vector<Eigen::Vector3d> body_center;
  std::vector<double> body_sphere_m;
  for (const Capsule& c : model.body) {
    body_center.push_back(0.5 * (c.a + c.b));
    body_sphere_m.push_back(0.5 * (c.b - c.a).norm() + c.radius);
  }

  // Groups wait in per-sample lists (linked through next) until they are due.
  std::vector<int> head(std::size_t(n), -1), next(groups.size(), -1);
  for (int i = int(groups.size()) - 1; i >= 0; --i) next[std::size_t(i)] = i + 1 < int(groups.size()) ? i + 1 : -1;
  if (!groups.empty()) head[0] = 0;
  JointVector q(model.nq());
  std::array<LazyArm, kArms> lazy;
  for (int a = 0; a < kArms; ++a) lazy[std::size_t(a)].init(model, Arm(a));
  for (int k = 0; k < n; ++k) {
    const int first = head[std::size_t(k)];
    if (first < 0) continue;
    configuration(k, q);
    for (int i = first; i >= 0;) {
      const PathGroup& g = groups[std::size_t(i)];
      const int after = next[std::size_t(i)];
      LazyArm& arm0 = lazy[std::size_t(g.arm0)];
      const Eigen::Vector3d c0 = arm0.frame(g.link0, k, q) * arm0.center[std::size_t(g.link0)];
      double d;
      if (g.arm1 >= 0) {
        LazyArm& arm1 = lazy[std::size_t(g.arm1)];
        const Eigen::Vector3d c1 = arm1.frame(g.link1, k, q) * arm1.center[std::size_t(g.link1)];
        d = (c0 - c1).norm() - arm0.sphere_m[std::size_t(g.link0)] - arm1.sphere_m[std::size_t(g.link1)];
      } else {
        d = (c0 - body_center[std::size_t(g.link1)]).norm() - arm0.sphere_m[std::size_t(g.link0)] -
            body_sphere_m[std::size_t(g.link1)];
      }
      // The spheres bound every pair of the group from below; only when they
      // come near are the pairs themselves measured.
      if (d < cfg.margin_m + kSlack_m + kSphereNear_m) {
        d = std::numeric_limits<double>::infinity();
        for (int m = g.begin; m < g.end; ++m) {
          const auto [cap0, cap1] = members[std::size_t(m)];
          const Placed& x = arm0.get(cap0, k, q);
          double dm;
          if (g.arm1 >= 0) {
            const Placed& y = lazy[std::size_t(g.arm1)].get(cap1, k, q);
            dm = segment_distance(x.a, x.b, y.a, y.b) - x.radius - y.radius;
          } else {
            const Capsule& c = model.body[std::size_t(cap1)];
            dm = segment_distance(x.a, x.b, c.a, c.b) - x.radius - c.radius;
          }
          // Touching here: the sample is a contact; report it as find_collision() does.
          if (dm < cfg.margin_m) return check(model, q, cfg, s);
          d = std::min(d, dm);
        }
      }
      // The first later sample where the distance could have fallen below the margin.
      const double room = d - cfg.margin_m - kSlack_m;
      const auto moved = [&](int j) {
        const auto& rj = reach[std::size_t(j)];
        const auto& pk = progress[std::size_t(k)];
        double m = (rj[std::size_t(g.arm0)] - pk[std::size_t(g.arm0)] + kBack) * g.speed0;
        if (g.arm1 >= 0) m += (rj[std::size_t(g.arm1)] - pk[std::size_t(g.arm1)] + kBack) * g.speed1;
        return m;
      };
      // Galloping from k + 1 (most groups are due again within a few samples),
      // then bisection; every j < lo has moved(j) < room.
      int lo = k + 1, hi = k + 1;
      for (int step = 1; hi < n && moved(hi) < room; step *= 2) lo = hi + 1, hi += step;
      hi = std::min(hi, n);  // answer in [lo, hi]; hi = n means never
      while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        if (moved(mid) < room) lo = mid + 1;
        else hi = mid;
      }
      if (lo < n) {
        next[std::size_t(i)] = head[std::size_t(lo)];
        head[std::size_t(lo)] = i;
      }
      i = after;
    }
  }
  return std::nullopt;
}

Contact closest_pair(const Model& model, const JointVector& q) {
  Scratch s;
  return closest(model, q, s);
}

std::optional<Contact> find_collision(const Model& model, const JointVector& q, const CollisionConfig& cfg) {
  Scratch s;
  return check(model, q, cfg, s);
}

namespace {

std::optional<Contact> sampled_straight_path(const Model& model, const JointVector& q0, const JointVector& q1,
                                             const CollisionConfig& cfg) {
  const JointVector dq = q1 - q0;
  const double span = dq.cwiseAbs().maxCoeff();
  if (!std::isfinite(span)) throw Error("path collision check", "joint angles must be finite");
  const int steps = std::max(1, int(std::ceil(span / cfg.path_step_rad)));
  std::vector<std::array<double, kArms>> progress(std::size_t(steps) + 1);
  for (int k = 0; k <= steps; ++k) progress[std::size_t(k)].fill(double(k) / steps);
  return find_sampled_path_collision(model, q0, q1, progress,
                                     [&](int k, JointVector& q) { q = q0 + (double(k) / steps) * dq; }, cfg);
}

}  // namespace

std::optional<Contact> find_path_collision(const Model& model, const JointVector& q0, const JointVector& q1,
                                           const CollisionConfig& cfg) {
  check_ends(model, q0, q1);
  util::require(cfg.path_step_rad > 0.0, "path collision check", "path_step_rad", "> 0", cfg.path_step_rad);
  if (!std::lexicographical_compare(q1.begin(), q1.end(), q0.begin(), q0.end()))
    return sampled_straight_path(model, q0, q1, cfg);
  // Sampled from q1, the verdict is the one q1 -> q0 gets; a contact is then
  // looked for from q0, whose first one the caller wants (should rounding find
  // none that way, the one from q1 stands: the verdict is the canonical one's).
  std::optional<Contact> canonical = sampled_straight_path(model, q1, q0, cfg);
  if (!canonical) return std::nullopt;
  std::optional<Contact> first = sampled_straight_path(model, q0, q1, cfg);
  return first ? first : canonical;
}

}  // namespace robodance::robot
