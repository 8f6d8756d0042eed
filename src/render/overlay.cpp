#include "robodance/render/overlay.hpp"

#include <algorithm>
#include <cmath>

namespace robodance::render {
namespace {

// A beat's flash fades with this time constant: gone before the next beat at 240 BPM.
constexpr double kFlashDecay_s = 0.09;
// A move's start counts on a beat this close to it (a live log's times
// went through JSON; a choreography's are the beats themselves).
constexpr Seconds kOnBeat_s = 0.05;

}  // namespace

int beats_per_bar(const dance::MotionClip& clip) {
  return clip.meter > 0 ? clip.meter : std::max(1, clip.beats_per_move);
}

BarBeat bar_beat(const dance::MotionClip& clip, std::size_t index) {
  const auto& b = clip.beats_s;
  if (index >= b.size()) return {};
  const long meter = beats_per_bar(clip);
  std::size_t first = 0;  // the beat of bar `bar0` beat 1
  long bar0 = 1;
  if (!clip.downbeats_s.empty()) {
    const Seconds period = index + 1 < b.size() ? b[index + 1] - b[index] : index > 0 ? b[index] - b[index - 1] : 0.5;
    const Seconds tol = 0.25 * period;
    const auto& d = clip.downbeats_s;
    const auto it = std::upper_bound(d.begin(), d.end(), b[index] + tol);
    if (it == d.begin()) return {};  // before the first bar
    bar0 = long(it - d.begin());
    first = std::size_t(std::lower_bound(b.begin(), b.end(), *std::prev(it) - tol) - b.begin());
  } else {
    const Seconds start = clip.poses.empty() ? b.front() : clip.poses.front().from_s;
    first = std::size_t(std::lower_bound(b.begin(), b.end(), start - kOnBeat_s) - b.begin());
  }
  if (index < first) return {};
  const long k = long(index - first);
  return {int(bar0 + k / meter), int(k % meter + 1)};
}

Seconds clip_length(const dance::MotionClip& clip) {
  const Seconds length = clip.duration_s > 0.0  ? clip.duration_s
                         : !clip.motion.empty() ? clip.motion.back().t_s
                         : clip.beats_s.empty() ? 0.0
                                                : clip.beats_s.back();
  // The video is muxed with -shortest: frames past the music would be drawn
  // for nothing (or, from a broken file, for hours).
  if (!clip.envelope.empty() && clip.envelope_hz > 0.0)
    return std::min(length, double(clip.envelope.size()) / clip.envelope_hz);
  return length;
}

OverlayState overlay_at(const dance::MotionClip& clip, Seconds t, Seconds window_s) {
  OverlayState o;
  o.bpm = dance::tempo_at(clip, t);
  const auto& b = clip.beats_s;
  const auto after = std::upper_bound(b.begin(), b.end(), t + 1e-9);
  if (after != b.begin()) {
    const auto last = std::size_t(after - b.begin()) - 1;
    const BarBeat bb = bar_beat(clip, last);
    o.bar = bb.bar;
    o.beat = bb.beat;
    o.downbeat = bb.beat == 1;
    o.flash = std::exp(-(t - b[last]) / kFlashDecay_s);
  }
  o.pose = dance::pose_at(clip, t);
  if (const dance::MotionClip::Label* next = dance::next_pose_after(clip, t)) {
    o.next_pose = next->pose;
    o.next_pose_s = next->from_s;
    o.beats_to_next = int(std::upper_bound(b.begin(), b.end(), next->from_s + kOnBeat_s) - after);
  }
  const Seconds length = clip_length(clip);
  if (window_s <= 0.0 || length <= window_s) {
    o.window_from_s = 0.0;
    o.window_to_s = length;
  } else {
    o.window_from_s = std::clamp(t - 0.5 * window_s, 0.0, length - window_s);
    o.window_to_s = o.window_from_s + window_s;
  }
  const Seconds span = o.window_to_s - o.window_from_s;
  o.playhead = span > 0.0 ? std::clamp((t - o.window_from_s) / span, 0.0, 1.0) : 0.0;
  return o;
}

OverlayLayout overlay_layout(int width, int height) {
  (void)width;
  OverlayLayout l;
  l.strip_h = std::max(16, height / 7);
  l.flash_h = std::max(3, height / 90);
  return l;
}

}  // namespace robodance::render
