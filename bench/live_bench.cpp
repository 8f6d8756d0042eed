// The live session measured: beat accuracy of the causal live beats against
// the offline paper method and aubio, the time to lock again after a tempo
// change, how far ahead beats and moves are known, the cost of learning a
// tempo band, and CPU at real speed.
//
//   robodance_bench_live [--learned] [--aubio] [--realtime FILE] [--precompute] FILE...
//     --learned   the live learned tracker (causal network + DBN filter, as
//                 `robodance live` runs it); the offline column is
//                 then `--method learned` too
//     FILE        audio with FILE's stem + ".beats" beside it (one time a line)
//     --aubio     also score `aubio beat FILE`
//     --realtime  play FILE (or "synth": a synthesised step track) at real speed,
//                 dancing, for the CPU and wall-clock latency
//     --precompute  time learning every tempo band up front
//     --consistent N, --step N  the live tracker's consistent_frames and step
//                 (DaviesConfig; the offline column keeps the paper's)
//   With no FILE, synthesises a steady, a step and a ramp track (known beats).
//
// Definitions (printed with the table):
//   F        mir_eval's beat F-measure: +-70 ms, one match per beat, beats
//            before 5 s of both lists ignored (mir_eval.beat.trim_beats)
//   relock   from a tempo change to the first true beat that starts 4
//            consecutive true beats each matched within 70 ms, one estimated
//            beat per true beat (double time does not count); the change is
//            the step beat (stepchange) or the moment the tempo has moved 4 %
//            from its start (ramps); inf when never locked after it.
//            rl_any: the same allowing extra beats (double time counts, as
//            mir_eval's "any metric level")
//   F_live   the live beats within the stream; F_all also counts the beats
//            predicted past its end (the music stopped; a live listener got them)
//   lead     beat time - stream time when the beat was reported (> 0: ahead)
//   move lead  move start - stream time when it was scheduled
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/audio/live_input.hpp"
#include "robodance/audio/synth.hpp"
#include "robodance/beat/beats.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/poses.hpp"

namespace {

using namespace robodance;
using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTol = 0.07;

std::vector<double> trimmed(const std::vector<double>& v) {
  std::vector<double> out;
  for (double t : v)
    if (t >= 5.0) out.push_back(t);
  return out;
}

// One-to-one matches within kTol (greedy on sorted lists: exact for beats
// farther apart than 2 kTol, as beats are).
int matches(const std::vector<double>& ref, const std::vector<double>& est) {
  int m = 0;
  std::size_t j = 0;
  for (double r : ref) {
    while (j < est.size() && est[j] < r - kTol) ++j;
    if (j < est.size() && std::abs(est[j] - r) <= kTol) {
      ++m;
      ++j;
    }
  }
  return m;
}

double f_measure(const std::vector<double>& ref_all, const std::vector<double>& est_all) {
  const auto ref = trimmed(ref_all), est = trimmed(est_all);
  if (ref.empty() || est.empty()) return 0.0;
  const double m = matches(ref, est);
  const double p = m / est.size(), r = m / ref.size();
  return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
}

bool matched(double r, const std::vector<double>& est) {
  auto it = std::lower_bound(est.begin(), est.end(), r - kTol);
  return it != est.end() && *it <= r + kTol;
}

int estimated_in(double a, double b, const std::vector<double>& est) {
  return int(std::lower_bound(est.begin(), est.end(), b) - std::lower_bound(est.begin(), est.end(), a));
}

// See the file comment.
double change_time(const std::vector<double>& ref) {
  if (ref.size() < 3) return -1.0;
  const double ioi0 = ref[1] - ref[0];
  for (std::size_t i = 1; i + 1 < ref.size(); ++i) {
    const double ioi = ref[i + 1] - ref[i];
    if (std::abs(ioi - ioi0) > 0.04 * ioi0) return ref[i];
  }
  return -1.0;  // steady
}

double relock_s(const std::vector<double>& ref, const std::vector<double>& est, double change_s, bool strict = true) {
  for (std::size_t i = 0; i + 4 <= ref.size(); ++i) {
    if (ref[i] < change_s - 1e-9) continue;
    bool ok = true;
    for (std::size_t k = i; k < i + 4 && ok; ++k) ok = matched(ref[k], est);
    if (ok && strict) ok = estimated_in(ref[i] - kTol, ref[i + 3] + kTol, est) == 4;
    if (ok) return ref[i] - change_s;
  }
  return kInf;
}

std::vector<double> read_times(const std::string& path) {
  std::ifstream in(path);
  std::vector<double> t;
  for (double x; in >> x;) {
    t.push_back(x);
    in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  return t;
}

std::vector<double> aubio_beats(const std::string& path) {
  const std::string cmd = "aubio beat '" + path + "' 2>/dev/null";
  std::FILE* p = popen(cmd.c_str(), "r");
  std::vector<double> t;
  if (!p) return t;
  double x;
  while (std::fscanf(p, "%lf", &x) == 1) t.push_back(x);
  pclose(p);
  return t;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
double minimum(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::min_element(v.begin(), v.end()); }

struct Collect : dance::LiveListener {
  std::vector<double> beats, lead, move_lead, learn_ms;
  std::vector<double> report_wall;  // steady-clock seconds when each beat was reported
  Clock::time_point wall0 = Clock::now();
  void on_beat(const dance::LiveBeat& b) override {
    beats.push_back(b.time_s);
    lead.push_back(b.time_s - b.known_at_s);
    report_wall.push_back(std::chrono::duration<double>(Clock::now() - wall0).count());
  }
  void on_move(const dance::LiveMove& m) override { move_lead.push_back(m.start_s - m.scheduled_at_s); }
  void on_learned(const dance::LiveLearned& l) override { learn_ms.push_back(l.took_ms); }
};

// The live path: the source (a file at `speed`, or a pipe-free push of
// samples) -> LiveSource::next() -> LiveSession (+ dancer).
struct LiveRun {
  Collect c;
  double wall_s = 0, process_cpu_s = 0, consumer_cpu_s = 0, audio_s = 0;
  std::vector<double> push_ms;  // wall time of each session.push (block processing)
  long overruns = 0;
};

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

dance::LiveSessionConfig g_session;  // --consistent / --step: the live tracker's settings
beat::Method g_offline = beat::Method::paper;  // the offline column: the live tracker's own method

// realtime: the dancer learns bands in the background (the live default);
// faster than real time it learns them when a move needs them, as it would
// have had the time to.
void run_live(audio::LiveSource& src, bool dance_on, LiveRun& r, Clock::time_point wall0, bool realtime = false) {
  dance::LiveSession session(g_session);
  std::unique_ptr<robot::KinematicBackend> robot;
  std::unique_ptr<dance::LiveDancer> dancer;
  if (dance_on) {
    robot = std::make_unique<robot::KinematicBackend>(robot::baxter());
    dance::LiveDanceConfig dc;
    dc.learn_in_background = realtime;
    dancer = std::make_unique<dance::LiveDancer>(*robot, robot::baxter_poses(), dc);
    session.set_dancer(dancer.get());
  }
  session.add_listener(&r.c);
  r.c.wall0 = wall0;
  const double cpu0 = process_cpu_s(), tcpu0 = thread_cpu_s();
  for (auto b = src.next(); !b.empty(); b = src.next()) {
    const auto t0 = Clock::now();
    session.push(b);
    r.push_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  session.finish();
  r.wall_s = std::chrono::duration<double>(Clock::now() - r.c.wall0).count();
  r.process_cpu_s = process_cpu_s() - cpu0;
  r.consumer_cpu_s = thread_cpu_s() - tcpu0;
  r.audio_s = session.time_s();
  r.overruns = long(src.stats().overruns);
}

struct Track {
  std::string name, path;  // path empty: synthesised into samples
  std::vector<float> samples;
  std::vector<double> truth;
};

std::vector<Track> synthetic_tracks(const std::string& dir) {
  std::vector<Track> out;
  auto add = [&](const std::string& name, const audio::SynthConfig& cfg) {
    const auto t = audio::synth_track(cfg);
    const std::string path = dir + "/" + name + ".wav";
    audio::write_wav(path, t.samples, t.sample_rate, 1);
    out.push_back({name, path, {}, t.beats_s});
  };
  add("synth-steady-00", {.bpm = 120, .duration_s = 30, .seed = 1});
  add("stepchange-synth-00", {.bpm = 100, .duration_s = 30, .seed = 2, .step_bpm = 130, .step_s = 15});
  add("stepchange-synth-01", {.bpm = 120, .duration_s = 30, .seed = 3, .step_bpm = 90, .step_s = 15});
  add("accel-synth-00", {.bpm = 95, .duration_s = 30, .seed = 4, .bpm_end = 125});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool with_aubio = false, precompute = false;
  std::string realtime_file;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--aubio") with_aubio = true;
    else if (a == "--precompute") precompute = true;
    else if (a == "--learned") g_session.network = beat::BeatNetwork::load_default_causal(), g_offline = beat::Method::learned;
    else if (a == "--realtime" && i + 1 < argc) realtime_file = argv[++i];
    else if (a == "--consistent" && i + 1 < argc) g_session.tracker.consistent_frames = std::atoi(argv[++i]);
    else if (a == "--step" && i + 1 < argc) g_session.tracker.step = std::atoi(argv[++i]);
    else files.push_back(a);
  }
  try {
    std::vector<Track> tracks;
    std::filesystem::path tmp;
    if (files.empty()) {
      tmp = std::filesystem::temp_directory_path() / ("robodance-live-bench-" + std::to_string(::getpid()));
      std::filesystem::create_directories(tmp);
      tracks = synthetic_tracks(tmp.string());
    }
    for (const auto& f : files) {
      const auto stem = std::filesystem::path(f).replace_extension("").string();
      tracks.push_back({std::filesystem::path(f).stem().string(), f, {}, read_times(stem + ".beats")});
    }

    std::printf("%-22s %6s %6s %6s %6s %7s %7s %7s %7s %7s %9s %9s\n", "track", "F_live", "F_all", "F_off", "F_aub",
                "relock", "rl_any", "rl_off", "rl_aub", "x_real", "lead_med", "lead_min");
    std::vector<double> f_all, relock_any;
    std::vector<double> f_live, f_off, f_aub, relock_live, relock_off, relock_aub, leads, lead_mins, move_leads, learn;
    std::vector<double> push_all;
    for (const Track& t : tracks) {
      LiveRun r;
      {
        const auto wall0 = Clock::now();
        auto src = audio::open_file_at_speed(t.path, 0.0);  // as fast as it goes, never dropping
        run_live(*src, true, r, wall0);
      }
      beat::AnalyseConfig off_cfg;
      off_cfg.method = g_offline;
      const std::vector<double> off = beat::analyse_file(t.path, off_cfg).times_s;
      const std::vector<double> aub = with_aubio ? aubio_beats(t.path) : std::vector<double>{};
      std::vector<double> within;
      for (double b : r.c.beats)
        if (b < r.audio_s) within.push_back(b);
      const double fl = f_measure(t.truth, within), fall = f_measure(t.truth, r.c.beats), fo = f_measure(t.truth, off);
      f_all.push_back(fall);
      const double fa = with_aubio ? f_measure(t.truth, aub) : std::nan("");
      f_live.push_back(fl);
      f_off.push_back(fo);
      if (with_aubio) f_aub.push_back(fa);
      double rl = std::nan(""), rany = std::nan(""), ro = std::nan(""), ra = std::nan("");
      const bool changing = t.name.find("stepchange") != std::string::npos || t.name.find("accel") != std::string::npos;
      if (changing) {
        const double c = change_time(t.truth);
        if (c >= 0) {
          rl = relock_s(t.truth, r.c.beats, c);
          rany = relock_s(t.truth, r.c.beats, c, false);
          relock_any.push_back(rany);
          ro = relock_s(t.truth, off, c);
          relock_live.push_back(rl);
          relock_off.push_back(ro);
          if (with_aubio) {
            ra = relock_s(t.truth, aub, c);
            relock_aub.push_back(ra);
          }
        }
      }
      const double lm = median(r.c.lead), lmin = minimum(r.c.lead);
      leads.insert(leads.end(), r.c.lead.begin(), r.c.lead.end());
      lead_mins.push_back(lmin);
      move_leads.insert(move_leads.end(), r.c.move_lead.begin(), r.c.move_lead.end());
      learn.insert(learn.end(), r.c.learn_ms.begin(), r.c.learn_ms.end());
      push_all.insert(push_all.end(), r.push_ms.begin(), r.push_ms.end());
      std::printf("%-22s %6.3f %6.3f %6.3f %6.3f %7.2f %7.2f %7.2f %7.2f %7.0f %9.3f %9.3f\n", t.name.c_str(), fl, fall,
                  fo, fa, rl, rany, ro, ra, r.audio_s / r.wall_s, lm, lmin);
      std::fflush(stdout);
    }
    auto mean = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += x;
      return v.empty() ? std::nan("") : s / double(v.size());
    };
    const char* off_name = g_offline == beat::Method::learned ? "learned" : "paper";
    std::printf("\nsummary over %zu tracks (live tracker: %s)\n", tracks.size(), off_name);
    std::printf("  F-measure (mean)   live %.3f (all reported %.3f)   offline %s %.3f   aubio %.3f   |live - offline| %.3f\n",
                mean(f_live), mean(f_all), off_name, mean(f_off), mean(f_aub), std::abs(mean(f_live) - mean(f_off)));
    std::printf("  relock after a tempo change, median over %zu changes [s]   live %.2f (any metric level %.2f)   offline "
                "%s %.2f   aubio %.2f\n",
                relock_live.size(), median(relock_live), median(relock_any), off_name, median(relock_off),
                median(relock_aub));
    std::printf("  beat lead (beat time - stream time reported) [s]   median %.3f   min %.3f\n", median(leads),
                minimum(lead_mins));
    std::printf("  move lead (start - stream time scheduled) [s]      median %.3f   min %.3f   (%zu moves)\n",
                median(move_leads), minimum(move_leads), move_leads.size());
    std::vector<double> sorted = push_all;
    std::sort(sorted.begin(), sorted.end());
    if (!sorted.empty())
      std::printf("  block processing (session.push of one ~512-sample block) [ms]  median %.3f  p99 %.3f  max %.1f\n",
                  median(sorted), sorted[std::size_t(0.99 * double(sorted.size() - 1))], sorted.back());
    std::printf("  learning a tempo band on demand [ms]   median %.0f   max %.0f   (%zu bands)\n", median(learn),
                learn.empty() ? std::nan("") : *std::max_element(learn.begin(), learn.end()), learn.size());

    if (precompute) {
      robot::KinematicBackend robot(robot::baxter());
      dance::LiveDancer dancer(robot, robot::baxter_poses());
      const double ms = dancer.learn_all();
      std::printf("  learning every band up front (%d bands) [ms]  %.0f\n", dancer.bands_learned(), ms);
    }

    if (realtime_file == "synth") {
      if (tmp.empty()) {
        tmp = std::filesystem::temp_directory_path() / ("robodance-live-bench-" + std::to_string(::getpid()));
        std::filesystem::create_directories(tmp);
      }
      const auto t = audio::synth_track({.bpm = 100, .duration_s = 30, .seed = 9, .step_bpm = 130, .step_s = 15});
      realtime_file = (tmp / "realtime-step.wav").string();
      audio::write_wav(realtime_file, t.samples, t.sample_rate, 1);
    }
    if (!realtime_file.empty()) {
      LiveRun r;
      {
        const auto wall0 = Clock::now();  // the player's clock starts here
        auto src = audio::open_file_at_speed(realtime_file, 1.0);  // a simulated device
        run_live(*src, true, r, wall0, true);
      }
      // At real speed the audio of stream time t has reached the program at
      // wall time t (plus one block): report wall - t is the wall-clock
      // latency of a beat (< 0: reported before its audio arrived).
      std::vector<double> latency;
      for (std::size_t i = 0; i < r.c.beats.size(); ++i) latency.push_back(r.c.report_wall[i] - r.c.beats[i]);
      std::printf("\nreal speed: %s, %.1f s of audio in %.1f s, dancing on kinematic\n",
                  std::filesystem::path(realtime_file).filename().c_str(), r.audio_s, r.wall_s);
      std::printf("  CPU of one core: whole process %.2f %%   live session thread %.2f %%   overruns %ld\n",
                  100.0 * r.process_cpu_s / r.wall_s, 100.0 * r.consumer_cpu_s / r.wall_s, r.overruns);
      std::printf("  beat reported - its audio arrived (wall clock) [s]  median %.3f   max %.3f\n", median(latency),
                  latency.empty() ? std::nan("") : *std::max_element(latency.begin(), latency.end()));
      std::sort(r.push_ms.begin(), r.push_ms.end());
      if (!r.push_ms.empty())
        std::printf("  block processing [ms]  median %.3f  p99 %.3f  max %.1f   moves %zu (lead median %.3f s, min %.3f s)\n",
                    median(r.push_ms), r.push_ms[std::size_t(0.99 * double(r.push_ms.size() - 1))], r.push_ms.back(),
                    r.c.move_lead.size(), median(r.c.move_lead), minimum(r.c.move_lead));
    }
    if (!tmp.empty()) std::filesystem::remove_all(tmp);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "live_bench: %s\n", e.what());
    return 1;
  }
}
