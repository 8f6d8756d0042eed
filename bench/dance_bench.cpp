// The dance benchmark: for beat grids at the paper's tempos (80, 113 BPM) and
// a fast one (180), and for the corpus's annotated tracks when ../shared is
// there, how much of Baxter's pose graph is reachable in 4 beats, what the
// learning earns and costs, and how the learned dances score.
//
//   robodance_bench_dance [--corpus DIR] [--seconds S] [--no-corpus]
//   (bench/dance.sh builds it and runs it from the checkout's root)
//
// Targets: a move of 3.0 s at 80 BPM and 2.12 s at 113 BPM (the paper's
// "3 seconds" and "2.1 seconds"); >= 95 % of the dance's moves at +2 at every
// tempo; 1000 moves of learning in < 50 ms.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "robodance/dance/choreography.hpp"
#include "robodance/learn/qlearning.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/kinematic_backend.hpp"

namespace fs = std::filesystem;
using namespace robodance;

namespace {

struct Track {
  std::string name;
  beat::Beats beats;
};

beat::Beats grid(double bpm, double seconds) {
  beat::Beats b;
  b.bpm = bpm;
  b.duration_s = seconds;
  for (double t = 0.5; t < seconds; t += 60.0 / bpm) b.times_s.push_back(t);
  return b;
}

std::vector<Track> corpus_tracks(const fs::path& dir) {
  std::vector<Track> out;
  if (!fs::is_directory(dir)) return out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".beats") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    Track t;
    t.name = f.stem().string();
    std::ifstream in(f);
    for (double x; in >> x;) t.beats.times_s.push_back(x);
    if (t.beats.times_s.size() < 6) continue;
    std::vector<double> ioi;
    for (std::size_t i = 1; i < t.beats.times_s.size(); ++i) ioi.push_back(t.beats.times_s[i] - t.beats.times_s[i - 1]);
    std::nth_element(ioi.begin(), ioi.begin() + long(ioi.size() / 2), ioi.end());
    const double period = ioi[ioi.size() / 2];
    t.beats.bpm = 60.0 / period;
    std::ifstream bpm_file(fs::path(f).replace_extension(".bpm"));
    if (double b = 0; bpm_file >> b && b > 0) t.beats.bpm = b;
    t.beats.duration_s = t.beats.times_s.back() + period;
    out.push_back(std::move(t));
  }
  return out;
}

/// Pairs whose move, alone from rest, reaches both arms within `window`.
int reachable_pairs(const robot::Model& m, const robot::PoseSet& poses, Seconds window, robot::PathMemo& memo,
                    double servo_hz, int* fit_count) {
  int reached = 0, fits = 0;
  robot::KinematicConfig kc;
  kc.servo.servo_hz = servo_hz;
  kc.servo.position_gain_per_s = std::min(kc.servo.position_gain_per_s, 0.5 * servo_hz);
  for (int s = 0; s < poses.size(); ++s)
    for (int a = 0; a < poses.size(); ++a) {
      if (a == s) continue;
      const auto& q0 = poses.poses[std::size_t(s)].q;
      const auto& q1 = poses.poses[std::size_t(a)].q;
      if (memo.check(q0, q1, robot::move_profiles(m, q0, q1, window))) continue;  // refused: not reachable
      fits += robot::fits_in(m, q0, q1, window);
      robot::KinematicBackend b(m, kc);
      b.go_to(q0);
      const auto r = b.execute(robot::make_move_command(m, q0, q1, 0.0, window, {}, memo));
      reached += r.reached[0] && r.reached[1];
    }
  if (fit_count) *fit_count = fits;
  return reached;
}

struct Timing {
  double cpu_ms = 0, wall_ms = 0;
};

template <class F>
Timing timed(F&& f) {
  const std::clock_t c0 = std::clock();
  const auto w0 = std::chrono::steady_clock::now();
  f();
  return {1e3 * double(std::clock() - c0) / CLOCKS_PER_SEC,
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count()};
}

struct Row {
  std::string name;
  double bpm = 0, move_s = 0;
  int reachable = 0, pairs = 0;
  double learn_mean = 0;
  Timing cold, warm;
  double greedy_plus2 = 0, varied_plus2 = 0;
  int greedy_poses = 0, varied_poses = 0;
  double greedy_per_min = 0, varied_per_min = 0;
  int moves = 0;
};

Row run(const std::string& name, const beat::Beats& beats, const robot::Model& m, const robot::PoseSet& poses,
        robot::PathMemo& memo, bool pairs) {
  Row row;
  row.name = name;
  row.bpm = beats.bpm;
  // Learning per track: the beat period of its tight windows (learning_beat_period).
  const Seconds period = dance::learning_beat_period(beats);
  row.move_s = 4 * period;
  row.pairs = poses.size() * (poses.size() - 1);
  if (pairs) row.reachable = reachable_pairs(m, poses, row.move_s, memo, 100.0, nullptr);
  learn::LearningResult learned;
  // Cold: a fresh path memo, so the learning pays for its path checks; warm:
  // the same learning with the checks remembered (a second track of this pose
  // set). Each the best of kRuns, the usual guard against a busy machine.
  constexpr int kRuns = 5;
  const auto best = [](Timing a, Timing b) { return Timing{std::min(a.cpu_ms, b.cpu_ms), std::min(a.wall_ms, b.wall_ms)}; };
  row.cold = row.warm = Timing{1e300, 1e300};
  for (int run = 0; run < kRuns; ++run) {
    robot::PathMemo fresh(m);
    robot::KinematicBackend b(m);
    row.cold = best(row.cold, timed([&] { learned = learn::learn(b, poses, period, {}, {}, &fresh); }));
  }
  {
    robot::KinematicBackend b(m);
    learn::learn(b, poses, period, {}, {}, &memo);  // fill the shared memo
  }
  for (int run = 0; run < kRuns; ++run) {
    robot::KinematicBackend b2(m);
    row.warm = best(row.warm, timed([&] { learned = learn::learn(b2, poses, period, {}, {}, &memo); }));
  }
  row.learn_mean = learned.mean_reward();
  for (dance::Policy p : {dance::Policy::greedy, dance::Policy::varied}) {
    dance::ChoreographyConfig cfg;
    cfg.policy = p;
    cfg.record_hz = 0.0;
    robot::KinematicBackend b(m);
    const dance::Choreography c = dance::choreograph(b, poses, learned.table, beats, cfg);
    row.moves = int(c.moves.size());
    (p == dance::Policy::greedy ? row.greedy_plus2 : row.varied_plus2) = c.fraction_with_reward(2.0);
    (p == dance::Policy::greedy ? row.greedy_poses : row.varied_poses) = c.distinct_poses();
    (p == dance::Policy::greedy ? row.greedy_per_min : row.varied_per_min) = c.distinct_poses_per_minute();
  }
  return row;
}

void print_header() {
  std::printf("%-22s %6s %7s %11s %7s %17s %17s %22s %22s\n", "track", "bpm", "move_s", "reach4beats", "learn_r",
              "learn_ms cold/warm", "(cpu cold/warm)", "greedy +2 poses(/min)", "varied +2 poses(/min)");
}

void print(const Row& r) {
  char reach[32] = "-";
  if (r.reachable > 0) std::snprintf(reach, sizeof reach, "%d/%d %3.0f%%", r.reachable, r.pairs, 100.0 * r.reachable / r.pairs);
  std::printf("%-22s %6.1f %7.3f %11s %7.3f %8.1f /%7.1f %8.1f /%7.1f %8.1f%% %3d (%4.1f) %8.1f%% %3d (%4.1f)\n",
              r.name.c_str(), r.bpm, r.move_s, reach, r.learn_mean, r.cold.wall_ms, r.warm.wall_ms, r.cold.cpu_ms,
              r.warm.cpu_ms, 100 * r.greedy_plus2, r.greedy_poses, r.greedy_per_min, 100 * r.varied_plus2, r.varied_poses,
              r.varied_per_min);
}

}  // namespace

int main(int argc, char** argv) {
  fs::path corpus = fs::path("..") / "shared" / "corpus" / "synth";  // from the checkout's root; bench/dance.sh passes it
  double seconds = 120.0;
  bool use_corpus = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--corpus") && i + 1 < argc) corpus = argv[++i];
    else if (!std::strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-corpus")) use_corpus = false;
    else {
      std::fprintf(stderr, "usage: %s [--corpus DIR] [--seconds S] [--no-corpus]\n", argv[0]);
      return 2;
    }
  }
  try {
    const robot::Model m = robot::baxter();
    const robot::PoseSet poses = robot::baxter_poses();
    robot::PathMemo memo(m);
    std::printf("Baxter, %d poses (%d transitions), kinematic backend; synthetic grids of %.0f s.\n", poses.size(),
                poses.size() * (poses.size() - 1), seconds);
    std::printf("reach4beats: transitions whose move, alone from rest, has both arms on the pose at the 4th beat\n"
                "(collision-refused ones count as unreachable). learn_r: mean reward of the 1000 learning moves.\n"
                "learn_ms: wall and CPU time of 1000 moves (best of 5); cold = with its path checks, warm = checks remembered.\n\n");
    print_header();
    std::vector<Row> rows;
    for (double bpm : {80.0, 113.0, 180.0}) {
      rows.push_back(run("grid", grid(bpm, seconds), m, poses, memo, true));
      print(rows.back());
    }
    std::printf("\nservo rate: reach4beats at 1 kHz vs the default 100 Hz:");
    for (double bpm : {80.0, 113.0, 180.0}) {
      const Seconds w = 4 * 60.0 / bpm;
      std::printf("  %.0f BPM %d vs %d;", bpm, reachable_pairs(m, poses, w, memo, 1000.0, nullptr),
                  reachable_pairs(m, poses, w, memo, 100.0, nullptr));
    }
    std::printf("\n");
    if (use_corpus) {
      const std::vector<Track> tracks = corpus_tracks(corpus);
      if (tracks.empty()) {
        std::printf("\n(corpus %s absent: skipped)\n", corpus.string().c_str());
      } else {
        std::printf("\ncorpus %s (annotated beats, %zu tracks):\n", corpus.string().c_str(), tracks.size());
        print_header();
        double worst_varied = 1.0, worst_greedy = 1.0;
        for (const Track& t : tracks) {
          const Row r = run(t.name, t.beats, m, poses, memo, false);
          worst_greedy = std::min(worst_greedy, r.greedy_plus2);
          worst_varied = std::min(worst_varied, r.varied_plus2);
          print(r);
        }
        std::printf("worst +2 fraction over the corpus: greedy %.1f%%, varied %.1f%%\n", 100 * worst_greedy,
                    100 * worst_varied);
      }
    }
    // The target holds for a learning that pays for its own path checks
    // (cold), in elapsed time: its second thread checks the pose graph's paths
    // (QLearningConfig::prefetch_paths), so CPU time is the larger figure.
    double worst_cold = 0, worst_warm = 0, worst_cold_cpu = 0;
    for (const Row& r : rows) {
      worst_cold = std::max(worst_cold, r.cold.wall_ms);
      worst_warm = std::max(worst_warm, r.warm.wall_ms);
      worst_cold_cpu = std::max(worst_cold_cpu, r.cold.cpu_ms);
    }
    std::printf("\ntargets: move 3.0 s at 80 BPM (%.3f), 2.12 s at 113 BPM (%.3f); >= 95%% +2 (greedy min %.1f%%, varied "
                "min %.1f%%); learning < 50 ms (elapsed max: cold %.1f ms, warm %.1f ms; cold CPU %.1f ms)\n",
                rows[0].move_s, rows[1].move_s,
                100 * std::min({rows[0].greedy_plus2, rows[1].greedy_plus2, rows[2].greedy_plus2}),
                100 * std::min({rows[0].varied_plus2, rows[1].varied_plus2, rows[2].varied_plus2}), worst_cold, worst_warm,
                worst_cold_cpu);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robodance_bench_dance: %s\n", e.what());
    return 1;
  }
  return 0;
}
