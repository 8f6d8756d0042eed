/// \file mujoco_model.hpp
/// The project's robot Model as a MuJoCo model (MuJoCo 2.2.2, which has no
/// model-editing API: the model is written as MJCF text and compiled by
/// mj_loadXML), or a user's URDF compiled by MuJoCo's own URDF reader.
///
/// The MJCF names every body after its joint ("left_s0" is the link that
/// joint moves), the fixed body capsules "body0_torso", "body1_torso", ...,
/// and the gripper points are sites "left_gripper" / "right_gripper".
/// Contact: arm against the other arm and arm against the body only (an arm's
/// own links never collide, as in collision.hpp); link/body pairs that touch
/// by construction (Model::body_exemptions) are excluded.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "robodance/robot/model.hpp"

struct mjModel_;
struct mjData_;

namespace robodance::robot {

struct MjcfConfig {
  Seconds timestep_s = 0.002;     ///< implicit integrator: stable with the wrist's small inertia
  double armature = 0.01;         ///< [kg m^2] reflected rotor inertia per joint (Baxter's SEAs and gears)
  double damping = 0.7;           ///< [N m s/rad] joint damping, as in the URDF
  double min_link_mass_kg = 0.05; ///< links without a mass get this, so every joint has inertia
  bool floor = true;              ///< a visual floor under the pedestal (never collides)
  /// Draw the Model's visuals (meshes, boxes: Joint::link_visuals, Model::body_visuals);
  /// false: the capsules only, as when the meshes are missing.
  bool visuals = true;
};

/// Geom groups (MuJoCo's renderer shows 0-2 by default, hides 3-5).
inline constexpr int kCapsuleGroup = 0;  ///< capsules of a link without (complete) visuals: shown
inline constexpr int kVisualGroup = 1;   ///< visual meshes and shapes: drawn, never collide
inline constexpr int kSceneryGroup = 2;  ///< the floor
inline constexpr int kHiddenGroup = 3;   ///< capsules a link's visuals stand for: collide, not drawn

/// MJCF text for `model` (the inertia of each link from its capsules, with
/// link_mass spread over them by volume). The capsules collide; the visuals
/// (cfg.visuals) are drawn in their stead: a mesh file that is missing is
/// left out with a one-line warning (util::warn, once per process) and its
/// link is drawn as its capsules (none of that link's visuals; the fixed body
/// of a model without body capsules keeps the visuals that were found). The floor sits under the body's capsules;
/// compile_model() moves it under everything drawn of the fixed body.
std::string make_mjcf(const Model& model, const MjcfConfig& cfg = {});

/// The scenery make_mjcf adds (also to a URDF's model): the <visual> and
/// <asset> sections (lighting quality, floor and sky textures), and the
/// worldbody's lights and, with `floor`, a visual floor at height floor_z [m].
std::string scenery_assets(const std::string& mesh_assets = "");
std::string scenery_bodies(double floor_z, bool floor);

/// Owning handles (MuJoCo's fixture.h style).
struct MjModelDeleter { void operator()(mjModel_* m) const; };
struct MjDataDeleter { void operator()(mjData_* d) const; };
using MjModelPtr = std::unique_ptr<mjModel_, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData_, MjDataDeleter>;

/// Compiles MJCF text (through a temp file). Throws Error("`what`: <MuJoCo's message>").
MjModelPtr compile_mjcf(const std::string& mjcf, const std::string& what);

/// Compiles `model` (make_mjcf + compile_mjcf) and puts the floor under the
/// lowest point drawn of the fixed body (the pedestal's foot) at the zero pose.
MjModelPtr compile_model(const Model& model, const MjcfConfig& cfg = {});

/// Compiles a URDF with MuJoCo's reader. Collada meshes are replaced by their
/// STL twins beside them (MuJoCo 2.2.2 reads STL, not DAE) and package://
/// paths are resolved against the URDF's package folder. The joints of
/// `model` (loaded from the same URDF) are found by name; joint armature,
/// damping, the timestep and the integrator are set as in MjcfConfig, and
/// the same contact rules as make_mjcf applied. Throws Error("PATH: ...").
MjModelPtr compile_urdf(const std::string& urdf_path, const Model& model, const MjcfConfig& cfg = {});

}  // namespace robodance::robot
