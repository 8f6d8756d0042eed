/// \file overlay.hpp
/// What the dance video draws over the robot at time t, as plain data (no
/// OpenGL): the tempo, the bar and beat, the pose now and the next one, the
/// beat flash and where the playhead of the bottom strip is. render_video()
/// and render_poster() draw exactly this, so it is what the tests check.
///
/// The bottom strip (the paper's Fig. 2 (d), moving): the music's envelope,
/// a tick on every beat (downbeats taller and coloured) and the playhead, over
/// a window of `window_s` seconds that scrolls with t (the playhead moves
/// right to the middle, stays there while the music scrolls under it, and
/// moves on to the right edge over the last half window); a track no longer
/// than the window, or window_s <= 0, is shown whole.
///
/// \example
///   const render::OverlayState o = render::overlay_at(clip, 12.3);
///   std::printf("%.0f BPM, bar %d beat %d, %s -> %s\n", o.bpm, o.bar, o.beat, o.pose.c_str(), o.next_pose.c_str());
#pragma once
#include <cstddef>
#include <string>

#include "robodance/dance/clip.hpp"
#include "robodance/units.hpp"

namespace robodance::render {

/// Default width of the strip's window [s].
inline constexpr Seconds kStripWindow_s = 8.0;

/// A beat's place in the bars: bar 1 beat 1 is the first downbeat (or, with
/// no downbeats, the first beat of the first move). {0, 0}: before it.
struct BarBeat {
  int bar = 0;
  int beat = 0;
};

/// Bar and beat of clip.beats_s[index]. Bars start on the clip's downbeats
/// when it has them (a downbeat counts on the beat nearest it, within a
/// quarter of a beat; beyond the last downbeat bars go on every `meter`
/// beats); otherwise every meter (or beats_per_move when the meter is
/// unknown) beats from the first move's first beat.
BarBeat bar_beat(const dance::MotionClip& clip, std::size_t index);

/// The beats per bar the clip is counted in (meter, else beats_per_move, at least 1).
int beats_per_bar(const dance::MotionClip& clip);

struct OverlayState {
  Bpm bpm = 0.0;              ///< the local tempo (dance::tempo_at), 0 when unknown
  int bar = 0, beat = 0;      ///< of the latest beat at or before t (BarBeat); 0, 0 before the first
  std::string pose;           ///< the pose shown at t ("" before the first move)
  std::string next_pose;      ///< the pose after it ("" when none follows)
  Seconds next_pose_s = 0.0;  ///< when next_pose starts
  int beats_to_next = 0;      ///< beats after t up to next_pose's start (its own included)
  double flash = 0.0;         ///< 1 on a beat, fading (exp, 90 ms) until the next; 0 before the first
  bool downbeat = false;      ///< the latest beat is beat 1 of its bar (a stronger flash)
  Seconds window_from_s = 0.0, window_to_s = 0.0;  ///< the strip's window
  double playhead = 0.0;      ///< x of t in the strip, 0 (left) .. 1 (right)
};

/// The clip's length: duration_s, else its motion's last sample, else its
/// last beat; at most the music's length when the clip has its envelope.
Seconds clip_length(const dance::MotionClip& clip);

/// What the overlay shows at t_s (the strip's window `window_s` wide).
OverlayState overlay_at(const dance::MotionClip& clip, Seconds t_s, Seconds window_s = kStripWindow_s);

/// Where the overlay draws, in a width x height frame, rows from the bottom:
/// the strip fills rows [0, strip_h); above it, a dark band 2 flash_h tall
/// flashes on each beat, rows [strip_h, strip_h + flash_h) on every beat, all
/// of it on a downbeat.
struct OverlayLayout {
  int strip_h = 0;
  int flash_h = 0;
};
OverlayLayout overlay_layout(int width, int height);

}  // namespace robodance::render
