/// \file export.hpp
/// What a dance leaves behind, every file written through a temp file and a
/// rename (util/atomic_file.hpp):
///  - the choreography, JSON:
///      {"bpm": 80.0, "beats_per_move": 4,
///       "moves": [{"start": 0.5, "end": 3.5, "from": "home", "to": "wave", "reward": 2}, ...],
///       "policy": "greedy", "poses": [...], "duration": 30.0, "backend": "kinematic",
///       "fraction_plus2": 1.0, "distinct_poses": 9}
///    times in seconds from the start of the track; read back by read_choreography()
///    (the video renderer's input);
///  - the joints' trajectory, CSV: header "time,left_s0,...,right_w2" (the
///    model's joint names), one row per sample of the backend's recorded trace
///    (100 Hz by default), times in seconds, angles in radians;
///  - the learning curve, CSV: "move,state,action,reward,moving_average".
#pragma once
#include <string>

#include "robodance/dance/choreography.hpp"
#include "robodance/learn/qlearning.hpp"

namespace robodance::dance {

void write_choreography(const Choreography& c, const std::string& path);
/// Reads a choreography JSON (moves, bpm, beats_per_move, and policy, poses,
/// duration and backend when present; the trace is not in the file). Throws
/// Error("PATH: problem") for a file that is not one: not JSON, a move
/// without its five fields, end before start, moves out of order.
Choreography read_choreography(const std::string& path);
/// read_choreography() of a file's text already in memory; `name` stands for the file in errors.
Choreography parse_choreography(const std::string& text, const std::string& name);

/// Throws Error when the choreography has no trace (recording was off).
void write_trajectory_csv(const Choreography& c, const std::string& path);

void write_learning_curve_csv(const learn::LearningResult& r, const std::string& path);

}  // namespace robodance::dance
