// The Model written as MJCF. MuJoCo 2.2.2 has no model-editing API, so text
// is the only way in; every number is printed with full precision so the
// compiled model is the Model, not a rounding of it.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>

#include "robodance/robot_mujoco/mujoco_model.hpp"
#include "robodance/util/warning.hpp"

namespace robodance::robot {
namespace {

// Contact groups (contype / conaffinity bits): an arm touches the other arm
// and the body; nothing touches its own group, so an arm's links, and the
// body's capsules, never collide among themselves.
constexpr int kLeftBit = 1, kRightBit = 2, kBodyBit = 4;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string quat(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}

std::string safe_name(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
  return out;
}

double capsule_volume(const Capsule& c) {
  const double len = (c.b - c.a).norm();
  return std::numbers::pi * c.radius * c.radius * (len + 4.0 / 3.0 * c.radius);
}

struct Inertial {
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  double mass = 0.0;
};

// Each capsule as a solid cylinder (the hemispherical caps add 2r/3 of
// length each, volume-wise) holding its share of the mass; summed about the
// common centre of mass. A floor keeps the smallest principal moment, which
// MuJoCo needs positive, sensible for a link a few centimetres thick.
Inertial link_inertial(const std::vector<Capsule>& caps, double mass) {
  Inertial in;
  in.mass = mass;
  double volume = 0.0;
  for (const Capsule& c : caps) volume += capsule_volume(c);
  if (caps.empty() || volume <= 0.0) {
    const double i = mass * 0.05 * 0.05 * 0.4;  // a 5 cm ball
    in.inertia = Eigen::Matrix3d::Identity() * i;
    return in;
  }
  for (const Capsule& c : caps) in.com += capsule_volume(c) / volume * 0.5 * (c.a + c.b);
  for (const Capsule& c : caps) {
    const double m = mass * capsule_volume(c) / volume;
    const Eigen::Vector3d d = c.b - c.a;
    const double len = d.norm() + 4.0 / 3.0 * c.radius;
    const double r2 = c.radius * c.radius;
    Eigen::Matrix3d local = Eigen::Vector3d(m * (3 * r2 + len * len) / 12.0, m * (3 * r2 + len * len) / 12.0,
                                            m * r2 / 2.0)
                                .asDiagonal();
    Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
    if (d.norm() > 1e-9) rot = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
    const Eigen::Vector3d p = 0.5 * (c.a + c.b) - in.com;
    in.inertia += rot * local * rot.transpose() + m * (p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose());
  }
  const double floor = mass * 1e-4;
  in.inertia += Eigen::Matrix3d::Identity() * floor;
  return in;
}

void capsule_geom(std::ostringstream& x, const Capsule& c, const char* rgba, int contype, int conaffinity,
                  const std::string& indent, int group) {
  if ((c.b - c.a).norm() < 1e-9)
    x << indent << "<geom type=\"sphere\" pos=\"" << vec(c.a) << "\" size=\"" << num(c.radius) << "\"";
  else
    x << indent << "<geom type=\"capsule\" fromto=\"" << vec(c.a) << " " << vec(c.b) << "\" size=\""
      << num(c.radius) << "\"";
  x << " rgba=\"" << rgba << "\" contype=\"" << contype << "\" conaffinity=\"" << conaffinity << "\" group=\""
    << group << "\"/>\n";
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Each warning once per process: a model is compiled for every backend made.
void warn_once(const std::string& message) {
  static std::mutex mutex;
  static std::set<std::string> said;
  {
    const std::lock_guard lock(mutex);
    if (!said.insert(message).second) return;
  }
  util::warn(message);
}

// The visuals of a model as MJCF: one <mesh> asset per file (both arms share
// theirs) and the geoms, drawn only (contype = conaffinity = 0, group 1).
class Visuals {
 public:
  Visuals(const Model& model, bool enabled) : model_(model), enabled_(enabled) {
    if (!enabled_) return;
    namespace fs = std::filesystem;
    std::map<std::string, std::string> missing;  // file -> link, each said on its own
    int unplaced = 0;                            // relative names with no (existing) folder
    const bool have_dir = !model.visual_dir.empty() && fs::is_directory(model.visual_dir);
    auto visit = [&](const Visual& v) {
      if (v.shape != Visual::Shape::mesh) return;
      const bool relative = !fs::path(v.mesh).is_absolute();
      if (relative && !have_dir) {
        ++unplaced;
        return;
      }
      const fs::path p = relative ? fs::path(model.visual_dir) / v.mesh : fs::path(v.mesh);
      std::error_code ec;
      if (!fs::is_regular_file(p, ec)) {
        missing.emplace(p.string(), v.link);
        return;
      }
      const std::string key = p.string() + "|" + vec(v.size);
      if (!assets_.count(key)) assets_[key] = {"mesh" + std::to_string(assets_.size()), p.string(), vec(v.size)};
    };
    for (const ArmChain& arm : model.arms)
      for (const Joint& j : arm.joints)
        for (const Visual& v : j.link_visuals) visit(v);
    for (const Visual& v : model.body_visuals) visit(v);
    const std::string who = model.name.empty() ? "robot" : model.name;
    if (unplaced > 0 && model.visual_dir.empty())
      warn_once(who + ": its meshes were not found (" + std::to_string(unplaced) +
                " files; set ROBODANCE_DATA_DIR to the folder holding baxter_meshes/): drawn as capsules");
    else if (unplaced > 0)
      warn_once(who + ": mesh folder " + model.visual_dir + " not found: drawn as capsules");
    for (const auto& [file, link] : missing)
      warn_once(who + ": mesh " + file + " not found: link '" + link + "' drawn as capsules");
  }

  std::string assets() const {
    std::string out;
    for (const auto& [key, a] : assets_)
      out += "    <mesh name=\"" + a.name + "\" file=\"" + xml_escape(a.file) + "\" scale=\"" + a.scale + "\"/>\n";
    return out;
  }

  /// All of `visuals` drawn: the capsules they stand for may hide.
  bool complete(const std::vector<Visual>& visuals) const {
    if (!enabled_ || visuals.empty()) return false;
    for (const Visual& v : visuals)
      if (v.shape == Visual::Shape::mesh && !asset(v)) return false;
    return true;
  }

  /// The geoms of `visuals`; with `all_or_nothing` (a link that has capsules
  /// to fall back on) none unless every one of its meshes was found.
  void geoms(std::ostringstream& x, const std::vector<Visual>& visuals, const std::string& indent,
             bool all_or_nothing) const {
    if (!enabled_ || (all_or_nothing && !complete(visuals))) return;
    for (const Visual& v : visuals) {
      const std::string where = "pos=\"" + vec(v.pose.translation()) + "\" quat=\"" + quat(v.pose.linear()) + "\"";
      char rgba[64];
      std::snprintf(rgba, sizeof rgba, "%.4g %.4g %.4g %.4g", v.rgba[0], v.rgba[1], v.rgba[2], v.rgba[3]);
      std::string shape;
      switch (v.shape) {
        case Visual::Shape::mesh: {
          const Asset* a = asset(v);
          if (!a) continue;  // not found (said so): the link's capsules show instead
          shape = "type=\"mesh\" mesh=\"" + a->name + "\"";
          break;
        }
        case Visual::Shape::box: shape = "type=\"box\" size=\"" + vec(0.5 * v.size.cwiseAbs()) + "\""; break;
        case Visual::Shape::cylinder:
          shape = "type=\"cylinder\" size=\"" + num(v.size.x()) + " " + num(0.5 * v.size.y()) + "\"";
          break;
        case Visual::Shape::sphere: shape = "type=\"sphere\" size=\"" + num(v.size.x()) + "\""; break;
      }
      x << indent << "<geom " << shape;
      x << " " << where << " rgba=\"" << rgba << "\" contype=\"0\" conaffinity=\"0\" group=\"" << kVisualGroup
        << "\"/>\n";
    }
  }

 private:
  struct Asset {
    std::string name, file, scale;
  };
  const Asset* asset(const Visual& v) const {
    namespace fs = std::filesystem;
    const fs::path p = fs::path(v.mesh).is_absolute() || model_.visual_dir.empty()
                           ? fs::path(v.mesh) : fs::path(model_.visual_dir) / v.mesh;
    const auto it = assets_.find(p.string() + "|" + vec(v.size));
    return it == assets_.end() ? nullptr : &it->second;
  }
  const Model& model_;
  bool enabled_;
  std::map<std::string, Asset> assets_;
};

// Baxter's livery: red housings on the long links, black joints between.
const char* link_rgba(int i) {
  static const char* kRed = "0.72 0.08 0.08 1";
  static const char* kBlack = "0.12 0.12 0.13 1";
  return (i == 0 || i == 2 || i == 4) ? kRed : kBlack;
}

}  // namespace

std::string scenery_assets(const std::string& meshes) {
  std::ostringstream x;
  x << "  <visual>\n"
    << "    <headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.45 0.45 0.45\" specular=\"0.1 0.1 0.1\"/>\n"
    << "    <quality shadowsize=\"2048\" offsamples=\"4\"/>\n"
    << "    <map znear=\"0.02\"/>\n"
    << "  </visual>\n"
    << "  <asset>\n"
    << "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.78 0.78 0.8\" rgb2=\"0.64 0.65 0.68\""
       " width=\"512\" height=\"512\"/>\n"
    << "    <material name=\"floor\" texture=\"grid\" texrepeat=\"8 8\" reflectance=\"0\"/>\n"
    << "    <texture name=\"sky\" type=\"skybox\" builtin=\"gradient\" rgb1=\"0.32 0.36 0.42\" rgb2=\"0.08 0.09 0.11\""
       " width=\"256\" height=\"256\"/>\n"
    << meshes
    << "  </asset>\n";
  return x.str();
}

std::string scenery_bodies(double floor_z, bool floor) {
  std::ostringstream x;
  x << "    <light name=\"key\" pos=\"2.0 -1.5 3.0\" dir=\"-0.55 0.4 -0.75\" directional=\"true\" castshadow=\"true\""
       " diffuse=\"0.6 0.6 0.6\"/>\n"
    << "    <light name=\"fill\" pos=\"1.5 2.0 2.0\" dir=\"-0.5 -0.6 -0.6\" directional=\"true\" castshadow=\"false\""
       " diffuse=\"0.25 0.25 0.28\"/>\n";
  if (floor)
    x << "    <geom name=\"floor\" type=\"plane\" pos=\"0 0 " << num(floor_z) << "\" size=\"4 4 0.1\" material=\"floor\""
      << " contype=\"0\" conaffinity=\"0\" group=\"" << kSceneryGroup << "\"/>\n";
  return x.str();
}

std::string make_mjcf(const Model& model, const MjcfConfig& cfg) {
  const Visuals visuals(model, cfg.visuals);
  std::ostringstream x;
  x << "<mujoco model=\"" << safe_name(model.name.empty() ? "robot" : model.name) << "\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << num(cfg.timestep_s) << "\" integrator=\"implicit\" gravity=\"0 0 -9.81\"/>\n"
    << "  <size njmax=\"500\" nconmax=\"200\"/>\n"
    << scenery_assets(visuals.assets())
    << "  <default>\n"
    << "    <joint type=\"hinge\" limited=\"true\" armature=\"" << num(cfg.armature) << "\" damping=\""
    << num(cfg.damping) << "\"/>\n"
    << "    <geom condim=\"3\" friction=\"0.5 0.005 0.0001\"/>\n"
    << "  </default>\n"
    << "  <worldbody>\n";
  double floor_z = 0.0;
  for (const Capsule& c : model.body) floor_z = std::min({floor_z, c.a.z() - c.radius, c.b.z() - c.radius});
  x << scenery_bodies(floor_z, cfg.floor);

  const int body_caps_group = visuals.complete(model.body_visuals) ? kHiddenGroup : kCapsuleGroup;
  for (std::size_t k = 0; k < model.body.size(); ++k) {
    const std::string name = k < model.body_names.size() ? model.body_names[k] : "body";
    x << "    <body name=\"body" << k << "_" << safe_name(name) << "\">\n";
    capsule_geom(x, model.body[k], "0.2 0.2 0.22 1", kBodyBit, kLeftBit | kRightBit, "      ", body_caps_group);
    x << "    </body>\n";
  }
  if (!model.body_visuals.empty() && cfg.visuals) {
    x << "    <body name=\"body_visual\">\n";
    visuals.geoms(x, model.body_visuals, "      ", !model.body.empty());
    x << "    </body>\n";
  }

  for (int a = 0; a < kArms; ++a) {
    const ArmChain& arm = model.arms[a];
    const int self = a == 0 ? kLeftBit : kRightBit;
    const int other = a == 0 ? kRightBit : kLeftBit;
    std::string indent = "    ";
    for (std::size_t i = 0; i < arm.joints.size(); ++i) {
      const Joint& j = arm.joints[i];
      // The first body carries the mount: arm bodies nest straight under the world.
      const Eigen::Isometry3d place = i == 0 ? Eigen::Isometry3d(arm.mount * j.origin) : j.origin;
      x << indent << "<body name=\"" << safe_name(j.name) << "\" pos=\"" << vec(place.translation()) << "\" quat=\""
        << quat(place.linear()) << "\">\n";
      const std::string in = indent + "  ";
      const Inertial inertial = link_inertial(j.link_geometry, std::max(j.link_mass, cfg.min_link_mass_kg));
      const Eigen::Matrix3d& I = inertial.inertia;
      x << in << "<inertial pos=\"" << vec(inertial.com) << "\" mass=\"" << num(inertial.mass) << "\" fullinertia=\""
        << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " " << num(I(0, 1)) << " " << num(I(0, 2))
        << " " << num(I(1, 2)) << "\"/>\n";
      x << in << "<joint name=\"" << safe_name(j.name) << "\" axis=\"" << vec(j.axis.normalized()) << "\" range=\""
        << num(j.limits.lower) << " " << num(j.limits.upper) << "\"/>\n";
      const int group = visuals.complete(j.link_visuals) ? kHiddenGroup : kCapsuleGroup;
      for (const Capsule& c : j.link_geometry)
        capsule_geom(x, c, link_rgba(int(i)), self, other | kBodyBit, in, group);
      visuals.geoms(x, j.link_visuals, in, !j.link_geometry.empty());
      if (i + 1 == arm.joints.size())
        x << in << "<site name=\"" << to_string(Arm(a)) << "_gripper\" pos=\"" << vec(arm.tool.translation())
          << "\" size=\"0.012\" rgba=\"0.9 0.9 0.9 1\"/>\n";
      indent = in;
    }
    for (std::size_t i = arm.joints.size(); i-- > 0;) {
      indent.resize(indent.size() - 2);
      x << indent << "</body>\n";
    }
  }
  x << "  </worldbody>\n";

  if (!model.body_exemptions.empty()) {
    x << "  <contact>\n";
    for (const ArmChain& arm : model.arms)
      for (const BodyExemption& e : model.body_exemptions) {
        if (e.link < 0 || e.link >= int(arm.joints.size()) || e.body < 0 || e.body >= int(model.body.size())) continue;
        const std::string name = e.body < int(model.body_names.size()) ? model.body_names[e.body] : "body";
        x << "    <exclude body1=\"" << safe_name(arm.joints[e.link].name) << "\" body2=\"body" << e.body << "_"
          << safe_name(name) << "\"/>\n";
      }
    x << "  </contact>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

}  // namespace robodance::robot
