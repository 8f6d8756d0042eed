/// \file clip.hpp
/// What a dance video shows, as data: the measured motion, the beat grid and
/// the poses over time. Rendering it needs MuJoCo (robodance/render/video.hpp);
/// making and reading a clip does not.
#pragma once
#include <string>
#include <vector>

#include "robodance/dance/choreography.hpp"
#include "robodance/robot/backend.hpp"
#include "robodance/units.hpp"

namespace robodance::dance {

/// What a video shows: the measured motion and the beat grid.
struct MotionClip {
  std::vector<robot::JointSample> motion;  ///< the backend's recorded trace, times increasing
  std::vector<Seconds> beats_s;            ///< every beat of the music
  struct Label {
    Seconds from_s = 0.0;                  ///< the pose is shown from here (a move's start)
    std::string pose;
  };
  std::vector<Label> poses;                ///< times increasing
  Bpm bpm = 0.0;
  int beats_per_move = 4;                  ///< the beat-of-the-move boxes
  Seconds duration_s = 0.0;                ///< 0: to the end of the motion
};

/// The clip of a danced choreography: its recorded trace, the beats of its
/// moves (each move's start, the beats between, evenly spaced, and its
/// deadline), each move's target pose from its start. Throws Error when the
/// choreography has no trace (use resimulate_clip, robodance/render/video.hpp).
MotionClip clip_from(const Choreography& c);

/// The clip of `c` without motion: its beats, poses, tempo and length, as
/// clip_from() makes them; resimulate_clip() adds the simulated motion.
MotionClip clip_moves(const Choreography& c);

/// The pose shown at t_s (the last label at or before t_s; "" before the first).
const std::string& pose_at(const MotionClip& clip, Seconds t_s);
/// The measured joints at t_s, linearly interpolated in the trace (held
/// before the first and after the last sample). Throws Error for an empty trace.
robot::JointVector joints_at(const MotionClip& clip, Seconds t_s);

}  // namespace robodance::dance
