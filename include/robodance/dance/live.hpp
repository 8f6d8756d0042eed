/// \file live.hpp
/// Dancing to music as it plays: the paper's causal beat tracker on a live
/// stream, every predicted beat reported as soon as it is known, a line when
/// the tempo changes, and -- with a robot backend -- a dance whose every
/// move starts on a predicted beat and lasts 4 beats at the tempo of that
/// moment (the paper's conclusion: "a system ... to detect in real time the
/// change in the beat rate", with "the same learning algorithm ... according
/// to the continuously changing beat rate").
///
///   audio blocks -> LiveSession::push() -> DaviesTracker (hop 512) or LearnedTracker (hop 441)
///     -> LiveListener::on_beat / on_tempo           (each beat once, in order)
///     -> LiveDancer::on_beat -> Backend::execute    (moves scheduled on beats)
///     -> LiveListener::on_move
///
/// Times are seconds of stream time (0 = the first sample pushed). A beat is
/// predicted up to one analysis step (1.5 s) ahead of the audio that holds it;
/// LiveBeat::known_at_s says when it became known.
///
/// Tempo adaptation (choice and cost). Moves come from one Q table per tempo
/// band (TempoBands: geometric bands 6 % wide, 40..240 BPM). A band's table
/// is learned when the tempo first enters the band, in a private kinematic
/// simulator (the paper's Q-learning, learn::learn, 1000 moves), at the
/// band's fastest tempo: a move that fits in 4 beats there fits anywhere in
/// the band. The learning runs on a worker thread (about 0.2-0.6 s of one
/// core per band, bench/live.sh) started by the tempo line; meanwhile the
/// moves, already at the new tempo's duration, are chosen from the nearest
/// learned band. Learning all 31 bands up front instead
/// (LiveDanceConfig::precompute) costs about 5-10 s before the music starts,
/// for tempi most songs never visit.
///
/// The session log (LiveLogWriter) is JSON Lines, written and flushed one
/// event at a time, so a session that is killed or whose input stops keeps
/// everything up to its last line; read_live_log() reads it back (a
/// truncated last line is skipped) and motion_clip() turns it into what
/// dance::render_video() draws.
///
/// \example
///   dance::LiveSession session;                   // tracker only
///   dance::LiveConsole console(std::cout, dance::ConsoleFormat::json);
///   session.add_listener(&console);
///   for (auto b = input->next(); !b.empty(); b = input->next()) session.push(b);
///   session.finish();
#pragma once
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "robodance/beat/davies.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/learn/qlearning.hpp"
#include "robodance/learn/qtable.hpp"
#include "robodance/robot/backend.hpp"
#include "robodance/robot/command.hpp"
#include "robodance/robot/poses.hpp"
#include "robodance/units.hpp"
#include "robodance/util/atomic_file.hpp"

namespace robodance::dance {

struct MotionClip;  // clip.hpp

// ---- Events ---------------------------------------------------------------

/// A predicted beat, reported once.
struct LiveBeat {
  Seconds time_s = 0.0;       ///< stream time of the beat
  Bpm bpm = 0.0;              ///< the tempo it was predicted with
  double confidence = 0.0;    ///< of that analysis (0..1, DaviesTracker's)
  Seconds known_at_s = 0.0;   ///< stream time of the newest audio when it was predicted
};

/// The tempo moved by more than LiveSessionConfig::tempo_change_ratio (or became known).
struct LiveTempo {
  Seconds at_s = 0.0;         ///< stream time of the analysis that saw it
  Bpm from_bpm = 0.0;         ///< 0 when the tempo was unknown before
  Bpm bpm = 0.0;
  beat::TrackerState state = beat::TrackerState::general;
  int meter = 0;              ///< 3 or 4 once known
};

/// One move of the live dance: scheduled on a beat, then executed.
struct LiveMove {
  int index = 0;                  ///< 0, 1, 2, ... in the session
  Seconds beat_s = 0.0;           ///< the predicted beat it starts on
  Seconds start_s = 0.0;          ///< when it starts (the beat, or the end of the previous move if later)
  Seconds duration_s = 0.0;       ///< to its deadline, beat_s + beats_per_move beats
  Bpm bpm = 0.0;                  ///< the tempo its duration was computed from
  int band = -1;                  ///< TempoBands index of its Q table
  int from = -1, to = -1;         ///< pose indices (Q-learning state and action)
  std::string from_pose, to_pose;
  double reward = 0.0;            ///< the paper's: +2 both arms reached, +1 one, -1 neither or a contact
  std::array<bool, robot::kArms> reached{false, false};
  Seconds scheduled_at_s = 0.0;   ///< stream time when it was chosen: start_s - this is how far ahead
  robot::JointVector target;      ///< [rad] the pose commanded
  std::vector<robot::JointSample> trace;  ///< measured motion, when recording
  std::string fault;              ///< the backend's, if it stopped the move
};

/// A band's Q table was learned.
struct LiveLearned {
  int band = -1;
  Bpm lower_bpm = 0.0, upper_bpm = 0.0;
  int moves = 0;                  ///< learning moves run in the simulator
  double mean_reward = 0.0;       ///< over those moves
  double took_ms = 0.0;           ///< wall time the learning took
  Seconds at_s = 0.0;             ///< stream time when it was needed
};

/// Receives the session's events, on the thread that calls push().
class LiveListener {
 public:
  virtual ~LiveListener() = default;
  virtual void on_beat(const LiveBeat&) {}
  virtual void on_tempo(const LiveTempo&) {}
  virtual void on_move(const LiveMove&) {}
  virtual void on_learned(const LiveLearned&) {}
  virtual void on_warning(Seconds /*at_s*/, const std::string& /*message*/) {}
  virtual void on_end(Seconds /*at_s*/) {}
};

// ---- Tempo bands and the dancer ------------------------------------------

/// Geometric tempo bands: band k covers [min_bpm r^k, min_bpm r^(k+1)).
struct TempoBands {
  Bpm min_bpm = 40.0;
  Bpm max_bpm = 240.0;
  /// Width of a band: 6 % changes a 4-beat move's duration by 6 %, about the
  /// spread over which the velocity rule's verdict on a move stays the same.
  double ratio = 1.06;
  int count() const;                 ///< bands covering [min_bpm, max_bpm]
  int band_of(Bpm bpm) const;        ///< clamped to 0..count()-1
  Bpm lower(int band) const;
  Bpm upper(int band) const;
  void validate() const;             ///< throws Error("tempo bands: ...")
};

/// Learns the Q table of one tempo (a band's) in a simulator: the hook
/// LiveDancer calls when a band is first met. Only `table` must be filled
/// (rewards, when given, give LiveLearned::mean_reward).
using BandLearner = std::function<learn::LearningResult(Bpm learn_bpm)>;

struct LiveDanceConfig {
  /// No move starts before this stream time: the tracker has seen one full
  /// analysis window (6 s) and its tempo hypothesis is established.
  Seconds context_s = 6.0;
  TempoBands bands;
  /// The paper's learning, run per band (1000 moves, 4 beats a move, alpha,
  /// gamma, the exploration schedule); beats_per_move is also the live moves'.
  learn::QLearningConfig learning;
  bool precompute = false;          ///< learn every band before the first move instead of on demand
  /// Learn a band on a worker thread when the tempo enters it (on_tempo, or a
  /// beat of a band not learned yet); until it is ready, moves use the
  /// nearest learned band's table, and the dance starts on the first beat
  /// after the first table is ready: the audio path never waits for learning.
  /// false: learn on the calling thread when a move needs the band.
  bool learn_in_background = true;
  /// Background learning that has not finished after this much stream time
  /// is waited for: a stream faster than real time (a pipe, --speed 0) would
  /// otherwise outrun it. At real speed a band is ready long before.
  Seconds max_learning_lag_s = 2.0;
  /// After each live move, eq. (3) with the live reward (learning.alpha and
  /// .gamma), so the dance keeps learning from what the robot did.
  bool learn_online = true;
  double record_hz = 30.0;          ///< trace recording (a video frame rate); 0: off
  /// The part of each move's 4 beats the backend cannot give the arms
  /// (RosBackend::settle_s(): its goals end that much before the deadline).
  /// The default learner learns each band as if its moves were that much
  /// shorter, so that what the table prefers fits on the real robot too.
  Seconds move_margin_s = 0.0;
  std::string start_pose = "home";  ///< where the arms are put first (the first pose if absent)
  void validate() const;            ///< throws Error("live dance: ...")
};

/// Schedules moves on predicted beats and runs them on a backend. The
/// backend's clock is stream time: go_to() is called in the constructor, at
/// stream time 0 (a real robot's clock is then tied to the stream, e.g.
/// RosBackend::set_clock). A backend that takes real time per move blocks
/// on_beat() for the move: give such a dancer its own thread
/// (LiveSession::set_dancer).
class LiveDancer {
 public:
  /// `learner` empty: learn_band_kinematic() on backend.model() and `poses`.
  LiveDancer(robot::Backend& backend, robot::PoseSet poses, LiveDanceConfig cfg = {}, BandLearner learner = {});
  ~LiveDancer();
  LiveDancer(const LiveDancer&) = delete;
  LiveDancer& operator=(const LiveDancer&) = delete;

  /// A beat became known. Starts the next move on it when it is the first
  /// beat at or after the running move's deadline (less half a beat: a tempo
  /// that sped up brings the beat earlier) and after context_s. Events go to
  /// `listeners`. Returns the move started, if any.
  std::optional<LiveMove> on_beat(const LiveBeat& beat, const std::vector<LiveListener*>& listeners);
  /// The tempo changed (or became known): start learning its band now, in
  /// the background, so it is ready when a move needs it.
  void on_tempo(const LiveTempo& tempo, const std::vector<LiveListener*>& listeners);
  /// Waits for the background learning started so far (events to `listeners`).
  void wait_for_learning(const std::vector<LiveListener*>& listeners);
  /// Learns every band now (what precompute does); returns the wall time [ms].
  double learn_all(const std::vector<LiveListener*>& listeners = {}, Seconds at_s = 0.0);

  const robot::PoseSet& poses() const;
  const LiveDanceConfig& config() const;
  int moves() const;
  int bands_learned() const;
  /// The Q table of a band (learning it if needed).
  const learn::QTable& table(int band);
  Seconds next_deadline_s() const;   ///< deadline of the last move started (0 before the first)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The default BandLearner: learn::learn() in a fresh KinematicBackend of
/// `model` at `bpm` (paths remembered in `memo` when given, same model).
learn::LearningResult learn_band_kinematic(const robot::Model& model, const robot::PoseSet& poses, Bpm bpm,
                                           const learn::QLearningConfig& cfg = {}, robot::PathMemo* memo = nullptr);

// ---- The session -----------------------------------------------------------

struct LiveSessionConfig {
  beat::DaviesConfig tracker;       ///< the paper's tracker (44.1 kHz, hop 512)
  /// A causal beat network: when set, the learned tracker (LearnedTracker,
  /// hop 441) runs instead of the paper's, with `learned` its parameters.
  std::shared_ptr<const beat::BeatNetwork> network;
  beat::LearnedTrackerConfig learned;
  /// A tempo change is reported when an analysis in the context state differs
  /// from the last reported tempo by more than this fraction (4 %: above the
  /// context state's jitter, well below any musical tempo change).
  double tempo_change_ratio = 0.04;
  void validate() const;
};

class LiveSession {
 public:
  explicit LiveSession(LiveSessionConfig cfg = {});
  ~LiveSession();
  LiveSession(const LiveSession&) = delete;
  LiveSession& operator=(const LiveSession&) = delete;

  /// Not owned; must outlive the session's pushes.
  void add_listener(LiveListener* listener);
  /// Not owned; nullptr: beats only. own_thread: the dancer runs on a thread
  /// of its own, for a backend whose moves take real time (a real robot),
  /// so that a move never holds up the audio: beats are still reported as
  /// they become known, and the dancer's events reach the listeners on the
  /// pushing thread, at the next push() after they happen. At finish(), beats
  /// not started yet are dropped and the move in flight is waited for.
  void set_dancer(LiveDancer* dancer, bool own_thread = false);

  /// Mono samples at the tracker's rate, any block size. Runs every complete
  /// hop through the tracker and sends the events it produces. No allocation
  /// per hop beyond the listeners' own.
  void push(std::span<const float> mono);
  /// End of stream: the tracker's last predictions (beats up to the end), then on_end.
  void finish();
  /// Passes a warning (e.g. of the input) to the listeners, at the current stream time.
  void warn(const std::string& message);

  Seconds time_s() const;                 ///< stream time pushed so far
  int sample_rate() const;                ///< of the samples push() takes
  const char* tracker_name() const;       ///< "paper" or "learned"
  std::int64_t beats() const;             ///< reported so far
  Bpm bpm() const;                        ///< the last reported tempo (0 before)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The stream's time as a real robot should see it (RosBackend::set_clock):
/// the audio pushed so far, advanced with the wall clock between blocks by at
/// most max_ahead_s (a stream that stops stops the clock, which a move
/// waiting on it then reports as a fault), and after ended() running on with
/// the wall clock, so that the move in flight at the end of the music ends
/// normally. Thread-safe: the session pushes, the dancer's thread reads.
class StreamClock {
 public:
  explicit StreamClock(Seconds max_ahead_s = 0.1) : max_ahead_s_(max_ahead_s) {}
  void pushed(Seconds stream_s);  ///< the stream time pushed so far, now
  void ended();
  Seconds now_s() const;

 private:
  Seconds max_ahead_s_;
  mutable std::mutex mutex_;
  Seconds stream_s_ = 0.0;
  std::chrono::steady_clock::time_point at_ = std::chrono::steady_clock::now();
  bool ended_ = false;
};

// ---- Output: the console and the log --------------------------------------

enum class ConsoleFormat { txt, json };  ///< what the console prints: lines of text or JSON Lines

/// One event per line on a stream, flushed per line. json: a beat is exactly
///   {"beat": 12.345, "bpm": 120.12, "confidence": 0.423}
/// and the other events use other first keys: {"tempo": ...}, {"move": ...},
/// {"learned": ...}, {"warning": ...}, {"end": ...}.
class LiveConsole : public LiveListener {
 public:
  LiveConsole(std::ostream& out, ConsoleFormat format, bool show_moves = true);
  void on_beat(const LiveBeat&) override;
  void on_tempo(const LiveTempo&) override;
  void on_move(const LiveMove&) override;
  void on_learned(const LiveLearned&) override;
  void on_warning(Seconds at_s, const std::string& message) override;
  void on_end(Seconds at_s) override;

 private:
  std::ostream& out_;
  ConsoleFormat format_;
  bool show_moves_;
};

/// The JSON line of each event (no newline), as LiveConsole and the log write them.
std::string json_line(const LiveBeat& b);
std::string json_line(const LiveTempo& t);
std::string json_line(const LiveMove& m, bool with_trace);
std::string json_line(const LiveLearned& l);
std::string json_warning(Seconds at_s, const std::string& message);
std::string json_end(Seconds at_s, std::int64_t beats, int moves);

/// What the log says about the session, first line.
struct LiveLogHeader {
  std::string version;         ///< robodance's
  std::string input;           ///< what was listened to
  int sample_rate = 0;
  std::string backend;         ///< "" when no dance
  std::vector<robot::Pose> poses;
  Seconds started_unix_s = 0;  ///< wall clock at the start
  int beats_per_move = 4;      ///< of the moves danced (a log without it: 4, the paper's)
};

/// Appends events to a JSON Lines file and flushes each line (see the file
/// comment for why). Until the first event the lines go to a temp file
/// beside it, renamed over PATH when the session starts: a session that
/// never starts (its input will not open) leaves an older log as it was.
/// Throws Error("PATH: cannot write here (...)").
class LiveLogWriter : public LiveListener {
 public:
  LiveLogWriter(const std::string& path, const LiveLogHeader& header);
  ~LiveLogWriter() override;
  void on_beat(const LiveBeat&) override;
  void on_tempo(const LiveTempo&) override;
  void on_move(const LiveMove&) override;
  void on_learned(const LiveLearned&) override;
  void on_warning(Seconds at_s, const std::string& message) override;
  void on_end(Seconds at_s) override;
  const std::string& path() const { return path_; }

 private:
  void write(const std::string& s);  // one line, flushed
  void line(const std::string& s);   // an event's line: also puts the log in its place
  std::string path_;
  std::unique_ptr<util::AtomicFile> target_;  // until the first event: the temp file and where it goes
  std::FILE* file_ = nullptr;
  std::int64_t beats_ = 0;
  int moves_ = 0;
};

/// A session log read back.
struct LiveLog {
  LiveLogHeader header;
  std::vector<LiveBeat> beats;        ///< known_at_s is not logged (0)
  std::vector<LiveTempo> tempo;
  std::vector<LiveMove> moves;
  std::vector<LiveLearned> learned;
  std::vector<std::string> warnings;
  std::optional<Seconds> end_s;       ///< absent: the session did not end cleanly
  bool truncated = false;             ///< the last line was cut off (and skipped)
  std::string source;                 ///< the file read (errors about its motion name it)
};
/// Throws Error("PATH:LINE: ...") on a malformed line other than a cut-off
/// last one, and on a line the session could not have written: a move naming
/// a pose the header does not list, not starting where the previous +2 left
/// the arms, with a reward other than 2, 1 or -1, times below 0 or beyond
/// kMaxDanceLength_s, joint angles not one per joint of the header's poses
/// or beyond kMaxJointAngle_rad (choreography.hpp).
LiveLog read_live_log(const std::string& path);
/// read_live_log() of a file's text already in memory; `name` stands for the file in errors.
LiveLog parse_live_log(const std::string& text, const std::string& name);

/// What render_video() draws for a logged session: the moves' recorded traces
/// (LiveDanceConfig::record_hz), every beat, the poses and the last tempo.
/// Include robodance/dance/clip.hpp to use it.
MotionClip motion_clip(const LiveLog& log);

}  // namespace robodance::dance
