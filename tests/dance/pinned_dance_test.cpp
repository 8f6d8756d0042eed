// Pins the learned Q tables and the dances of the shipped Baxter on the
// kinematic backend, bit for bit, so a refactor of the move step, the
// follower or the safety gate that changes what the robot does is caught.
// The hashes were recorded before the consolidation of issue 11; a change
// that is meant to alter behaviour must say so and record new ones.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "robodance/dance/choreography.hpp"
#include "robodance/learn/qlearning.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::dance {
namespace {

// FNV-1a over the bytes of what is fed in.
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void f64(double v) { bytes(&v, sizeof v); }
  void i64(long long v) { bytes(&v, sizeof v); }
};

beat::Beats grid(double bpm, double duration_s) {
  beat::Beats b;
  b.bpm = bpm;
  b.duration_s = duration_s;
  for (double t = 0.5; t < duration_s; t += 60.0 / bpm) b.times_s.push_back(t);
  return b;
}

struct Pinned {
  std::uint64_t table, dance;
};

Pinned run(double bpm, Policy policy) {
  const robot::Model model = robot::baxter();
  const robot::PoseSet poses = robot::baxter_poses();
  robot::KinematicBackend learner(model);
  learn::QLearningConfig lc;
  lc.seed = 1;
  const learn::LearningResult r = learn::learn(learner, poses, 60.0 / bpm, lc);
  Hash t;
  for (double v : r.table.values()) t.f64(v);
  for (double v : r.rewards) t.f64(v);

  robot::KinematicBackend dancer(model);
  ChoreographyConfig cc;
  cc.policy = policy;
  const Choreography c = choreograph(dancer, poses, r.table, grid(bpm, 30.0), cc);
  Hash d;
  for (const DanceMove& m : c.moves) {
    d.i64(m.from), d.i64(m.to), d.f64(m.reward), d.f64(m.start_s), d.f64(m.end_s), d.i64(m.held);
  }
  for (const robot::JointSample& s : c.trace) {
    d.f64(s.t_s);
    for (double q : s.q) d.f64(q);
  }
  return {t.h, d.h};
}

TEST(PinnedDance, SameSeedSameTableAndDanceAsBeforeTheConsolidation) {
  struct Case {
    double bpm;
    Policy policy;
    std::uint64_t table, dance;
  };
  const Case cases[] = {
      {80, Policy::greedy, 0x69f92e5471c2b44full, 0xb0c7921a78930badull},
      {113, Policy::varied, 0x56d02786c1723cefull, 0x2728514ce7240751ull},
  };
  for (const Case& c : cases) {
    const Pinned p = run(c.bpm, c.policy);
    EXPECT_EQ(p.table, c.table) << c.bpm << " BPM table: 0x" << std::hex << p.table;
    EXPECT_EQ(p.dance, c.dance) << c.bpm << " BPM " << to_string(c.policy) << " dance: 0x" << std::hex << p.dance;
  }
}

}  // namespace
}  // namespace robodance::dance
