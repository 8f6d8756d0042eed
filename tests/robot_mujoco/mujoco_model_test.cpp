// Tests for src/robot_mujoco/mjcf.cpp and compile.cpp: the MJCF is the Model.
#include "robodance/robot_mujoco/mujoco_model.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/robot/kinematics.hpp"
#include "robodance/util/warning.hpp"
#include "support/test_support.hpp"

namespace robodance::robot {
namespace {

TEST(MujocoModelTest, CompilesTheModelJointForJoint) {
  const Model model = baxter();
  const MjModelPtr m = compile_model(model);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->nq, model.nq());
  EXPECT_EQ(m->nv, model.nq());
  EXPECT_EQ(m->opt.integrator, mjINT_IMPLICIT);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.002);
  for (int i = 0; i < model.nq(); ++i) {
    const Joint& j = model.joint(i);
    const int id = mj_name2id(m.get(), mjOBJ_JOINT, j.name.c_str());
    ASSERT_GE(id, 0) << j.name;
    EXPECT_NEAR(m->jnt_range[2 * id], j.limits.lower, 1e-8) << j.name;
    EXPECT_NEAR(m->jnt_range[2 * id + 1], j.limits.upper, 1e-8) << j.name;
    EXPECT_DOUBLE_EQ(m->dof_armature[m->jnt_dofadr[id]], 0.01);
    EXPECT_DOUBLE_EQ(m->dof_damping[m->jnt_dofadr[id]], 0.7);
    const int body = m->jnt_bodyid[id];
    EXPECT_NEAR(m->body_mass[body], j.link_mass, 1e-8) << j.name;
    for (int k = 0; k < 3; ++k) EXPECT_GT(m->body_inertia[3 * body + k], 0.0) << j.name;
  }
}

TEST(MujocoModelTest, ForwardKinematicsMatchesTheModel) {
  const Model model = baxter();
  const MjModelPtr m = compile_model(model);
  MjDataPtr d(mj_makeData(m.get()));
  JointVector q(model.nq());
  for (int i = 0; i < model.nq(); ++i)  // a configuration with every joint away from 0
    q[i] = model.limits(i).lower + (0.3 + 0.03 * i) * (model.limits(i).upper - model.limits(i).lower);
  for (int i = 0; i < model.nq(); ++i) d->qpos[m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, model.joint(i).name.c_str())]] = q[i];
  mj_kinematics(m.get(), d.get());
  for (int a = 0; a < kArms; ++a) {
    const std::string site = std::string(to_string(Arm(a))) + "_gripper";
    const int id = mj_name2id(m.get(), mjOBJ_SITE, site.c_str());
    ASSERT_GE(id, 0);
    const Eigen::Vector3d expected = gripper_position(model, q, Arm(a));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(d->site_xpos[3 * id + k], expected[k], 1e-6) << site;
  }
}

TEST(MujocoModelTest, ExcludesTheExemptPairsOnly) {
  const Model model = baxter();
  const MjModelPtr m = compile_model(model);
  EXPECT_EQ(m->nexclude, int(2 * model.body_exemptions.size()));
  // An arm never collides with itself, it does with the other arm and the body.
  const int l = mj_name2id(m.get(), mjOBJ_BODY, "left_w2"), r = mj_name2id(m.get(), mjOBJ_BODY, "right_w2");
  const int torso = mj_name2id(m.get(), mjOBJ_BODY, "body0_torso");
  ASSERT_GE(l, 0);
  ASSERT_GE(r, 0);
  ASSERT_GE(torso, 0);
  auto collides = [&](int b1, int b2) {
    const int g1 = m->body_geomadr[b1], g2 = m->body_geomadr[b2];
    return (m->geom_contype[g1] & m->geom_conaffinity[g2]) || (m->geom_contype[g2] & m->geom_conaffinity[g1]);
  };
  EXPECT_TRUE(collides(l, r));
  EXPECT_TRUE(collides(l, torso));
  EXPECT_FALSE(collides(l, mj_name2id(m.get(), mjOBJ_BODY, "left_s0")));
}

/// The warnings given while alive (util::warn), instead of stderr.
class CaptureWarnings {
 public:
  CaptureWarnings() : before_(util::set_warning_sink([this](std::string_view m) { got.emplace_back(m); })) {}
  ~CaptureWarnings() { util::set_warning_sink(before_); }
  CaptureWarnings(const CaptureWarnings&) = delete;
  CaptureWarnings& operator=(const CaptureWarnings&) = delete;
  std::vector<std::string> got;

 private:
  util::WarningSink before_;
};

int count_geoms(const mjModel* m, int type, int group) {
  int n = 0;
  for (int g = 0; g < m->ngeom; ++g) n += m->geom_type[g] == type && m->geom_group[g] == group;
  return n;
}

TEST(MujocoModelTest, BaxterIsDrawnFromItsMeshesAndCollidesWithItsCapsules) {
  const Model model = baxter();
  ASSERT_FALSE(model.visual_dir.empty()) << "data/baxter_meshes not found";
  CaptureWarnings warnings;
  const MjModelPtr m = compile_model(model);
  EXPECT_TRUE(warnings.got.empty()) << warnings.got.front();
  EXPECT_EQ(m->nmesh, 11);  // torso, pedestal, head, screen and 7 arm links (shared by both arms)
  EXPECT_EQ(count_geoms(m.get(), mjGEOM_MESH, kVisualGroup), 4 + 2 * 7);
  int capsules = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const bool collides = m->geom_contype[g] || m->geom_conaffinity[g];
    if (m->geom_group[g] == kVisualGroup) {
      EXPECT_FALSE(collides) << "visual geom " << g << " collides";
    }
    if (m->geom_type[g] == mjGEOM_CAPSULE || m->geom_type[g] == mjGEOM_SPHERE) {
      if (!collides) continue;  // a visual sphere
      ++capsules;
      EXPECT_EQ(m->geom_group[g], kHiddenGroup) << "capsule " << g << " is drawn over the meshes";
    }
  }
  std::size_t expected = model.body.size();
  for (const ArmChain& arm : model.arms)
    for (const Joint& j : arm.joints) expected += j.link_geometry.size();
  EXPECT_EQ(capsules, int(expected));
  // The floor under the pedestal's foot: the lowest point of the pedestal mesh.
  const int floor = mj_name2id(m.get(), mjOBJ_GEOM, "floor");
  ASSERT_GE(floor, 0);
  MjDataPtr d(mj_makeData(m.get()));
  mj_kinematics(m.get(), d.get());
  EXPECT_NEAR(d->geom_xpos[3 * floor + 2], -0.92, 0.03);
}

TEST(MujocoModelTest, CapsulesOnlyWhenAsked) {
  MjcfConfig cfg;
  cfg.visuals = false;
  const MjModelPtr m = compile_model(baxter(), cfg);
  EXPECT_EQ(m->nmesh, 0);
  for (int g = 0; g < m->ngeom; ++g) EXPECT_NE(m->geom_group[g], kHiddenGroup);
}

TEST(MujocoModelTest, MissingMeshFolderFallsBackToCapsulesWithOneWarning) {
  Model model = baxter();
  model.visual_dir = (std::filesystem::temp_directory_path() / "robodance-no-such-mesh-folder").string();
  CaptureWarnings warnings;
  const MjModelPtr m = compile_model(model);
  ASSERT_EQ(warnings.got.size(), 1u);
  EXPECT_NE(warnings.got[0].find("robodance-no-such-mesh-folder"), std::string::npos) << warnings.got[0];
  EXPECT_NE(warnings.got[0].find("capsules"), std::string::npos) << warnings.got[0];
  EXPECT_EQ(warnings.got[0].find('\n'), std::string::npos);
  EXPECT_EQ(m->nmesh, 0);
  for (int g = 0; g < m->ngeom; ++g) EXPECT_NE(m->geom_group[g], kVisualGroup) << "a visual without its meshes";
  EXPECT_EQ(count_geoms(m.get(), mjGEOM_CAPSULE, kHiddenGroup), 0);
  EXPECT_GT(count_geoms(m.get(), mjGEOM_CAPSULE, kCapsuleGroup), 20);
  // A second model says nothing more (one warning per process, not per backend).
  const MjModelPtr again = compile_model(model);
  EXPECT_EQ(warnings.got.size(), 1u);
}

TEST(MujocoModelTest, OneMissingMeshIsThatLinksCapsules) {
  Model model = baxter();
  ASSERT_FALSE(model.visual_dir.empty());
  test::TempDir dir;
  for (const auto& e : std::filesystem::directory_iterator(model.visual_dir))
    if (e.path().filename() != "W2.stl") std::filesystem::copy(e.path(), dir.path() / e.path().filename());
  model.visual_dir = dir.path().string();
  CaptureWarnings warnings;
  const MjModelPtr m = compile_model(model);
  ASSERT_EQ(warnings.got.size(), 1u);  // one file, both wrists
  EXPECT_NE(warnings.got[0].find("W2.stl"), std::string::npos) << warnings.got[0];
  EXPECT_NE(warnings.got[0].find("'wrist' drawn as capsules"), std::string::npos) << warnings.got[0];
  EXPECT_EQ(m->nmesh, 10);
  for (const char* wrist : {"left_w2", "right_w2", "left_w1"}) {
    const int b = mj_name2id(m.get(), mjOBJ_BODY, wrist);
    ASSERT_GE(b, 0);
    int shown = 0, visuals = 0;
    for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; ++g) {
      shown += m->geom_group[g] == kCapsuleGroup;
      visuals += m->geom_group[g] == kVisualGroup;
    }
    const bool w2 = std::string(wrist).ends_with("w2");
    EXPECT_EQ(shown > 0, w2) << wrist;      // the wrists' capsules are drawn, not the w1 link's
    EXPECT_EQ(visuals > 0, !w2) << wrist;   // nor the wrist's gripper box over them
  }
}

std::filesystem::path toy_urdf() {
  return std::filesystem::path(ROBODANCE_SOURCE_DIR) / "tests/fixtures/toy_robot/urdf/toy.urdf";
}
const UrdfArms kToyArms{"base", "left_hand", "right_hand"};

TEST(MujocoModelTest, UrdfRobotIsDrawnFromItsOwnVisuals) {
  CaptureWarnings warnings;
  const Model model = load_urdf(toy_urdf().string(), kToyArms);
  EXPECT_TRUE(warnings.got.empty()) << warnings.got.front();
  ASSERT_EQ(model.nq(), 6);
  EXPECT_EQ(model.body_visuals.size(), 4u);  // pedestal, torso, head and its screen
  const MjModelPtr m = compile_model(model);
  EXPECT_EQ(m->nmesh, 2);  // the pedestal, the upper arm (both arms)
  EXPECT_EQ(count_geoms(m.get(), mjGEOM_MESH, kVisualGroup), 3);
  EXPECT_EQ(count_geoms(m.get(), mjGEOM_CAPSULE, kCapsuleGroup), 0);  // every link has its looks
  // Upright, on the floor: the pedestal's foot (base frame z = 0) on it.
  MjDataPtr d(mj_makeData(m.get()));
  mj_kinematics(m.get(), d.get());
  EXPECT_NEAR(d->geom_xpos[3 * mj_name2id(m.get(), mjOBJ_GEOM, "floor") + 2], 0.0, 1e-3);
}

TEST(MujocoModelTest, ColladaMeshWithoutTwinIsAWarningAndThatLinksCapsules) {
  test::TempDir dir;
  std::filesystem::copy(toy_urdf().parent_path().parent_path(), dir.path(), std::filesystem::copy_options::recursive);
  const std::string urdf = dir.file("urdf/toy.urdf");
  std::string text;
  {
    std::ifstream in(urdf);
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  const std::string from = "../meshes/upper_arm.stl", to = "../meshes/upper_arm.dae";
  for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at)) text.replace(at, from.size(), to);
  std::ofstream(urdf) << text;
  std::ofstream(dir.file("meshes/upper_arm.dae")) << "<COLLADA/>\n";
  std::filesystem::remove(dir.file("meshes/upper_arm.stl"));
  CaptureWarnings warnings;
  const Model model = load_urdf(urdf, kToyArms);
  ASSERT_EQ(warnings.got.size(), 2u);  // one per arm
  EXPECT_NE(warnings.got[0].find("upper_arm.dae"), std::string::npos) << warnings.got[0];
  EXPECT_NE(warnings.got[0].find("capsules"), std::string::npos) << warnings.got[0];
  const MjModelPtr m = compile_model(model);
  EXPECT_EQ(m->nmesh, 1);  // the pedestal only
  EXPECT_EQ(count_geoms(m.get(), mjGEOM_CAPSULE, kCapsuleGroup), 2);  // the upper arms, drawn as capsules
}

TEST(MujocoModelTest, BadMjcfIsAnErrorNamingTheModel) {
  try {
    compile_mjcf("<mujoco><worldbody><geom type='capsule'/></wrongtag></mujoco>", "broken model");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken model: MuJoCo cannot load the model", 0), 0u) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

TEST(MujocoModelTest, UrdfWithAMissingMeshIsAnError) {
  test::TempDir dir;
  const std::string urdf = dir.file("robot.urdf");
  {
    std::ofstream out(urdf);
    out << "<robot name='r'><link name='base'><visual><geometry><mesh filename='nothing.stl'/></geometry></visual>"
           "</link></robot>";
  }
  EXPECT_THROW(compile_urdf(urdf, baxter()), Error);
}

}  // namespace
}  // namespace robodance::robot
