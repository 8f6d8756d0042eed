// Compiling MJCF text and URDF files into mjModel.
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <regex>
#include <set>

#include "robodance/error.hpp"
#include "robodance/util/read_file.hpp"
#include "robodance/util/warning.hpp"
#include "robodance/robot_mujoco/mujoco_model.hpp"
#include "robot_groups.hpp"

namespace robodance::robot {

void MjModelDeleter::operator()(mjModel_* m) const { mj_deleteModel(m); }
void MjDataDeleter::operator()(mjData_* d) const { mj_deleteData(d); }

namespace {

namespace fs = std::filesystem;

// mj_loadXML reads files only; the text goes through a private temp file.
class TempFile {
 public:
  explicit TempFile(const std::string& content, const char* suffix) {
    std::string pattern = (fs::temp_directory_path() / "robodance-mujoco-XXXXXX").string() + suffix;
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    const int fd = mkstemps(buf.data(), int(std::strlen(suffix)));
    if (fd < 0) throw Error(pattern, "cannot create a temp file for the MuJoCo model");
    path_ = buf.data();
    const bool ok = ::write(fd, content.data(), content.size()) == ssize_t(content.size());
    ::close(fd);
    if (!ok) {
      fs::remove(path_);
      throw Error(path_, "cannot write the MuJoCo model (disk full?)");
    }
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the current
// folder; a library must not litter the user's folder: warnings go to the
// program's warning sink (util/warning.hpp).
void warn_to_sink(const char* msg) { util::warn(std::string("mujoco: ") + msg); }
void install_warning_handler() {
  static std::once_flag once;
  std::call_once(once, [] { mju_user_warning = warn_to_sink; });
}

// MuJoCo's loaders keep the "last loaded" model in a global: one load at a time.
std::mutex& loader_mutex() {
  static std::mutex m;
  return m;
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

MjModelPtr load_file(const std::string& path, const std::string& what) {
  install_warning_handler();
  std::array<char, 1000> err{};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err.data(), int(err.size()));
  if (!m) throw Error(what, "MuJoCo cannot load the model: " + one_line(err.data()));
  return MjModelPtr(m);
}

std::string read_text(const fs::path& path) {
  constexpr std::size_t kMaxBytes = std::size_t(16) << 20;  // Baxter's is 100 KB
  return util::read_file(path.string(), "robot model file", kMaxBytes);  // a URDF, or MuJoCo's saved MJCF
}

// The folder a package://NAME/ path means: the nearest ancestor of the URDF
// holding a package.xml (ROS convention), else the URDF's parent's parent.
fs::path package_root(const fs::path& urdf) {
  for (fs::path p = fs::absolute(urdf).parent_path(); !p.empty(); p = p.parent_path()) {
    if (fs::exists(p / "package.xml")) return p;
    if (p == p.root_path()) break;
  }
  return fs::absolute(urdf).parent_path().parent_path();
}

// Mesh file names made absolute, Collada swapped for the STL beside it.
std::string resolve_meshes(const std::string& urdf_text, const fs::path& urdf_path) {
  const fs::path root = package_root(urdf_path);
  const fs::path dir = fs::absolute(urdf_path).parent_path();
  static const std::regex mesh_re(R"re(<mesh\b[^>]*?\bfilename\s*=\s*"([^"]*)")re");
  std::string out;
  std::size_t last = 0;
  for (auto it = std::sregex_iterator(urdf_text.begin(), urdf_text.end(), mesh_re); it != std::sregex_iterator();
       ++it) {
    std::string file = (*it)[1].str();
    fs::path p;
    if (file.rfind("package://", 0) == 0) {
      const std::string rest = file.substr(10);
      const auto slash = rest.find('/');
      p = root / (slash == std::string::npos ? rest : rest.substr(slash + 1));
    } else if (file.rfind("file://", 0) == 0) {
      p = file.substr(7);
    } else {
      p = fs::path(file).is_absolute() ? fs::path(file) : dir / file;
    }
    std::string ext = p.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".dae") {
      for (const char* twin : {".STL", ".stl"}) {
        fs::path stl = p;
        stl.replace_extension(twin);
        if (fs::exists(stl)) {
          p = stl;
          break;
        }
      }
    }
    if (!fs::exists(p))
      throw Error(urdf_path.string(), "mesh " + file + " not found (MuJoCo 2.2.2 needs an STL or OBJ twin)");
    out.append(urdf_text, last, std::size_t(it->position(1)) - last);
    out += p.string();
    last = std::size_t(it->position(1) + it->length(1));
  }
  out.append(urdf_text, last, std::string::npos);
  return out;
}

std::string with_mujoco_extension(const std::string& urdf_text, const std::string& urdf_path) {
  static const std::regex robot_re(R"re(<robot[^>]*>)re");
  std::smatch m;
  if (!std::regex_search(urdf_text, m, robot_re)) throw Error(urdf_path, "not a URDF (no <robot> element)");
  const std::string ext =
      "\n<mujoco><compiler strippath=\"false\" balanceinertia=\"true\" discardvisual=\"false\" "
      "fusestatic=\"false\"/></mujoco>\n";
  const auto at = std::size_t(m.position(0) + m.length(0));
  return urdf_text.substr(0, at) + ext + urdf_text.substr(at);
}

// The MJCF of a model just loaded, with `extra` added before </mujoco> and
// `bodies` at the start of the worldbody.
std::string saved_mjcf_with(const mjModel* m, const std::string& extra, const std::string& bodies,
                            const std::string& what) {
  std::string pattern = (fs::temp_directory_path() / "robodance-mujoco-XXXXXX.xml").string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = mkstemps(buf.data(), 4);
  if (fd < 0) throw Error(what, "cannot create a temp file");
  ::close(fd);
  const std::string path = buf.data();
  std::array<char, 1000> err{};
  const int ok = mj_saveLastXML(path.c_str(), m, err.data(), int(err.size()));
  std::string text = ok ? read_text(path) : std::string();
  std::error_code ec;
  fs::remove(path, ec);
  if (!ok) throw Error(what, "MuJoCo cannot save the model: " + one_line(err.data()));
  const auto end = text.rfind("</mujoco>");
  const auto world = text.find("<worldbody>");
  if (end == std::string::npos || world == std::string::npos || world > end) throw Error(what, "MuJoCo saved no MJCF");
  const auto at = world + std::strlen("<worldbody>");
  return text.substr(0, at) + "\n" + bodies + text.substr(at, end - at) + extra + text.substr(end);
}

void apply_runtime_settings(mjModel* m, const Model& model, const MjcfConfig& cfg) {
  m->opt.timestep = cfg.timestep_s;
  m->opt.integrator = mjINT_IMPLICIT;
  for (int i = 0; i < m->nv; ++i) {
    m->dof_armature[i] = cfg.armature;
    m->dof_damping[i] = std::max(m->dof_damping[i], cfg.damping);
  }
  // The same contact rules as make_mjcf: left/right/body groups.
  const std::vector<int> group = body_groups(m, model);
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0) continue;  // visual geoms stay visual
    switch (group[m->geom_bodyid[g]]) {
      case kGroupLeft: m->geom_contype[g] = 1; m->geom_conaffinity[g] = 2 | 4; break;
      case kGroupRight: m->geom_contype[g] = 2; m->geom_conaffinity[g] = 1 | 4; break;
      default: m->geom_contype[g] = 4; m->geom_conaffinity[g] = 1 | 2; break;
    }
  }
}

// The lowest point of geom g as posed in d [m].
double lowest_z(const mjModel* m, const mjData* d, int g) {
  const double* R = d->geom_xmat + 9 * g;  // row-major: world = R * local
  const double z0 = d->geom_xpos[3 * g + 2];
  const double* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_MESH: {
      const int id = m->geom_dataid[g];
      double lo = 1e9;
      for (int v = m->mesh_vertadr[id]; v < m->mesh_vertadr[id] + m->mesh_vertnum[id]; ++v) {
        const float* p = m->mesh_vert + 3 * v;
        lo = std::min(lo, z0 + R[6] * p[0] + R[7] * p[1] + R[8] * p[2]);
      }
      return lo;
    }
    case mjGEOM_BOX: return z0 - (std::abs(R[6]) * s[0] + std::abs(R[7]) * s[1] + std::abs(R[8]) * s[2]);
    case mjGEOM_CAPSULE: return z0 - std::abs(R[8]) * s[1] - s[0];
    case mjGEOM_CYLINDER:
      return z0 - std::abs(R[8]) * s[1] - s[0] * std::sqrt(std::max(0.0, 1.0 - R[8] * R[8]));
    case mjGEOM_SPHERE: return z0 - s[0];
    default: return z0 - m->geom_rbound[g];
  }
}

// The floor (make_mjcf's) under the lowest drawn point of the fixed body at
// the zero pose: a pedestal's foot stands on it.
void place_floor(mjModel* m, const Model& model) {
  const int floor = mj_name2id(m, mjOBJ_GEOM, "floor");
  if (floor < 0) return;
  MjDataPtr d(mj_makeData(m));
  mj_kinematics(m, d.get());
  const std::vector<int> group = body_groups(m, model);
  double lo = 1e9;
  for (int g = 0; g < m->ngeom; ++g) {
    if (g == floor || group[m->geom_bodyid[g]] != kGroupBody) continue;
    if (m->geom_group[g] != kCapsuleGroup && m->geom_group[g] != kVisualGroup) continue;
    lo = std::min(lo, lowest_z(m, d.get(), g));
  }
  if (lo < 1e8) {
    m->geom_pos[3 * floor + 2] = lo;
    m->geom_sameframe[floor] = 0;  // else mj_kinematics puts it at its body's frame, ignoring geom_pos
  }
}

}  // namespace

MjModelPtr compile_mjcf(const std::string& mjcf, const std::string& what) {
  const std::lock_guard lock(loader_mutex());
  const TempFile file(mjcf, ".xml");
  return load_file(file.path(), what);
}

MjModelPtr compile_model(const Model& model, const MjcfConfig& cfg) {
  MjModelPtr m = compile_mjcf(make_mjcf(model, cfg), model.name.empty() ? "robot model" : model.name + " model");
  place_floor(m.get(), model);
  return m;
}

MjModelPtr compile_urdf(const std::string& urdf_path, const Model& model, const MjcfConfig& cfg) {
  const std::string text = with_mujoco_extension(resolve_meshes(read_text(urdf_path), urdf_path), urdf_path);
  const std::lock_guard lock(loader_mutex());
  std::string mjcf;
  {
    const TempFile file(text, ".urdf");
    MjModelPtr first = load_file(file.path(), urdf_path);
    for (const std::string& name : model.joint_names())
      if (mj_name2id(first.get(), mjOBJ_JOINT, name.c_str()) < 0)
        throw Error(urdf_path, "MuJoCo's model has no joint " + name);
    // Pairs touching at the URDF's zero pose (a shoulder on the torso) never count.
    apply_runtime_settings(first.get(), model, cfg);
    MjDataPtr d(mj_makeData(first.get()));
    mj_forward(first.get(), d.get());
    std::set<std::pair<int, int>> pairs;
    for (int c = 0; c < d->ncon; ++c) {
      const int b1 = first->geom_bodyid[d->contact[c].geom1], b2 = first->geom_bodyid[d->contact[c].geom2];
      pairs.insert({std::min(b1, b2), std::max(b1, b2)});
    }
    // A floor under the lowest geom, lights and textures as make_mjcf's.
    double floor_z = 0.0;
    for (int g = 0; g < first->ngeom; ++g) floor_z = std::min(floor_z, d->geom_xpos[3 * g + 2] - first->geom_rbound[g]);
    std::string extra = scenery_assets();
    if (!pairs.empty()) {
      extra += "<contact>\n";
      for (const auto& [b1, b2] : pairs)
        extra += std::string("  <exclude body1=\"") + mj_id2name(first.get(), mjOBJ_BODY, b1) + "\" body2=\"" +
                 mj_id2name(first.get(), mjOBJ_BODY, b2) + "\"/>\n";
      extra += "</contact>\n";
    }
    mjcf = saved_mjcf_with(first.get(), extra, scenery_bodies(floor_z, cfg.floor), urdf_path);
  }
  const TempFile file(mjcf, ".xml");
  MjModelPtr m = load_file(file.path(), urdf_path);
  apply_runtime_settings(m.get(), model, cfg);
  return m;
}

}  // namespace robodance::robot
