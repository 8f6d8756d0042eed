#include "robodance/dance/clip.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"
#include "robodance/util/check.hpp"

namespace robodance::dance {

MotionClip clip_moves(const Choreography& c) {
  MotionClip clip;
  clip.source = c.source;
  clip.bpm = c.bpm;
  clip.beats_per_move = std::max(1, c.beats_per_move);
  clip.duration_s = c.duration_s;
  for (const DanceMove& m : c.moves) {
    clip.poses.push_back({m.start_s, m.to_name});
    if (m.end_s > m.start_s) clip.tempo.push_back({m.start_s, 60.0 * clip.beats_per_move / (m.end_s - m.start_s)});
    for (int k = 0; k < clip.beats_per_move; ++k)
      clip.beats_s.push_back(m.start_s + (m.end_s - m.start_s) * k / clip.beats_per_move);
  }
  if (!c.moves.empty()) clip.beats_s.push_back(c.moves.back().end_s);
  std::sort(clip.beats_s.begin(), clip.beats_s.end());
  clip.beats_s.erase(std::unique(clip.beats_s.begin(), clip.beats_s.end(),
                                 [](Seconds a, Seconds b) { return std::abs(a - b) < 1e-6; }),
                     clip.beats_s.end());
  return clip;
}

MotionClip clip_from(const Choreography& c) {
  if (c.trace.empty()) throw Error("video", "the choreography has no recorded trace (re-simulate it)");
  MotionClip clip = clip_moves(c);
  clip.motion = c.trace;
  return clip;
}

std::string motion_name(const std::string& source) { return source.empty() ? std::string("video") : source; }

const std::string& pose_at(const MotionClip& clip, Seconds t_s) {
  static const std::string kNone;
  const auto it = std::upper_bound(clip.poses.begin(), clip.poses.end(), t_s,
                                   [](Seconds t, const MotionClip::Label& l) { return t < l.from_s; });
  return it == clip.poses.begin() ? kNone : std::prev(it)->pose;
}

const MotionClip::Label* next_pose_after(const MotionClip& clip, Seconds t_s) {
  const auto it = std::upper_bound(clip.poses.begin(), clip.poses.end(), t_s,
                                   [](Seconds t, const MotionClip::Label& l) { return t < l.from_s; });
  return it == clip.poses.end() ? nullptr : &*it;
}

Bpm tempo_at(const MotionClip& clip, Seconds t_s) {
  const auto& c = clip.tempo;
  if (c.empty()) return clip.bpm;
  const auto it = std::upper_bound(c.begin(), c.end(), t_s,
                                   [](Seconds t, const beat::TempoPoint& p) { return t < p.time_s; });
  return it == c.begin() ? c.front().bpm : std::prev(it)->bpm;
}

void add_bars(MotionClip& clip, const beat::Beats& beats) {
  clip.meter = beats.meter;
  clip.downbeats_s = beats.downbeats_s;
  if (!beats.tempo_curve.empty()) clip.tempo = beats.tempo_curve;
}

std::vector<float> audio_envelope(const std::string& path, double rate_hz) {
  util::require(rate_hz > 0.0, path, "the envelope rate", "> 0 Hz", rate_hz);
  // 8 kHz is plenty for a loudness envelope and keeps the decoding cheap.
  audio::StreamConfig sc;
  sc.sample_rate = 8000;
  audio::MonoStream in(path, sc);
  const double per_bin = sc.sample_rate / rate_hz;
  std::vector<float> env;
  std::int64_t n = 0;
  for (auto block = in.next(); !block.empty(); block = in.next()) {
    for (float x : block) {
      const auto bin = std::size_t(double(n++) / per_bin);
      if (bin >= env.size()) env.resize(bin + 1, 0.0f);
      env[bin] = std::max(env[bin], std::abs(x));
    }
  }
  const float peak = env.empty() ? 0.0f : *std::max_element(env.begin(), env.end());
  if (peak > 0.0f)
    for (float& e : env) e /= peak;
  return env;
}

void check_motion(const MotionClip& clip, const robot::Model& model) {
  const std::string source = motion_name(clip.source);
  for (const robot::JointSample& s : clip.motion) {
    bool ok = s.q.size() == model.nq();
    for (int i = 0; ok && i < model.nq(); ++i) {
      const robot::JointLimits& l = model.limits(i);
      ok = s.q[i] >= l.lower - kMotionLimitSlack_rad && s.q[i] <= l.upper + kMotionLimitSlack_rad;  // false for NaN
    }
    if (ok) continue;  // only a bad sample pays for the message
    char at[64];
    std::snprintf(at, sizeof at, ": the motion at %.3f s", s.t_s);
    model.check_within_limits(s.q, source + at + " (the " + model.name + " model)", kMotionLimitSlack_rad);
  }
}

robot::JointVector joints_at(const MotionClip& clip, Seconds t_s) {
  const auto& m = clip.motion;
  if (m.empty()) throw Error("video", "the clip has no recorded motion");
  if (t_s <= m.front().t_s) return m.front().q;
  if (t_s >= m.back().t_s) return m.back().q;
  const auto it = std::upper_bound(m.begin(), m.end(), t_s,
                                   [](Seconds t, const robot::JointSample& s) { return t < s.t_s; });
  const robot::JointSample& b = *it;
  const robot::JointSample& a = *std::prev(it);
  const double f = b.t_s > a.t_s ? (t_s - a.t_s) / (b.t_s - a.t_s) : 0.0;
  return (1.0 - f) * a.q + f * b.q;
}

}  // namespace robodance::dance
