// Tests for src/robot_mujoco/mjcf.cpp and compile.cpp: the MJCF is the Model.
#include "robodance/robot_mujoco/mujoco_model.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <fstream>
#include <numbers>

#include "robodance/error.hpp"
#include "robodance/robot/kinematics.hpp"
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
