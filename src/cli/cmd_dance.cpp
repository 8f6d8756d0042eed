// robodance learn | dance: the paper's second system on the command line.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "backends.hpp"
#include "common.hpp"
#include "video.hpp"
#include "robodance/audio/playback.hpp"
#include "robodance/beat/beats.hpp"
#include "robodance/dance/choreography.hpp"
#include "robodance/dance/export.hpp"
#include "robodance/dance/plot.hpp"
#include "robodance/error.hpp"
#include "robodance/util/warning.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/extension.hpp"
#include "robodance/learn/qlearning.hpp"
#include "robodance/learn/qtable.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/poses.hpp"
#ifdef ROBODANCE_HAVE_ROS
#include "robodance/robot_ros/ros_backend.hpp"
#endif

namespace robodance::cli {
namespace {

struct LearnOptions {
  std::string file;
  std::string method = "default";
  std::string poses_file;
  std::string backend = "kinematic";
  RobotOptions robot;
  learn::QLearningConfig q;
  std::string out, csv, curve_png, curve_csv;
};

struct DanceOptions {
  std::string file;
  std::string method = "default";
  std::string poses_file;
  std::string backend = "kinematic";
  RobotOptions robot;
  std::string q_file, save_q;
  std::string out, trajectory, policy = "varied";
  VideoOptions video;
  bool play = false;
  bool learn_on_robot = false;
  std::string audio_device;
  std::uint64_t seed = 1;
  learn::QLearningConfig q;
};

struct Track {
  beat::Beats beats;
  Seconds beat_period_s = 0;
};

Track beats_of(const std::string& file, const std::string& method) {
  beat::AnalyseConfig cfg;
  cfg.method = beat::parse_method(method);
  cfg.parallel = cores_to_spare(1);
  Track t{beat::analyse_file(file, cfg), 0.0};
  if (t.beats.silent || t.beats.times_s.size() < 5 || !(t.beats.bpm > 0))
    throw Error(file, "no detectable beats: nothing to dance to");
  // The paper learns at 60 / BPM; a track that drifts is learned at the period
  // of its fast part, so a move learned +2 still fits where the tempo runs fast.
  t.beat_period_s = dance::learning_beat_period(t.beats);
  return t;
}

// Before any work (the URDF is loaded first): the shipped poses are Baxter's.
void check_robot_usage(const std::string& poses_file, const RobotOptions& r) {
  if (poses_file.empty() && !r.urdf.empty())
    throw UsageError("--urdf", "a robot from a URDF needs its dance poses: --poses FILE");
}

robot::PoseSet poses_for(const robot::Model& model, const std::string& poses_file) {
  if (poses_file.empty()) return robot::baxter_poses();
  return load_dance_poses(poses_file, model);
}

learn::LearningResult run_learning(robot::Backend& backend, const robot::PoseSet& poses, const Track& track,
                                   const learn::QLearningConfig& cfg) {
  if (backend.real_time()) {
    // Real time on a real robot: a line every few moves with the time left,
    // terminal or not (the run takes most of an hour).
    const auto t0 = std::chrono::steady_clock::now();
    std::fprintf(stderr, "robodance: learning %d moves on the %s backend in real time\n", cfg.moves,
                 backend.name().c_str());
    return learn::learn(backend, poses, track.beat_period_s, cfg, [&](int done, int total) {
      if (done != 1 && done % 10 != 0 && done != total) return;  // the first at once: it is working
      const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::fprintf(stderr, "robodance: learning on the robot: %d/%d moves, %.0f min left\n", done, total,
                   spent / done * (total - done) / 60.0);
    });
  }
  Progress progress("learning", cfg.moves);
  auto result = learn::learn(backend, poses, track.beat_period_s, cfg, [&](int done, int total) {
    if (done % 20 == 0 || done == total) progress.update(done, "moves");
  });
  progress.finish();
  return result;
}

void add_common(CLI::App* c, std::string& file, std::string& method, std::string& poses, std::string& backend) {
  c->add_option("FILE", file, "Music file (- for standard input)")->required();
  c->add_option("--method", method, "Beat method")
      ->check(CLI::IsMember(beat::method_names()))
      ->capture_default_str();
  c->add_option("--poses", poses, "Pose file (default: the shipped 21 Baxter poses)");
  c->add_option("--backend", backend, "Robot: " + backend_names())->check(backend_check())->capture_default_str();
}

void add_learning(CLI::App* c, learn::QLearningConfig& q) {
  c->add_option("--moves", q.moves, "Moves of learning")->transform(int_range(1, 1000000))->capture_default_str();
  c->add_option("--seed", q.seed, "Random seed (the same seed gives the same table)")
      ->transform(seed_range(std::numeric_limits<std::uint64_t>::max()))
      ->capture_default_str();
  c->add_option("--alpha", q.alpha, "Learning rate")->check(real_range(0.0, 1.0, true))->capture_default_str();
  c->add_option("--gamma", q.gamma, "Discount factor")->check(real_range(0.0, 0.999))->capture_default_str();
  // Checked here, so the learner's own check (of its advanced_after) never
  // answers a value typed as --explore-after.
  c->add_option("--explore-after", q.advanced_after, "Moves of exploration (greedy with p=0.1) before p=0.7")
      ->transform(int_range(0, 1000000))
      ->capture_default_str();
}

// The options that say how to learn, which a dance with a given table (--q)
// would ignore.
constexpr const char* kLearningOptions[] = {"--moves", "--seed", "--alpha", "--gamma", "--explore-after"};

std::string summary(const learn::LearningResult& r, const Track& t) {
  int plus2 = 0;
  for (double x : r.rewards) plus2 += x >= 2.0;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "learned %zu moves at %.1f BPM (4 beats = %.2f s): mean reward %.2f, %d%% of moves +2, %d refused as unsafe\n",
                r.rewards.size(), t.beats.bpm, r.move_duration_s, r.mean_reward(),
                r.rewards.empty() ? 0 : int(100.0 * plus2 / r.rewards.size()), r.refused_moves);
  // The committee says whose beats the robot dances to: a user comparing
  // methods sees which one the vote went to.
  if (!t.beats.kept_tracker.empty()) return "beats of " + t.beats.kept_tracker + ", kept by the committee\n" + buf;
  return buf;
}

// Where an interrupted learning on the robot keeps its table when no
// --save-q was given: beside the choreography, dance.json -> dance.q.json.
std::string learned_table_path(const std::string& out) {
  std::filesystem::path p(out);
  if (util::has_extension(p.extension().string(), ".json")) p.replace_extension();
  return p.string() + ".q.json";
}

// 128 + SIGINT, the shell's status for a program ended by Ctrl-C.
constexpr int kInterruptedStatus = 130;

void run_learn(const LearnOptions& o) {
  check_robot_usage(o.poses_file, o.robot);
  check_outputs({o.file, o.poses_file, o.robot.urdf}, {o.out, o.csv, o.curve_png, o.curve_csv});
  auto backend = make_backend(o.backend, make_model(o.robot));
  const robot::PoseSet poses = poses_for(backend->model(), o.poses_file);
  const Track track = beats_of(o.file, o.method);
  const learn::LearningResult r = run_learning(*backend, poses, track, o.q);
  learn::save_qtable(r.table, o.out);
  if (!o.csv.empty()) learn::save_csv(r.table, o.csv);
  if (!o.curve_png.empty())
    dance::plot_learning_curve(o.curve_png, r.rewards, o.q.curve_window,
                               "Q-learning on " + std::filesystem::path(o.file).filename().string());
  if (!o.curve_csv.empty()) dance::write_learning_curve_csv(r, o.curve_csv);
  std::cout << summary(r, track);
  if (r.interrupted) {
    std::fprintf(stderr, "robodance: learning interrupted (Ctrl-C) after %zu of %d moves: %s holds the table learned so far\n",
                 r.rewards.size(), o.q.moves, o.out.c_str());
    throw ExitStatus{kInterruptedStatus};
  }
}

#ifdef ROBODANCE_HAVE_ROS
// --play: the dance on the track's clock. choreograph() homes the arms first
// (go_to, slowly, in silence); then the music starts and the backend's clock
// becomes the playback position, so a move stamped at beat time t (a track
// time) starts when the room hears t.
class PlayAlong final : public robot::Backend {
 public:
  PlayAlong(robot::Backend& ros, audio::Player& player) : ros_(ros), player_(player) {}
  std::string name() const override { return ros_.name(); }
  const robot::Model& model() const override { return ros_.model(); }
  robot::JointVector observe() override { return ros_.observe(); }
  void go_to(const robot::JointVector& q) override {
    ros_.go_to(q);
    player_.start();
    ros_.set_clock([this] { return player_.position_s(); });
  }
  robot::MoveResult execute(const robot::MoveCommand& cmd) override { return ros_.execute(cmd); }
  void stop() override {
    ros_.stop();
    player_.stop();
  }
  void set_recording(double hz) override { ros_.set_recording(hz); }
  bool real_time() const override { return true; }
  Seconds settle_s() const override { return ros_.settle_s(); }
  void set_clock(std::function<Seconds()> clock_s) override { ros_.set_clock(std::move(clock_s)); }

 private:
  robot::Backend& ros_;
  audio::Player& player_;
};
#endif

// The combinations CLI11's excludes() and needs() cannot say, refused
// before any work (a ROS backend connects, learning takes minutes).
void check_dance_usage(const DanceOptions& o) {
  check_robot_usage(o.poses_file, o.robot);
#ifdef ROBODANCE_HAVE_ROS
  // Learning on the real robot takes real time: 1000 moves is most of an hour.
  if (o.play && o.q_file.empty())
    throw UsageError("--play", "needs a learned table (--q q.json from 'robodance learn')");
  if (o.play && o.backend != "ros")
    throw UsageError("--play", "needs --backend ros: the '" + o.backend + "' backend dances faster than the music");
#else
  if (o.play) throw UsageError("--play", "needs --backend ros, which this build does not have");
#endif
  // A simulator is the robot itself: there is no other to learn on.
  if (o.learn_on_robot && o.backend != "ros")
    throw UsageError("--learn-on-robot", "learns on a real robot: needs --backend ros");
}

void run_dance(const DanceOptions& o) {
  check_dance_usage(o);
  check_outputs({o.file, o.q_file, o.poses_file, o.robot.urdf},
                {o.out, o.trajectory, o.save_q, o.video.video, o.video.poster});
  check_video_outputs(o.video);
  // (A poster only draws the music's waveform, and without it warns.)
  if (!o.video.video.empty()) check_read_twice(o.file, "dance --video reads the music again for the video");
  if (o.play) check_read_twice(o.file, "dance --play reads the music again to play it");
  auto backend = make_backend(o.backend, make_model(o.robot));
  // Opened first: no sound card is a clear error before anything moves.
  std::unique_ptr<audio::Player> player;
  robot::Backend* dancer = backend.get();
#ifdef ROBODANCE_HAVE_ROS
  std::unique_ptr<PlayAlong> along;
  if (o.play) {
    audio::PlaybackConfig pc;
    pc.device = o.audio_device;
    player = std::make_unique<audio::Player>(o.file, pc);
    along = std::make_unique<PlayAlong>(*backend, *player);
    dancer = along.get();
  }
#endif
  const robot::PoseSet poses = poses_for(backend->model(), o.poses_file);
  const Track track = beats_of(o.file, o.method);
  learn::QTable table;
  if (o.q_file.empty()) {
    // No table given: learn one for this track first, as the paper did --
    // on a real robot in its kinematic simulator (seconds, not 40 minutes of
    // the robot's time), unless asked to learn on the robot itself.
    std::unique_ptr<robot::Backend> simulator;
    robot::Backend* learner = backend.get();
    if (backend->real_time() && !o.learn_on_robot) {
      simulator = std::make_unique<robot::KinematicBackend>(backend->model());
      learner = simulator.get();
      std::cerr << "robodance: learning in the kinematic simulator of the robot (--learn-on-robot learns on the "
                << backend->name() << " backend itself, in real time)\n";
    }
    const auto r = run_learning(*learner, poses, track, o.q);
    std::cerr << summary(r, track);
    table = r.table;
    if (r.interrupted) {
      // Most of an hour of the robot's time is not thrown away: the table so
      // far is kept, and the dance is not started.
      const std::string kept = !o.save_q.empty() ? o.save_q : learned_table_path(o.out);
      learn::save_qtable(table, kept);
      std::fprintf(stderr, "robodance: learning interrupted (Ctrl-C) after %zu of %d moves: %s holds the table "
                           "learned so far (dance with --q %s); no dance\n",
                   r.rewards.size(), o.q.moves, kept.c_str(), kept.c_str());
      throw ExitStatus{kInterruptedStatus};
    }
    if (!o.save_q.empty()) learn::save_qtable(table, o.save_q);
  } else {
    table = learn::load_qtable(o.q_file, poses);
  }
  dance::ChoreographyConfig cfg;
  cfg.policy = dance::parse_policy(o.policy);
  // The varied dance keeps to the moves learning saw earn +2; a CSV holds
  // only the values, where a move never tried still has the first +10.
  if (cfg.policy == dance::Policy::varied && !o.q_file.empty() && !table.has_observations())
    util::warn(o.q_file + ": no visit counts (a CSV table): the varied dance draws among the highest values, "
                          "moves never tried among them; the JSON table keeps what learning saw");
  cfg.seed = o.seed;
  cfg.move_margin_s = move_margin_s(*backend);
  const bool rendering = !o.video.video.empty() || !o.video.poster.empty();
  cfg.record_hz = (!o.trajectory.empty() || rendering) ? 100.0 : 0.0;
  const dance::Choreography ch = dance::choreograph(*dancer, poses, table, track.beats, cfg);
  if (player) player->stop();  // the dance ends with its last full move
  dance::write_choreography(ch, o.out);
  if (!o.trajectory.empty()) dance::write_trajectory_csv(ch, o.trajectory);
  render_dance(ch, *backend, poses, o.file, std::filesystem::path(o.file).filename().string(), o.video,
               &track.beats);
  int plus2 = 0;
  for (const auto& m : ch.moves) plus2 += m.reward >= 2.0;
  std::printf("danced %zu moves at %.1f BPM (%s policy): %d%% earned +2, %d distinct poses (%.1f a minute)\n",
              ch.moves.size(), ch.bpm, dance::to_string(ch.policy),
              ch.moves.empty() ? 0 : int(100.0 * plus2 / ch.moves.size()), ch.distinct_poses(),
              ch.distinct_poses_per_minute());
}

}  // namespace

void register_robot_commands(CLI::App& app) {
  static LearnOptions lo;
  auto* l = app.add_subcommand("learn", "Let the robot learn to dance to a track (Q-learning, the paper's section 5)");
  add_common(l, lo.file, lo.method, lo.poses_file, lo.backend);
  add_robot_options(l, lo.robot);
  add_learning(l, lo.q);
  l->add_option("-o,--output", lo.out, "Q table to write (.json, or .csv)")->required();
  l->add_option("--csv", lo.csv, "Also write the Q table as CSV");
  l->add_option("--curve", lo.curve_png, "Learning curve PNG (reward per move and its moving average)");
  l->add_option("--curve-csv", lo.curve_csv, "Learning curve CSV");
  l->callback([] { run_learn(lo); });

  static DanceOptions d;
  auto* c = app.add_subcommand("dance", "Dance to a track with a learned Q table (learns first when none is given)");
  add_common(c, d.file, d.method, d.poses_file, d.backend);
  add_robot_options(c, d.robot);
  add_learning(c, d.q);
  auto* table = c->add_option("--q", d.q_file,
                               "Q table from 'robodance learn' (.json or .csv), danced as it is: nothing is learned, "
                               "so the learning's options and --save-q are refused with it");
  c->add_option("--save-q", d.save_q,
                "Also write the Q table learned first (.json or .csv; without --q); where an interrupted "
                "--learn-on-robot keeps its table (default: OUTPUT with .q.json)");
  c->add_option("-o,--output", d.out, "Choreography JSON to write")->required();
  c->add_option("--trajectory", d.trajectory, "Joint trajectory CSV at 100 Hz (time and the 14 joint angles)");
  c->add_option("--policy", d.policy,
                "varied: among the moves that earned +2, the pose used longest ago (many poses, every move on the beat); "
                "greedy: the highest Q value, the paper's dance (it settles into a cycle of 2-4 poses)")
      ->check(CLI::IsMember({"greedy", "varied"}))
      ->capture_default_str();
  auto* dance_seed = c->add_option("--dance-seed", d.seed, "Seed of the varied policy")
                        ->transform(seed_range(std::numeric_limits<std::uint64_t>::max()))
                        ->capture_default_str();
  add_video_options(c, d.video);
  c->add_flag("--learn-on-robot", d.learn_on_robot,
              "Without --q on a real robot (--backend ros): learn on the robot itself, in real time, as the paper "
              "did (about 40 minutes for 1000 moves); default: learn in its kinematic simulator, then dance on it");
  auto* play = c->add_flag("--play", d.play,
                           "Play the track on the sound card and dance to what the room hears (--backend ros)");
  c->add_option("--audio-device", d.audio_device,
                "Output device for --play: an index or part of its name (default: the system's)")
      ->needs(play);
  // A given table is danced as it is: what would say how to learn it, or
  // where to save it, would be silently ignored.
  for (const char* name : kLearningOptions) c->get_option(name)->excludes(table);
  c->get_option("--save-q")->excludes(table);
  c->get_option("--learn-on-robot")->excludes(table);
  c->callback([c, dance_seed] {
    check_video_usage(c);
    // The greedy policy draws nothing: a seed for it would be ignored.
    if (dance_seed->count() > 0 && d.policy == "greedy")
      throw UsageError("--dance-seed", "seeds the varied policy's draws; --policy greedy has none");
    run_dance(d);
  });
}

}  // namespace robodance::cli
