// A Model from any URDF with two serial arms (urdfdom does the XML).
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

#include "robodance/error.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/util/read_file.hpp"
#include "robodance/util/warning.hpp"

namespace robodance::robot {
namespace {

/// Keeps urdfdom's first error for our message instead of printing it.
/// (console_bridge's handler is process-wide: load_urdf is not for threads.)
class FirstError : public console_bridge::OutputHandler {
 public:
  FirstError() { console_bridge::useOutputHandler(this); }
  ~FirstError() override { console_bridge::restorePreviousOutputHandler(); }
  FirstError(const FirstError&) = delete;
  FirstError& operator=(const FirstError&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first.empty()) first = text;
  }
  std::string first;
};

Eigen::Isometry3d to_eigen(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return t;
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    default: return "of unknown type";
  }
}

/// The joints from `base` down to `tip`, in that order.
std::vector<urdf::JointConstSharedPtr> chain(const urdf::ModelInterface& urdf, const std::string& base,
                                             const std::string& tip, const std::string& path) {
  if (!urdf.getLink(base)) throw Error(path, "no link named '" + base + "' (the base)");
  urdf::LinkConstSharedPtr link = urdf.getLink(tip);
  if (!link) throw Error(path, "no link named '" + tip + "' (an arm's tip)");
  std::vector<urdf::JointConstSharedPtr> joints;
  while (link->name != base) {
    if (!link->parent_joint) throw Error(path, "link '" + tip + "' is not below link '" + base + "'");
    // A walk longer than the model has links is going round a loop of
    // joints, which urdfdom lets through when the loop is not the root's.
    if (joints.size() >= urdf.links_.size())
      throw Error(path, "the joints above link '" + tip + "' make a loop, never reaching link '" + base + "'");
    joints.push_back(link->parent_joint);
    link = urdf.getLink(link->parent_joint->parent_link_name);
    if (!link) throw Error(path, "joint '" + joints.back()->name + "' has no parent link");
  }
  return {joints.rbegin(), joints.rend()};
}

double link_mass(const urdf::ModelInterface& urdf, const std::string& name) {
  auto link = urdf.getLink(name);
  return link && link->inertial ? link->inertial->mass : 0.0;
}

ArmChain make_chain(const urdf::ModelInterface& urdf, const UrdfArms& cfg, const std::string& tip,
                    const std::string& path) {
  ArmChain arm;
  // Fixed transforms pile up here until the next movable joint takes them.
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  bool first = true;
  for (const auto& uj : chain(urdf, cfg.base_link, tip, path)) {
    const Eigen::Isometry3d origin = to_eigen(uj->parent_to_joint_origin_transform);
    if (uj->type == urdf::Joint::FIXED) {
      pending = pending * origin;
      if (!arm.joints.empty()) arm.joints.back().link_mass += link_mass(urdf, uj->child_link_name);
      continue;
    }
    if (uj->type != urdf::Joint::REVOLUTE && uj->type != urdf::Joint::CONTINUOUS)
      throw Error(path, "joint '" + uj->name + "' is " + type_name(uj->type) +
                            ": only revolute, continuous and fixed joints are supported");
    Joint j;
    j.name = uj->name;
    if (first) {
      arm.mount = pending;  // base -> the first joint's parent link
      j.origin = origin;
      first = false;
    } else {
      j.origin = pending * origin;
    }
    pending = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d axis(uj->axis.x, uj->axis.y, uj->axis.z);
    if (!(axis.norm() > 1e-9)) throw Error(path, "joint '" + uj->name + "' has a zero axis");
    j.axis = axis.normalized();
    if (uj->type == urdf::Joint::CONTINUOUS) {
      j.limits.lower = -std::numbers::pi;
      j.limits.upper = std::numbers::pi;
    } else {
      if (!uj->limits) throw Error(path, "revolute joint '" + uj->name + "' has no <limit>");
      j.limits.lower = uj->limits->lower;
      j.limits.upper = uj->limits->upper;
      if (!(j.limits.lower < j.limits.upper))
        throw Error(path, "joint '" + uj->name + "' has an empty range (lower >= upper)");
    }
    j.limits.velocity = uj->limits && uj->limits->velocity > 0 ? uj->limits->velocity : cfg.default_velocity_rad_s;
    j.limits.effort = uj->limits ? uj->limits->effort : 0.0;
    j.limits.acceleration = cfg.acceleration_rad_s2;
    j.link_mass = link_mass(urdf, uj->child_link_name);
    arm.joints.push_back(std::move(j));
  }
  if (arm.joints.empty()) throw Error(path, "no revolute joint between '" + cfg.base_link + "' and '" + tip + "'");
  arm.tool = pending;
  // One capsule per link, along the bone to the next joint (or to the tool point).
  for (std::size_t i = 0; i < arm.joints.size(); ++i) {
    const Eigen::Vector3d end =
        i + 1 < arm.joints.size() ? arm.joints[i + 1].origin.translation() : arm.tool.translation();
    arm.joints[i].link_geometry = {Capsule{Eigen::Vector3d::Zero(), end, cfg.capsule_radius_m}};
  }
  return arm;
}

namespace fs = std::filesystem;

// The folder a package://NAME/ path means: the nearest ancestor of the URDF
// holding a package.xml (ROS convention), else the URDF's parent's parent.
fs::path package_root(const fs::path& urdf) {
  for (fs::path p = fs::absolute(urdf).parent_path(); !p.empty(); p = p.parent_path()) {
    if (fs::exists(p / "package.xml")) return p;
    if (p == p.root_path()) break;
  }
  return fs::absolute(urdf).parent_path().parent_path();
}

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// The file a URDF mesh name means, one MuJoCo 2.2 reads (STL, OBJ, MSH):
/// a Collada file's twin beside it. Empty, after a warning, when there is none.
std::string mesh_file(const std::string& name, const fs::path& urdf_path, const std::string& link, bool on_arm) {
  fs::path p;
  if (name.rfind("package://", 0) == 0) {
    const std::string rest = name.substr(10);
    const auto slash = rest.find('/');
    p = package_root(urdf_path) / (slash == std::string::npos ? rest : rest.substr(slash + 1));
  } else if (name.rfind("file://", 0) == 0) {
    p = name.substr(7);
  } else {
    p = fs::path(name).is_absolute() ? fs::path(name) : fs::absolute(urdf_path).parent_path() / name;
  }
  const std::string fallback = on_arm ? "link '" + link + "' drawn as capsules" : "link '" + link + "' not drawn";
  const std::string ext = lower_extension(p);
  if (ext != ".stl" && ext != ".obj" && ext != ".msh") {
    for (const char* twin : {".STL", ".stl", ".obj", ".OBJ"}) {
      fs::path t = p;
      t.replace_extension(twin);
      if (fs::is_regular_file(t)) return t.lexically_normal().string();
    }
    util::warn(urdf_path.string() + ": mesh " + p.string() + " is " + (ext.empty() ? "of no known format" : ext) +
               ", which MuJoCo 2.2 cannot read, and has no STL or OBJ twin beside it: " + fallback);
    return {};
  }
  if (!fs::is_regular_file(p)) {
    util::warn(urdf_path.string() + ": mesh " + p.string() + " not found: " + fallback);
    return {};
  }
  return p.lexically_normal().string();
}

std::array<float, 4> visual_colour(const urdf::ModelInterface& urdf, const urdf::Visual& v) {
  urdf::MaterialSharedPtr mat = v.material;
  if ((!mat || (mat->color.r == 0 && mat->color.g == 0 && mat->color.b == 0 && mat->color.a == 0)) &&
      !v.material_name.empty())
    mat = urdf.getMaterial(v.material_name);
  if (!mat) return {0.4f, 0.4f, 0.42f, 1.0f};  // no colour given: a mid grey
  return {mat->color.r, mat->color.g, mat->color.b, mat->color.a > 0 ? mat->color.a : 1.0f};
}

/// Every link's <visual>s on the model link (or the fixed body) it moves with.
void add_visuals(const urdf::ModelInterface& urdf, const UrdfArms& cfg, const std::string& path, Model& m) {
  std::map<std::string, std::pair<int, int>> model_joint;  // name -> (arm, index)
  for (int a = 0; a < kArms; ++a)
    for (std::size_t i = 0; i < m.arms[a].joints.size(); ++i) model_joint[m.arms[a].joints[i].name] = {a, int(i)};
  struct Placed {
    Eigen::Isometry3d world;      // the link in the root's frame, every joint at 0
    std::pair<int, int> owner;    // (arm, joint index), or (-1, -1): the fixed body
  };
  std::map<std::string, Placed> placed;
  std::map<std::pair<int, int>, Eigen::Isometry3d> owner_frame;  // the model link's frame, root's frame
  std::vector<urdf::LinkConstSharedPtr> todo{urdf.getRoot()};
  placed[urdf.getRoot()->name] = {Eigen::Isometry3d::Identity(), {-1, -1}};
  while (!todo.empty()) {
    const urdf::LinkConstSharedPtr link = todo.back();
    todo.pop_back();
    const Placed here = placed[link->name];
    for (const auto& uj : link->child_joints) {
      const urdf::LinkConstSharedPtr child = urdf.getLink(uj->child_link_name);
      if (!child) continue;
      Placed p{here.world * to_eigen(uj->parent_to_joint_origin_transform), here.owner};
      if (auto it = model_joint.find(uj->name); it != model_joint.end()) {
        p.owner = it->second;
        owner_frame[p.owner] = p.world;
      }
      placed[child->name] = p;
      todo.push_back(child);
    }
  }
  const auto base = placed.find(cfg.base_link);
  const Eigen::Isometry3d base_world = base != placed.end() ? base->second.world : Eigen::Isometry3d::Identity();
  std::vector<urdf::LinkSharedPtr> links;
  urdf.getLinks(links);
  for (const auto& link : links) {
    const auto at = placed.find(link->name);
    if (at == placed.end()) continue;
    const bool on_arm = at->second.owner.first >= 0;
    const Eigen::Isometry3d ref = on_arm ? owner_frame[at->second.owner] : base_world;
    std::vector<urdf::VisualSharedPtr> visuals = link->visual_array;
    if (visuals.empty() && link->visual) visuals.push_back(link->visual);
    for (const auto& uv : visuals) {
      if (!uv || !uv->geometry) continue;
      Visual v;
      v.link = link->name;
      v.pose = ref.inverse() * at->second.world * to_eigen(uv->origin);
      v.rgba = visual_colour(urdf, *uv);
      switch (uv->geometry->type) {
        case urdf::Geometry::MESH: {
          const auto& mesh = static_cast<const urdf::Mesh&>(*uv->geometry);
          v.shape = Visual::Shape::mesh;
          v.mesh = mesh_file(mesh.filename, path, link->name, on_arm);
          if (v.mesh.empty()) continue;
          v.size = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
          break;
        }
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(*uv->geometry);
          v.shape = Visual::Shape::box;
          v.size = Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(*uv->geometry);
          v.shape = Visual::Shape::cylinder;
          v.size = Eigen::Vector3d(c.radius, c.length, 0.0);
          break;
        }
        case urdf::Geometry::SPHERE: {
          v.shape = Visual::Shape::sphere;
          v.size = Eigen::Vector3d(static_cast<const urdf::Sphere&>(*uv->geometry).radius, 0.0, 0.0);
          break;
        }
        default: continue;
      }
      if (on_arm)
        m.arms[at->second.owner.first].joints[std::size_t(at->second.owner.second)].link_visuals.push_back(v);
      else
        m.body_visuals.push_back(v);
    }
  }
}

}  // namespace

Model load_urdf(const std::string& path, const UrdfArms& arms) {
  constexpr std::size_t kMaxBytes = std::size_t(16) << 20;  // Baxter's is 100 KB
  return parse_urdf(util::read_file(path, "URDF file", kMaxBytes), path, arms);
}

Model parse_urdf(const std::string& xml, const std::string& path, const UrdfArms& arms) {
  urdf::ModelInterfaceSharedPtr urdf;
  std::string why;
  {
    FirstError capture;
    // TinyXML 2.6 (under urdfdom) steps over a UTF-8 lead byte's whole
    // sequence, so one in the last 3 bytes carries it past the terminating
    // NUL and reads on (a fuzzer found it). NUL padding keeps the C string
    // the same and the over-read inside our buffer, where it stops at once.
    std::string padded = xml;
    padded.append(8, '\0');
    urdf = urdf::parseURDF(padded);
    why = capture.first;
  }
  if (!urdf) throw Error(path, "not a valid URDF (" + (why.empty() ? "urdfdom could not parse it" : "urdfdom: " + why) + ")");
  if (!(arms.capsule_radius_m > 0.0)) throw Error(path, "capsule_radius_m must be positive");
  Model m;
  m.name = urdf->getName();
  m.arms[int(Arm::left)] = make_chain(*urdf, arms, arms.left_tip, path);
  m.arms[int(Arm::right)] = make_chain(*urdf, arms, arms.right_tip, path);
  // A joint shared by both chains (a waist) would be two joints of the model
  // that must move together: a JointVector cannot say that.
  for (const Joint& l : m.arms[0].joints)
    for (const Joint& r : m.arms[1].joints)
      if (l.name == r.name)
        throw Error(path, "joint '" + l.name + "' is on both arms' chains: choose a base_link below it");
  add_visuals(*urdf, arms, path, m);
  return m;
}

}  // namespace robodance::robot
