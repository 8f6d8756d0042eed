#include <algorithm>
#include <cmath>
#include <numbers>

#include "image.hpp"
#include "offscreen.hpp"

namespace robodance::render {

namespace {

// Grows [lo, hi] by geom g as posed in d: a mesh by its vertices, a
// primitive by its shape (MuJoCo 2.2 keeps no geom boxes).
void grow_by_geom(const mjModel* m, const mjData* d, int g, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->geom_xmat + 9 * g);
  const Eigen::Vector3d x(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
  const double* s = m->geom_size + 3 * g;
  Eigen::Vector3d half;
  switch (m->geom_type[g]) {
    case mjGEOM_MESH: {
      const int id = m->geom_dataid[g];
      for (int v = m->mesh_vertadr[id]; v < m->mesh_vertadr[id] + m->mesh_vertnum[id]; ++v) {
        const float* p = m->mesh_vert + 3 * v;
        const Eigen::Vector3d w = x + R * Eigen::Vector3d(p[0], p[1], p[2]);
        lo = lo.cwiseMin(w);
        hi = hi.cwiseMax(w);
      }
      return;
    }
    case mjGEOM_BOX: half = R.cwiseAbs() * Eigen::Vector3d(s[0], s[1], s[2]); break;
    case mjGEOM_CAPSULE: half = R.col(2).cwiseAbs() * s[1] + Eigen::Vector3d::Constant(s[0]); break;
    case mjGEOM_CYLINDER: half = R.col(2).cwiseAbs() * s[1] + Eigen::Vector3d::Constant(s[0]); break;
    case mjGEOM_SPHERE: half = Eigen::Vector3d::Constant(s[0]); break;
    case mjGEOM_PLANE: return;  // the floor
    default: half = Eigen::Vector3d::Constant(m->geom_rbound[g]); break;
  }
  lo = lo.cwiseMin(x - half);
  hi = hi.cwiseMax(x + half);
}

}  // namespace

CameraPose framing_camera(const robot::MujocoBackend& sim, const std::vector<robot::JointVector>& configurations,
                          double aspect) {
  const mjModel* m = sim.mj_model();
  robot::MjDataPtr d(mj_makeData(m));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  // What the renderer draws: the robot's groups (capsules shown, visuals), not the floor.
  auto drawn = [m](int g) {
    return m->geom_group[g] == robot::kCapsuleGroup || m->geom_group[g] == robot::kVisualGroup;
  };
  std::vector<double> qpos;
  bool fixed_done = false;
  for (const robot::JointVector& q : configurations) {
    if (q.size() != sim.model().nq()) continue;
    set_arm_qpos(sim, q, qpos);
    std::copy(qpos.begin(), qpos.end(), d->qpos);
    mj_kinematics(m, d.get());
    for (int g = 0; g < m->ngeom; ++g) {
      const bool fixed = m->body_weldid[m->geom_bodyid[g]] == 0;  // welded to the world: the same every time
      if (drawn(g) && (!fixed || !fixed_done)) grow_by_geom(m, d.get(), g, lo, hi);
    }
    fixed_done = true;
  }
  if (!(lo.x() <= hi.x())) {  // nothing drawn: the old default view
    lo = Eigen::Vector3d(-0.5, -0.8, -0.9);
    hi = Eigen::Vector3d(1.0, 0.8, 0.9);
  }
  CameraPose cam;
  const Eigen::Vector3d centre = 0.5 * (lo + hi), size = hi - lo;
  for (int k = 0; k < 3; ++k) cam.lookat[k] = centre[k];
  const double az = cam.azimuth_deg * std::numbers::pi / 180.0;
  const double el = std::abs(cam.elevation_deg) * std::numbers::pi / 180.0;
  // The box seen from the camera: its width across the view, its height
  // (tilted by the elevation), and its depth, which brings the near face closer.
  const double width = std::abs(size.x() * std::sin(az)) + std::abs(size.y() * std::cos(az));
  const double depth = std::abs(size.x() * std::cos(az)) + std::abs(size.y() * std::sin(az));
  const double height = size.z() * std::cos(el) + depth * std::sin(el);
  const double tan_half = std::tan(45.0 / 2.0 * std::numbers::pi / 180.0);  // MuJoCo's default fovy
  const double fit = std::max(0.5 * height / tan_half, 0.5 * width / (tan_half * std::max(aspect, 0.1)));
  const double margin = 1.04;
  cam.distance_m = margin * fit + 0.3 * depth;
  return cam;
}

}  // namespace robodance::render
