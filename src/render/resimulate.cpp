#include <cstddef>
#include <iterator>
#include <string>

#include "robodance/error.hpp"
#include "robodance/learn/move.hpp"
#include "robodance/render/video.hpp"

namespace robodance::dance {

MotionClip resimulate_clip(robot::MujocoBackend& sim, const Choreography& c, const robot::PoseSet& poses,
                           int start_pose, double record_hz) {
  if (start_pose < 0 || start_pose >= poses.size()) throw Error("video", "start pose out of range");
  // A file's pose names meet the pose set only here: say which file and
  // move, before any physics is spent.
  for (std::size_t i = 0; i < c.moves.size(); ++i)
    for (const std::string* name : {&c.moves[i].from_name, &c.moves[i].to_name})
      if (poses.index_of(*name) < 0)
        throw Error(dance::motion_name(c.source) + ": move " + std::to_string(i),
                    "pose '" + *name + "' is not one of the " + std::to_string(poses.size()) +
                        " poses the video is danced with");
  MotionClip clip = clip_moves(c);
  sim.set_recording(record_hz);
  sim.go_to(poses.poses[std::size_t(start_pose)].q);
  const robot::CommandConfig gate;
  robot::PathMemo paths(sim.model(), gate.collision);
  for (const DanceMove& m : c.moves) {
    // The video ends with the track: a move starting after it is never shown.
    if (c.duration_s > 0.0 && m.start_s >= c.duration_s) break;
    const int to = poses.index_of(m.to_name);
    if (m.held || m.start_s < sim.now() - 1e-9) continue;
    // From where the physics left the arms the path may touch: the gate
    // refuses it and the arms hold, as the dance would.
    learn::MoveRecord rec = learn::play_move(sim, sim.observe(), poses.poses[std::size_t(to)].q, m.start_s,
                                             m.end_s - m.start_s, gate, paths);
    clip.motion.insert(clip.motion.end(), std::make_move_iterator(rec.result.trace.begin()),
                       std::make_move_iterator(rec.result.trace.end()));
  }
  if (clip.motion.empty()) clip.motion.push_back({0.0, sim.observe()});
  return clip;
}

}  // namespace robodance::dance
