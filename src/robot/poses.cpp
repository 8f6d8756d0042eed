// The pose file: parsing, validation, writing, and the pose-set queries.
#include "robodance/robot/poses.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/util/read_file.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/check.hpp"
#include "robodance/util/fixed.hpp"

namespace robodance::robot {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

bool valid_name(const std::string& n) {
  if (n.empty()) return false;
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

/// Where a pose came from, for messages: the prefix ("poses.txt:7: pose
/// 'arms_up'") and a mention inside another pose's message ("pose 'arms_up' on line 7").
struct Where {
  std::function<std::string(int index)> prefix;
  std::function<std::string(int index)> mention;
};

void validate(const PoseSet& set, const Model& model, const CollisionConfig& cfg, const Where& at) {
  const auto& where = at.prefix;
  for (int i = 0; i < set.size(); ++i) {
    const Pose& p = set.poses[i];
    if (!valid_name(p.name))
      throw Error(where(i), "a pose name is letters, digits, '_', '-' or '.', without spaces");
    if (p.q.size() != model.nq())
      throw Error(where(i), "has " + std::to_string(p.q.size()) + " angles, expected " + std::to_string(model.nq()) +
                                " (left s0..w2, then right s0..w2)");
    model.check_within_limits(p.q, where(i));
    for (int j = 0; j < i; ++j) {
      const Pose& o = set.poses[j];
      if (o.name == p.name) throw Error(where(i), "the name is used twice (also " + at.mention(j) + ")");
      Eigen::Index k = 0;
      const double d = (p.q - o.q).cwiseAbs().maxCoeff(&k);
      if (d < kMinPoseSeparation_rad) {
        std::ostringstream m;
        m << "is the same as " << at.mention(j) << ": no joint differs by " << kMinPoseSeparation_rad
          << " rad or more (largest: " << model.joint(int(k)).name << " by " << d << ")";
        throw Error(where(i), m.str());
      }
    }
    if (auto c = find_collision(model, p.q, cfg)) {
      std::ostringstream m;
      m << "collides: " << c->first << " / " << c->second << " at " << c->distance_m << " m (margin "
        << cfg.margin_m << " m)";
      throw Error(where(i), m.str());
    }
  }
}

}  // namespace

int PoseSet::index_of(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (poses[i].name == name) return i;
  return -1;
}

int PoseSet::nearest(const JointVector& q) const {
  int best = -1;
  double best_d = 0.0;
  for (int i = 0; i < size(); ++i) {
    if (poses[i].q.size() != q.size()) continue;
    const double d = (poses[i].q - q).cwiseAbs().maxCoeff();
    if (best < 0 || d < best_d) best = i, best_d = d;
  }
  return best;
}

std::string PoseSet::fingerprint() const {
  // FNV-1a (64 bit) over names and angles rounded to 1e-4 rad: the same poses
  // written with more or fewer digits give the same fingerprint.
  std::uint64_t h = 0xcbf29ce484222325ull;
  auto mix = [&h](const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 0x100000001b3ull;
  };
  for (const Pose& p : poses) {
    mix(p.name.data(), p.name.size() + 1);  // with the terminating NUL, so "ab"+"c" differs from "a"+"bc"
    for (Eigen::Index i = 0; i < p.q.size(); ++i) {
      const std::int64_t r = std::llround(p.q[i] * 1e4);
      unsigned char le[8];
      for (int k = 0; k < 8; ++k) le[k] = static_cast<unsigned char>(static_cast<std::uint64_t>(r) >> (8 * k));
      mix(le, 8);
    }
    const unsigned char sep = 0xff;
    mix(&sep, 1);
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

namespace {
// A token quoted in an error, cut short: the message stays one readable line
// whatever the file holds (a megabyte-long "name" included).
std::string shown(const std::string& s) {
  constexpr std::size_t kMax = 40;
  return s.size() <= kMax ? s : s.substr(0, kMax) + "...";
}
}  // namespace

PoseSet load_poses(const std::string& path, const Model& model, const CollisionConfig& cfg) {
  constexpr std::size_t kMaxBytes = std::size_t(16) << 20;  // 1000 poses take about 200 KB
  std::istringstream in(util::read_file(path, "pose file", kMaxBytes));
  return read_poses(in, path, model, cfg);
}

PoseSet read_poses(std::istream& in, const std::string& path, const Model& model, const CollisionConfig& cfg) {
  PoseSet set;
  std::vector<int> lines;
  std::string raw;
  for (int line_no = 1; std::getline(in, raw); ++line_no) {
    const std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    const std::string at = path + ":" + std::to_string(line_no);
    const auto colon = line.find(':');
    if (colon == std::string::npos) throw Error(at, "expected 'name: angles', found no ':'");
    Pose p;
    p.name = trim(line.substr(0, colon));
    if (!valid_name(p.name))
      throw Error(at, "'" + shown(p.name) + "' is not a pose name (letters, digits, '_', '-' or '.', without spaces)");
    std::istringstream fields(line.substr(colon + 1));
    std::vector<double> q;
    for (std::string tok; fields >> tok;) {
      double v = 0.0;
      // from_chars does not accept a leading '+'; a file may well have one.
      const char* b = tok.data() + (tok[0] == '+' ? 1 : 0);
      const char* e = tok.data() + tok.size();
      auto r = std::from_chars(b, e, v);
      // Out of range is an overflow (+-inf: refused below as not finite) or
      // an underflow (1e-400), which strtod rounds to zero as it should.
      if (r.ec == std::errc::result_out_of_range) v = std::strtod(tok.c_str(), nullptr);
      else if (r.ec != std::errc() || r.ptr != e)
        throw Error(at, "pose '" + p.name + "': '" + shown(tok) + "' is not a number");
      q.push_back(v);
    }
    p.q = Eigen::Map<const JointVector>(q.data(), Eigen::Index(q.size()));
    set.poses.push_back(std::move(p));
    lines.push_back(line_no);
  }
  if (in.bad()) throw Error(path, "read error");
  if (set.poses.empty()) throw Error(path, "no poses in the file");
  validate(set, model, cfg,
           {[&](int i) { return path + ":" + std::to_string(lines[i]) + ": pose '" + set.poses[i].name + "'"; },
            [&](int i) { return "pose '" + set.poses[i].name + "' on line " + std::to_string(lines[i]); }});
  return set;
}

void validate_poses(const PoseSet& set, const Model& model, const std::string& origin, const CollisionConfig& cfg) {
  if (set.poses.empty()) throw Error(origin, "no poses");
  validate(set, model, cfg, {[&](int i) { return origin + ": pose '" + set.poses[i].name + "'"; },
                             [&](int i) { return "pose '" + set.poses[i].name + "', number " + std::to_string(i); }});
}

void save_poses(const std::string& path, const PoseSet& set, const Model& model) {
  std::ostringstream out;
  out << "# " << set.size() << " poses for " << model.name << ", angles in radians:";
  for (const auto& n : model.joint_names()) out << ' ' << n;
  out << "\n# fingerprint " << set.fingerprint() << "\n";
  for (const Pose& p : set.poses) {
    if (!valid_name(p.name)) throw Error(path, "pose '" + p.name + "': not a pose name a file can hold");
    if (p.q.size() != model.nq())
      util::size_error(path, "pose '" + p.name + "': expected", std::size_t(model.nq()), std::size_t(p.q.size()),
                       "joint angles");
    out << p.name << ':';
    for (Eigen::Index i = 0; i < p.q.size(); ++i) out << (i == model.arm_dof(Arm::left) ? "  " : " ") << util::shortest(p.q[i]);
    out << '\n';
  }
  util::write_text_atomic(path, out.str());
}

Seconds transition_time_s(const Model& model, const JointVector& q0, const JointVector& q1) {
  util::check_size("transition time", "start: expected", std::size_t(model.nq()), std::size_t(q0.size()),
                   "joint angles");
  util::check_size("transition time", "target: expected", std::size_t(model.nq()), std::size_t(q1.size()),
                   "joint angles");
  double t = 0.0;
  for (int j = 0; j < model.nq(); ++j)
    t = std::max(t, kMinJerkPeakVelocityFactor * std::abs(q1[j] - q0[j]) / model.limits(j).velocity);
  return t;
}

}  // namespace robodance::robot
