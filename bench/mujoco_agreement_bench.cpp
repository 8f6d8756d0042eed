// How far the physics backend agrees with the kinematic one: the paper's
// reward (+2 both arms reach the pose in 4 beats, +1 one arm, -1 neither or a
// contact) of every transition between two different poses of baxter_poses()
// (21 x 20 = 420), at three tempos, on both backends; and the physics speed.
//   robodance_bench_mujoco_agreement [bpm ...]
#include <chrono>
#include <optional>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "robodance/error.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/robot_mujoco/mujoco_backend.hpp"

using namespace robodance;

namespace {

int paper_reward(const robot::MoveResult& r) {
  if (r.contact) return -1;
  const int reached = int(r.reached[0]) + int(r.reached[1]);
  return reached == 2 ? 2 : reached == 1 ? 1 : -1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> tempos;
  for (int i = 1; i < argc; ++i) tempos.push_back(std::atof(argv[i]));
  if (tempos.empty()) tempos = {80.0, 113.0, 150.0};

  const robot::Model model = robot::baxter();
  const robot::PoseSet poses = robot::baxter_poses();
  robot::KinematicBackend kin(model);
  robot::MujocoBackend sim(model);

  std::printf("reward agreement, kinematic vs mujoco, %d poses (%d transitions per tempo)\n", poses.size(),
              poses.size() * (poses.size() - 1));
  std::printf("%6s %6s %6s %8s %7s %9s %9s %9s %11s %10s %9s\n", "BPM", "moves", "gated", "executed", "agree",
              "agree_%", "kin_sum", "sim_sum", "sim_contact", "x_realtime", "x_rt_cpu");
  for (double bpm : tempos) {
    const double move_s = 4.0 * 60.0 / bpm;
    int gated = 0, executed = 0, agree = 0, contacts = 0, kin_sum = 0, sim_sum = 0, moves = 0;
    double sim_wall_s = 0.0, sim_cpu_s = 0.0, sim_time_s = 0.0, worst_q_gap = 0.0;
    std::vector<std::string> disagreements;
    for (int i = 0; i < poses.size(); ++i)
      for (int j = 0; j < poses.size(); ++j) {
        if (i == j) continue;
        ++moves;
        const robot::JointVector& qi = poses.poses[std::size_t(i)].q;
        const robot::JointVector& qj = poses.poses[std::size_t(j)].q;
        std::optional<robot::MoveCommand> gated_cmd;
        try {
          gated_cmd.emplace(robot::make_move_command(model, qi, qj, 0.0, move_s));
        } catch (const Error&) {
          ++gated;  // the gate refuses it for both backends alike
          continue;
        }
        const robot::MoveCommand& cmd = *gated_cmd;
        ++executed;
        kin.go_to(qi);
        sim.go_to(qi);
        const robot::MoveResult rk = kin.execute(cmd);
        const auto t0 = std::chrono::steady_clock::now();
        const std::clock_t c0 = std::clock();  // CPU time: the machine is shared, wall time overstates the cost
        const robot::MoveResult rs = sim.execute(cmd);
        sim_cpu_s += double(std::clock() - c0) / CLOCKS_PER_SEC;
        sim_wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        sim_time_s += move_s;
        const int a = paper_reward(rk), b = paper_reward(rs);
        kin_sum += a;
        sim_sum += b;
        contacts += rs.contact ? 1 : 0;
        worst_q_gap = std::max(worst_q_gap, (rk.q_end - rs.q_end).cwiseAbs().maxCoeff());
        if (a == b)
          ++agree;
        else if (disagreements.size() < 8)
          disagreements.push_back(poses.poses[std::size_t(i)].name + " -> " + poses.poses[std::size_t(j)].name +
                                  ": kinematic " + std::to_string(a) + ", mujoco " + std::to_string(b) +
                                  (rs.contact ? " (contact " + sim.last_contact() + ")" : ""));
      }
    std::printf("%6.0f %6d %6d %8d %7d %8.1f%% %9d %9d %11d %10.1f %9.1f\n", bpm, moves, gated, executed, agree,
                executed ? 100.0 * agree / executed : 100.0, kin_sum, sim_sum, contacts, sim_time_s / sim_wall_s,
                sim_time_s / sim_cpu_s);
    std::printf("       largest |q_end kinematic - q_end mujoco|: %.4f rad\n", worst_q_gap);
    for (const std::string& d : disagreements) std::printf("       differs: %s\n", d.c_str());
  }
  return 0;
}
