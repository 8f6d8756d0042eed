#include <algorithm>
#include <cmath>
#include <cstring>

#include "image.hpp"
#include "robodance/error.hpp"
#include "robodance/render/video.hpp"

namespace robodance::dance {

void render_pose_sheet(const robot::MujocoBackend& sim, const robot::PoseSet& poses, const std::string& png_path,
                       const PoseSheetConfig& cfg) {
  const int n = poses.size();
  if (n == 0) throw Error(png_path, "no poses to draw");
  if (cfg.tile_width < 64 || cfg.tile_height < 64 || cfg.tile_width > 2048 || cfg.tile_height > 2048)
    throw Error(png_path, "pose sheet tiles must be within 64..2048 px");
  const int cols = cfg.columns > 0 ? cfg.columns : int(std::ceil(std::sqrt(double(n))));
  const int rows = (n + cols - 1) / cols;
  const int tw = cfg.tile_width, th = cfg.tile_height;
  const int label_h = std::max(18, th / 9), title_h = std::max(28, th / 6);
  render::RgbImage sheet{cols * tw, title_h + rows * (th + label_h), {}};
  sheet.rgb.assign(std::size_t(sheet.width) * std::size_t(sheet.height) * 3, 255);

  render::Offscreen off(sim.mj_model(), tw, th, cfg.gl);
  std::vector<robot::JointVector> qs;
  for (const robot::Pose& p : poses.poses) qs.push_back(p.q);
  const render::CameraPose cam = render::framing_camera(sim, qs, double(tw) / th);
  std::vector<double> qpos;
  std::vector<unsigned char> tile;
  std::vector<render::Caption> captions;
  captions.push_back({cfg.title.empty() ? std::to_string(n) + " poses" : cfg.title, sheet.width / 2.0,
                      title_h * 0.7, title_h * 0.55, true});
  for (int k = 0; k < n; ++k) {
    const robot::Pose& p = poses.poses[std::size_t(k)];
    if (p.q.size() != sim.model().nq()) throw Error(png_path, "pose '" + p.name + "' has the wrong joint count");
    render::set_arm_qpos(sim, p.q, qpos);
    off.draw_scene(qpos, cam);
    off.read_rgb(tile);
    const int x0 = (k % cols) * tw, y0 = title_h + (k / cols) * (th + label_h);
    for (int y = 0; y < th; ++y)
      std::memcpy(&sheet.rgb[(std::size_t(y0 + y) * std::size_t(sheet.width) + std::size_t(x0)) * 3],
                  &tile[std::size_t(y) * std::size_t(tw) * 3], std::size_t(tw) * 3);
    captions.push_back({std::to_string(k) + ": " + p.name, x0 + tw / 2.0, y0 + th + label_h * 0.72, label_h * 0.6,
                        false});
  }
  render::write_png(sheet, captions, png_path);
}

}  // namespace robodance::dance
