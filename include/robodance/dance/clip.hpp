/// \file clip.hpp
/// What a dance video shows, as data: the measured motion, the beat grid and
/// the poses over time. Rendering it needs MuJoCo (robodance/render/video.hpp);
/// making and reading a clip does not.
#pragma once
#include <string>
#include <vector>

#include "robodance/beat/beats.hpp"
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
  int beats_per_move = 4;                  ///< beats a move spans
  Seconds duration_s = 0.0;                ///< 0: to the end of the motion
  /// Local tempo, times increasing (each move's, or the tracker's curve);
  /// empty: `bpm` throughout. See tempo_at().
  std::vector<beat::TempoPoint> tempo;
  int meter = 0;                           ///< beats per bar; 0: unknown (bars of beats_per_move)
  /// Bar starts where the tracker found them; empty: bars are counted from
  /// the first move (which starts on a downbeat when the tracker knew one).
  std::vector<Seconds> downbeats_s;
  /// The music's loudness for the waveform strip: the peak |sample| over
  /// each 1 / envelope_hz from 0 s, scaled so the loudest is 1. Empty for a
  /// silent video (the strip then shows only the beats).
  std::vector<float> envelope;
  double envelope_hz = 0.0;
  /// The file the clip was read from ("" when danced here): errors about
  /// its motion name it.
  std::string source;
};

/// The clip of a danced choreography: its recorded trace, the beats of its
/// moves (each move's start, the beats between, evenly spaced, and its
/// deadline), each move's target pose from its start. Throws Error when the
/// choreography has no trace (use resimulate_clip, robodance/render/video.hpp).
MotionClip clip_from(const Choreography& c);

/// The clip of `c` without motion: its beats, poses, tempo and length, as
/// clip_from() makes them; resimulate_clip() adds the simulated motion.
MotionClip clip_moves(const Choreography& c);

/// The name errors about a clip's motion give: its source file (a
/// clip's or its choreography's `source`), or "video" when it was danced here.
std::string motion_name(const std::string& source);

/// The pose shown at t_s (the last label at or before t_s; "" before the first).
const std::string& pose_at(const MotionClip& clip, Seconds t_s);
/// The pose that follows the one shown at t_s (the first label after t_s),
/// or nullptr when none follows.
const MotionClip::Label* next_pose_after(const MotionClip& clip, Seconds t_s);
/// The tempo at t_s: the latest point of clip.tempo at or before t_s (the
/// first point before it), clip.bpm when the clip has no tempo points.
Bpm tempo_at(const MotionClip& clip, Seconds t_s);
/// The tracker's bars and local tempo into the clip: meter, downbeats and,
/// when `beats` has one, its tempo curve (instead of the moves' tempo).
void add_bars(MotionClip& clip, const beat::Beats& beats);
/// The envelope of an audio file for MotionClip::envelope: the peak |sample|
/// of its mono mix over each 1 / rate_hz, scaled so the loudest is 1 (all
/// zeros for silence). Streams the file (memory bounded by the result).
/// Throws Error("PATH: ...") as audio::MonoStream does.
std::vector<float> audio_envelope(const std::string& path, double rate_hz = 50.0);
/// Checks the clip's motion against the robot that draws it: every sample
/// has the model's joint count and angles within its limits (give or take
/// kMotionLimitSlack_rad). Throws Error("SOURCE: the motion at 3.25 s: ...").
void check_motion(const MotionClip& clip, const robot::Model& model);
/// How far past a joint limit a motion may go: a physics simulator's limits
/// are soft constraints its measured joints cross by a few mrad.
inline constexpr Radians kMotionLimitSlack_rad = 0.05;
/// The measured joints at t_s, linearly interpolated in the trace (held
/// before the first and after the last sample). Throws Error for an empty trace.
robot::JointVector joints_at(const MotionClip& clip, Seconds t_s);

}  // namespace robodance::dance
