// robodance poses: list and check a pose file (the states of the learner).
#include <cstdio>
#include <iostream>
#include <sstream>

#include "backends.hpp"
#include "common.hpp"
#include "video.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/collision.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::cli {

void register_pose_command(CLI::App& app) {
  static std::string file, sheet, gl = "auto";
  static RobotOptions robot_opts;
  auto* p = app.add_subcommand("poses",
                               "List and check a pose file (default: the shipped 21 Baxter poses): joint count, limits, "
                               "distinct poses, no collisions at the poses or along the paths between them");
  p->add_option("FILE", file, "Pose file (name: 14 angles in radians a line)");
  add_robot_options(p, robot_opts);
  auto* sheet_opt = p->add_option("--sheet", sheet, "Also draw every pose in a grid with its name to this PNG");
  add_gl_option(p, gl)->needs(sheet_opt);
  p->callback([] {
    // Before the URDF is loaded: the shipped poses are Baxter's.
    if (file.empty() && !robot_opts.urdf.empty()) throw UsageError("--urdf", "a robot from a URDF needs a pose file");
    check_outputs({file, robot_opts.urdf}, {sheet});
    const robot::Model model = make_model(robot_opts);
    const robot::PoseSet set = file.empty() ? robot::baxter_poses() : robot::load_poses(file, model);
    if (file.empty()) robot::validate_poses(set, model, "built-in poses");
    std::ostringstream out;
    out << (file.empty() ? std::string("built-in Baxter poses") : file) << ": " << set.size()
        << " poses, all within the joint limits, distinct and collision-free\n";
    char line[256];
    for (int i = 0; i < set.size(); ++i) {
      std::snprintf(line, sizeof line, "%3d  %-20s", i, set.poses[i].name.c_str());
      out << line;
      for (int j = 0; j < set.poses[i].q.size(); ++j) {
        std::snprintf(line, sizeof line, " %6.3f", set.poses[i].q[j]);
        out << line;
      }
      out << "\n";
    }
    // What the learner will meet: which moves are safe, which fit in 4 beats.
    int free_paths = 0, total = 0;
    const double tempi[] = {80.0, 113.0, 180.0};
    int fits[3] = {0, 0, 0};
    for (int a = 0; a < set.size(); ++a)
      for (int b = 0; b < set.size(); ++b) {
        if (a == b) continue;
        ++total;
        const auto& qa = set.poses[a].q;
        const auto& qb = set.poses[b].q;
        if (robot::find_path_collision(model, qa, qb)) continue;
        ++free_paths;
        for (int k = 0; k < 3; ++k)
          if (robot::fits_in(model, qa, qb, 4.0 * 60.0 / tempi[k])) ++fits[k];
      }
    out << free_paths << "/" << total << " transitions have a collision-free path; fit in 4 beats:";
    for (int k = 0; k < 3; ++k) out << " " << fits[k] << " at " << tempi[k] << " BPM" << (k < 2 ? "," : "\n");
    emit("", out.str());
    if (!sheet.empty()) render_sheet(set, sheet, gl);
  });
}

}  // namespace robodance::cli
