// Tests for src/dance/live_*.cpp: the live session on synthesised music with
// known beats, streamed through the same live input path a device uses, and
// the live dance adapting to a tempo change.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "robodance/audio/live_input.hpp"
#include "robodance/audio/synth.hpp"
#include "robodance/dance/clip.hpp"
#include "robodance/beat/learned.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robodance/robot/poses.hpp"
#include "support/test_support.hpp"

namespace robodance::dance {
namespace {

// Collects every event.
struct Recorder : LiveListener {
  std::vector<LiveBeat> beats;
  std::vector<LiveTempo> tempo;
  std::vector<LiveMove> moves;
  std::vector<LiveLearned> learned;
  std::vector<std::string> warnings;
  bool ended = false;
  void on_beat(const LiveBeat& b) override { beats.push_back(b); }
  void on_tempo(const LiveTempo& t) override { tempo.push_back(t); }
  void on_move(const LiveMove& m) override { moves.push_back(m); }
  void on_learned(const LiveLearned& l) override { learned.push_back(l); }
  void on_warning(Seconds, const std::string& w) override { warnings.push_back(w); }
  void on_end(Seconds) override { ended = true; }
  std::vector<double> times(double from_s, double to_s = 1e9) const {
    std::vector<double> t;
    for (const auto& b : beats)
      if (b.time_s >= from_s && b.time_s < to_s) t.push_back(b.time_s);
    return t;
  }
};

std::vector<double> between(const std::vector<double>& v, double from_s, double to_s) {
  std::vector<double> out;
  for (double t : v)
    if (t >= from_s && t < to_s) out.push_back(t);
  return out;
}

// The device path: a producer thread pushes the track into a PushSource as
// fast as the consumer takes it; the consumer runs the session.
void stream_through_push_source(const audio::SynthTrack& track, LiveSession& session) {
  audio::PushSource src({"synth", "push", track.sample_rate, 1, "float"});
  std::thread producer([&] {
    for (std::size_t at = 0; at < track.samples.size(); at += 512)
      if (!src.push_wait(std::span<const float>(track.samples).subspan(at, std::min<std::size_t>(512, track.samples.size() - at))))
        return;
    src.close();
  });
  try {
    for (auto b = src.next(); !b.empty(); b = src.next()) session.push(b);
  } catch (...) {
    src.cancel();
    producer.join();
    throw;
  }
  producer.join();
  session.finish();
}

TEST(LiveSession, BeatsOfASteadyTrackThroughTheDevicePath) {
  const audio::SynthTrack track = audio::synth_track({.bpm = 120, .duration_s = 24, .seed = 3});
  LiveSession session;
  Recorder rec;
  session.add_listener(&rec);
  stream_through_push_source(track, session);
  ASSERT_TRUE(rec.ended);
  ASSERT_FALSE(rec.beats.empty());
  for (std::size_t i = 1; i < rec.beats.size(); ++i) ASSERT_GT(rec.beats[i].time_s, rec.beats[i - 1].time_s);
  // After the first analysis window the causal beats sit on the grid.
  const double f = test::beat_f_measure(between(track.beats_s, 6.0, 24.0), rec.times(6.0, 24.0), 0.07);
  EXPECT_GE(f, 0.9);
  ASSERT_FALSE(rec.tempo.empty());
  EXPECT_NEAR(rec.tempo.front().bpm, 120.0, 2.4);
  EXPECT_EQ(rec.tempo.front().from_bpm, 0.0);
  EXPECT_NEAR(session.bpm(), 120.0, 2.4);
  EXPECT_EQ(rec.tempo.size(), 1u) << "a steady tempo is reported once";
  // Beats are reported before the audio holding them has all arrived (predicted ahead).
  int ahead = 0;
  for (const auto& b : rec.beats) ahead += b.time_s > b.known_at_s;
  EXPECT_GT(ahead, int(rec.beats.size()) / 2);
}

// The paper's tracker predicts up to 1.5 s ahead, so beats announced before
// the stream ends may lie past its end (a live stream does not say when it
// will stop). What it still predicts once the stream has ended is announced
// to no one.
TEST(LiveSession, NoBeatIsAnnouncedOnceTheStreamHasEnded) {
  const audio::SynthTrack track = audio::synth_track({.bpm = 120, .duration_s = 20, .seed = 3});
  const double end_s = double(track.samples.size()) / track.sample_rate;
  LiveSession session;
  ASSERT_STREQ(session.tracker_name(), "paper");
  Recorder rec;
  session.add_listener(&rec);
  stream_through_push_source(track, session);
  ASSERT_TRUE(rec.ended);
  ASSERT_FALSE(rec.beats.empty());
  for (const auto& b : rec.beats) {
    EXPECT_LT(b.known_at_s, end_s) << "a beat at " << b.time_s << " s announced at the end";
    EXPECT_LT(b.time_s, end_s + 1.5) << "further ahead than the tracker predicts";
  }
  EXPECT_GT(rec.beats.back().time_s, end_s - 0.6) << "the beats go on to the end";
}

// The learned live tracker on a steady tone, then music: neither a beat nor
// a tempo while only the tone sounds (the tempo was reported on a tone
// before the onset rule, and beats announced), both once the music starts.
TEST(LiveSession, TheLearnedTrackerReportsNothingOnASteadyTone) {
  const audio::SynthTrack music = audio::synth_track({.bpm = 120, .duration_s = 16, .seed = 3});
  std::vector<float> x(std::size_t(15 * 44100));
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(0.3 * std::sin(2 * M_PI * 440.0 * double(i) / 44100.0));
  x.insert(x.end(), music.samples.begin(), music.samples.end());
  LiveSessionConfig cfg;
  cfg.network = beat::BeatNetwork::load_default_causal();
  LiveSession session(cfg);
  Recorder rec;
  session.add_listener(&rec);
  for (std::size_t at = 0; at < x.size(); at += 1000)
    session.push(std::span<const float>(x).subspan(at, std::min<std::size_t>(1000, x.size() - at)));
  session.finish();
  ASSERT_FALSE(rec.tempo.empty());
  EXPECT_GT(rec.tempo.front().at_s, 15.0) << "a tempo reported on the tone";
  ASSERT_FALSE(rec.beats.empty());
  EXPECT_GT(rec.beats.front().time_s, 15.0) << "a beat announced on the tone";
  std::vector<double> ref;
  for (double t : music.beats_s) ref.push_back(t + 15.0);
  EXPECT_GE(test::beat_f_measure(between(ref, 21.0, 31.0), rec.times(21.0, 31.0), 0.07), 0.9);
}

TEST(LiveSession, FollowsATempoStep) {
  // 100 BPM, then 130 BPM from the first bar line after 14 s.
  const audio::SynthTrack track =
      audio::synth_track({.bpm = 100, .duration_s = 34, .seed = 5, .step_bpm = 130, .step_s = 14});
  Seconds step_s = 0;
  for (std::size_t i = 1; i < track.beats_s.size(); ++i)
    if (track.beats_s[i] - track.beats_s[i - 1] < 0.5) {
      step_s = track.beats_s[i - 1];
      break;
    }
  ASSERT_GT(step_s, 13.0);
  LiveSession session;
  Recorder rec;
  session.add_listener(&rec);
  stream_through_push_source(track, session);
  // The tempo line comes within a few seconds of the step and says 130.
  const LiveTempo* change = nullptr;
  for (const auto& t : rec.tempo)
    if (t.at_s > step_s && std::abs(t.bpm - 130.0) < 0.03 * 130.0) {
      change = &t;
      break;
    }
  ASSERT_NE(change, nullptr) << "no tempo line near 130 BPM after the step";
  EXPECT_LT(change->at_s - step_s, 8.0);
  EXPECT_NEAR(change->from_bpm, 100.0, 3.0);
  // Before the step and once settled after it, the beats are on the grid.
  EXPECT_GE(test::beat_f_measure(between(track.beats_s, 6.0, step_s), rec.times(6.0, step_s)), 0.9);
  EXPECT_GE(test::beat_f_measure(between(track.beats_s, step_s + 8.0, 34.0), rec.times(step_s + 8.0, 34.0)), 0.85);
}

// ---- Pipes into the session (stdin as WAV and raw) -------------------------

std::string wav_stream_header(int rate, int channels) {
  auto put16 = [](std::string& s, unsigned v) {
    s += char(v & 0xff);
    s += char((v >> 8) & 0xff);
  };
  auto put32 = [&](std::string& s, std::uint32_t v) {
    put16(s, v & 0xffff);
    put16(s, v >> 16);
  };
  std::string s = "RIFF";
  put32(s, 0xFFFFFFFFu);
  s += "WAVEfmt ";
  put32(s, 16);
  put16(s, 1);
  put16(s, unsigned(channels));
  put32(s, std::uint32_t(rate));
  put32(s, std::uint32_t(rate * channels * 2));
  put16(s, unsigned(channels * 2));
  put16(s, 16);
  s += "data";
  put32(s, 0xFFFFFFFFu);  // as ffmpeg writes to a pipe
  return s;
}

std::string s16(const std::vector<float>& mono, int channels) {
  std::string s;
  s.reserve(mono.size() * 2 * std::size_t(channels));
  for (float v : mono) {
    const auto i = std::uint16_t(std::int16_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 32767.0f)));
    for (int c = 0; c < channels; ++c) {
      s += char(i & 0xff);
      s += char(i >> 8);
    }
  }
  return s;
}

Recorder run_pipe(const std::string& bytes, const std::optional<audio::RawFormat>& raw) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe");
  std::thread writer([&, w = fds[1]] {
    for (std::size_t at = 0; at < bytes.size();) {
      const ssize_t k = ::write(w, bytes.data() + at, std::min<std::size_t>(8192, bytes.size() - at));
      if (k <= 0) break;
      at += std::size_t(k);
    }
    ::close(w);
  });
  Recorder rec;
  try {
    auto src = audio::open_pipe(fds[0], "stdin", raw);
    LiveSession session;
    session.add_listener(&rec);
    for (auto b = src->next(); !b.empty(); b = src->next()) session.push(b);
    session.finish();
  } catch (...) {
    ::close(fds[0]);
    writer.join();
    throw;
  }
  ::close(fds[0]);
  writer.join();
  return rec;
}

TEST(LiveSession, StdinWavStream) {
  const audio::SynthTrack track = audio::synth_track({.bpm = 110, .duration_s = 16, .seed = 2});
  const Recorder rec = run_pipe(wav_stream_header(44100, 2) + s16(track.samples, 2), std::nullopt);
  EXPECT_GE(test::beat_f_measure(between(track.beats_s, 6.0, 16.0), rec.times(6.0, 16.0)), 0.9);
  ASSERT_FALSE(rec.tempo.empty());
  EXPECT_NEAR(rec.tempo.front().bpm, 110.0, 2.2);
}

TEST(LiveSession, StdinRawAtAnotherRate) {
  const audio::SynthTrack track = audio::synth_track({.bpm = 95, .duration_s = 16, .sample_rate = 48000, .seed = 4});
  const Recorder rec = run_pipe(s16(track.samples, 2), audio::RawFormat{audio::RawEncoding::s16le, 48000, 2});
  EXPECT_GE(test::beat_f_measure(between(track.beats_s, 6.0, 16.0), rec.times(6.0, 16.0)), 0.9);
  ASSERT_FALSE(rec.tempo.empty());
  EXPECT_NEAR(rec.tempo.front().bpm, 95.0, 1.9);
}

// ---- The dance -------------------------------------------------------------

TEST(LiveDance, MovesStartOnBeatsAndAdaptTheirDurationToATempoStep) {
  const audio::SynthTrack track =
      audio::synth_track({.bpm = 90, .duration_s = 40, .seed = 6, .step_bpm = 140, .step_s = 18});
  Seconds step_s = 0;
  for (std::size_t i = 1; i < track.beats_s.size(); ++i)
    if (track.beats_s[i] - track.beats_s[i - 1] < 0.55) {
      step_s = track.beats_s[i - 1];
      break;
    }
  robot::KinematicBackend robot(robot::baxter());
  LiveDanceConfig cfg;
  cfg.learning.moves = 300;  // the test checks timing, not how well the table is learned
  cfg.learning.advanced_after = 150;
  // The stream goes by ~40x faster than real time here: learning in the
  // background would end when the music has.
  cfg.learn_in_background = false;
  cfg.record_hz = 10;
  LiveDancer dancer(robot, robot::baxter_poses(), cfg);
  LiveSession session;
  Recorder rec;
  session.add_listener(&rec);
  session.set_dancer(&dancer);
  stream_through_push_source(track, session);

  ASSERT_GE(rec.moves.size(), 10u);
  EXPECT_EQ(dancer.moves(), int(rec.moves.size()));
  std::vector<double> beat_times = rec.times(0.0);
  for (std::size_t i = 0; i < rec.moves.size(); ++i) {
    const LiveMove& m = rec.moves[i];
    EXPECT_GE(m.beat_s, cfg.context_s);
    // Started on a predicted beat, or at the previous deadline when that is
    // within half a beat before it or a quarter after it (back to back).
    EXPECT_TRUE(std::find(beat_times.begin(), beat_times.end(), m.beat_s) != beat_times.end());
    if (m.start_s != m.beat_s) {
      ASSERT_GT(i, 0u);
      EXPECT_NEAR(m.start_s, rec.moves[i - 1].start_s + rec.moves[i - 1].duration_s, 1e-9);
      EXPECT_LE(m.start_s - m.beat_s, 0.5 * 60.0 / m.bpm + 1e-9);
      EXPECT_LE(m.beat_s - m.start_s, 0.25 * 60.0 / m.bpm + 1e-9);
    }
    EXPECT_NEAR(m.beat_s + 4 * 60.0 / m.bpm, m.start_s + m.duration_s, 1e-9) << "due 4 beats after its beat";
    EXPECT_GE(m.start_s, m.scheduled_at_s) << "scheduled before it starts";
    if (i > 0) {
      EXPECT_GE(m.start_s, rec.moves[i - 1].start_s + rec.moves[i - 1].duration_s - 1e-9);
    }
    EXPECT_NE(m.from, m.to);
    EXPECT_FALSE(m.trace.empty());
  }
  // Before the step: 4 beats at 90 BPM; a few beats after it: 4 beats at 140 BPM.
  int slow = 0, fast = 0;
  for (const LiveMove& m : rec.moves) {
    if (m.start_s + m.duration_s < step_s) {
      EXPECT_NEAR(m.duration_s, 240.0 / 90.0, 0.06 * 240.0 / 90.0) << "move " << m.index;
      ++slow;
    }
    if (m.start_s > step_s + 8.0) {
      EXPECT_NEAR(m.duration_s, 240.0 / 140.0, 0.06 * 240.0 / 140.0) << "move " << m.index;
      ++fast;
    }
  }
  EXPECT_GE(slow, 3);
  EXPECT_GE(fast, 4);
  // Two tempo bands met, each learned once, on demand.
  EXPECT_EQ(rec.learned.size(), std::size_t(dancer.bands_learned()));
  EXPECT_GE(rec.learned.size(), 2u);
  EXPECT_LT(rec.learned[0].lower_bpm, 91.0);
}

TEST(LiveDance, TheLogIsReadableAfterTheInputStopsAndSurvivesACutLine) {
  test::TempDir dir;
  const std::string log_path = dir.file("session.jsonl");
  const audio::SynthTrack track = audio::synth_track({.bpm = 120, .duration_s = 20, .seed = 8});
  robot::KinematicBackend robot(robot::baxter());
  LiveDanceConfig cfg;
  cfg.learning.moves = 200;
  cfg.learning.advanced_after = 100;
  cfg.learn_in_background = false;
  cfg.record_hz = 15;
  LiveDancer dancer(robot, robot::baxter_poses(), cfg);
  Recorder rec;
  {
    LiveLogWriter log(log_path, {"test", "synth", 44100, "kinematic", robot::baxter_poses().poses, 0});
    LiveSession session;
    session.add_listener(&rec);
    session.add_listener(&log);
    session.set_dancer(&dancer);
    // The input stops at 14 s with an error: what was logged stays.
    audio::PushSource src({"synth", "push", 44100, 1, "float"});
    const std::size_t stop = 14 * 44100;
    std::thread producer([&] {
      src.push_wait(std::span<const float>(track.samples).first(stop));
      src.fail("input stopped: no audio for 5.0 s");
    });
    std::string error;
    try {
      for (auto b = src.next(); !b.empty(); b = src.next()) session.push(b);
    } catch (const Error& e) {
      error = e.what();
    }
    src.cancel();  // a producer still pushing must not wait for us
    producer.join();
    EXPECT_EQ(error, "synth: input stopped: no audio for 5.0 s");
  }
  LiveLog log = read_live_log(log_path);
  EXPECT_FALSE(log.end_s.has_value()) << "the session did not end cleanly";
  EXPECT_FALSE(log.truncated);
  EXPECT_EQ(log.header.backend, "kinematic");
  EXPECT_EQ(log.header.poses.size(), 21u);
  ASSERT_EQ(log.beats.size(), rec.beats.size());
  for (std::size_t i = 0; i < log.beats.size(); ++i) EXPECT_NEAR(log.beats[i].time_s, rec.beats[i].time_s, 5e-4);
  ASSERT_EQ(log.moves.size(), rec.moves.size());
  ASSERT_GE(log.moves.size(), 2u);
  EXPECT_EQ(log.moves[1].to_pose, rec.moves[1].to_pose);
  EXPECT_EQ(log.moves[1].reward, rec.moves[1].reward);
  EXPECT_NEAR(log.moves[1].duration_s, rec.moves[1].duration_s, 5e-4);
  ASSERT_EQ(log.moves[1].trace.size(), rec.moves[1].trace.size());
  EXPECT_NEAR(log.moves[1].trace.back().q[3], rec.moves[1].trace.back().q[3], 1e-5);
  EXPECT_EQ(log.tempo.size(), rec.tempo.size());
  EXPECT_EQ(log.learned.size(), rec.learned.size());
  // What a video of the session is drawn from.
  const MotionClip clip = motion_clip(log);
  EXPECT_NO_THROW(check_motion(clip, robot::baxter()));  // what render checks against the model
  EXPECT_EQ(clip.beats_per_move, cfg.learning.beats_per_move);  // as the header recorded it
  EXPECT_EQ(clip.beats_s.size(), log.beats.size());
  ASSERT_EQ(clip.poses.size(), log.moves.size());
  EXPECT_EQ(clip.poses[1].pose, log.moves[1].to_pose);
  ASSERT_GT(clip.motion.size(), 10u);
  for (std::size_t i = 1; i < clip.motion.size(); ++i) ASSERT_GT(clip.motion[i].t_s, clip.motion[i - 1].t_s);
  EXPECT_LE(clip.motion.front().t_s, log.moves[0].start_s + 0.1);
  // The tempo as the session heard it change (the video's local tempo).
  ASSERT_FALSE(log.tempo.empty());
  ASSERT_EQ(clip.tempo.size(), log.tempo.size());
  EXPECT_DOUBLE_EQ(tempo_at(clip, log.tempo.back().at_s + 1.0), log.tempo.back().bpm);

  // A kill in the middle of a line: the reader skips it and says so.
  { std::ofstream(log_path, std::ios::app) << "{\"beat\": 14.2, \"bp"; }
  log = read_live_log(log_path);
  EXPECT_TRUE(log.truncated);
  EXPECT_EQ(log.beats.size(), rec.beats.size());
  // A broken line in the middle is an error naming the line.
  { std::ofstream(log_path, std::ios::app) << "\n{\"beat\": 1}\n"; }
  EXPECT_THROW(read_live_log(log_path), Error);
  // The moves' length in beats comes from the header (a log of 2-beat moves
  // draws 2-beat moves); an older header without it means the paper's 4.
  const std::string other_log = log_path + ".2";
  {
    LiveLogWriter two(other_log, {"test", "synth", 44100, "kinematic", {}, 0, 2});
    two.on_end(0.0);
  }
  EXPECT_EQ(motion_clip(read_live_log(other_log)).beats_per_move, 2);
  { std::ofstream(other_log) << "{\"session\": {\"version\": \"0.1\"}}\n"; }
  EXPECT_EQ(read_live_log(other_log).header.beats_per_move, 4);
  { std::ofstream(other_log) << "{\"session\": {\"beats_per_move\": 0}}\n"; }
  EXPECT_THROW(read_live_log(other_log), Error);
}

// A session log as `live --log` writes one, line by line: the header with
// three of Baxter's poses, a beat, a tempo, a +2, a +1 (the arms fell short:
// the next move may start from any pose), a -1, the end.
std::vector<nlohmann::json> a_session_log() {
  const robot::PoseSet poses = robot::baxter_poses();
  auto q_of = [&](const char* name) {
    const robot::JointVector& q = poses.poses[std::size_t(poses.index_of(name))].q;
    return std::vector<double>(q.data(), q.data() + q.size());
  };
  nlohmann::json header = {{"version", "test"}, {"input", "synth"}, {"sample_rate", 44100}, {"backend", "kinematic"},
                           {"beats_per_move", 4}, {"started", 1766000000.0}};
  for (const char* name : {"home", "arms_up", "arms_out"})
    header["poses"].push_back({{"name", name}, {"q", q_of(name)}});
  auto move = [&](int index, double start, const char* from, const char* to, double reward) {
    nlohmann::json trace = nlohmann::json::array();
    for (double dt : {0.0, 1.0}) {
      nlohmann::json row = nlohmann::json::array({start + dt});
      for (double a : q_of(dt == 0.0 ? from : to)) row.push_back(a);
      trace.push_back(row);
    }
    return nlohmann::json{{"move", index},   {"start", start},       {"duration", 2.0}, {"on_beat", start},
                          {"bpm", 120.0},    {"band", 9},            {"from", from},    {"to", to},
                          {"reward", reward}, {"reached", {true, true}}, {"scheduled_at", start - 1.0},
                          {"target", q_of(to)}, {"trace", trace}};
  };
  return {{{"session", header}},
          nlohmann::json::parse(R"({"beat":6.0,"bpm":120.0,"confidence":0.8})"),
          nlohmann::json::parse(R"({"tempo":120.0,"from":0.0,"at":5.0,"state":"context","meter":4})"),
          move(0, 6.0, "home", "arms_up", 2.0),
          move(1, 8.0, "arms_up", "arms_out", 1.0),
          move(2, 10.0, "home", "arms_up", -1.0),
          nlohmann::json::parse(R"({"end":13.0,"beats":1,"moves":3})")};
}

// The error of parse_live_log() on a_session_log() changed by `edit` ("" when
// it reads): one line, naming the file first.
std::string live_log_error(const std::function<void(std::vector<nlohmann::json>&)>& edit) {
  std::vector<nlohmann::json> lines = a_session_log();
  edit(lines);
  std::string text;
  for (const nlohmann::json& l : lines) text += l.dump() + "\n";
  const std::string e = test::error_of([&] { parse_live_log(text, "session.jsonl"); });
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_TRUE(e.empty() || e.rfind("session.jsonl:", 0) == 0) << e;
  return e;
}

// `live --log old.jsonl` whose input will not open must not cost the older
// log: the header waits in a temp file until the first event, then the log
// takes its name and is written on, line by line, as before.
TEST(LiveLog, ASessionThatNeverStartsLeavesTheOlderLog) {
  test::TempDir dir;
  const std::string path = dir.file("session.jsonl");
  { std::ofstream(path) << "older\n"; }
  { LiveLogWriter log(path, {"test", "synth", 44100, "kinematic", {}, 0}); }
  std::ifstream older(path);
  std::string line;
  std::getline(older, line);
  EXPECT_EQ(line, "older");
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1) << "a temp file was left";
  {
    LiveLogWriter log(path, {"test", "synth", 44100, "kinematic", {}, 0});
    log.on_beat(LiveBeat{1.0, 120.0, 0.5, 0.9});
    // started: the log is in its place before the session ends (a killed one keeps it)
    EXPECT_EQ(read_live_log(path).beats.size(), 1u);
    log.on_beat(LiveBeat{1.5, 120.0, 0.5, 1.4});
  }
  EXPECT_EQ(read_live_log(path).beats.size(), 2u);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(LiveLog, TakesASessionAsTheSessionWritesIt) {
  EXPECT_EQ(live_log_error([](std::vector<nlohmann::json>&) {}), "");
  std::string text;
  for (const nlohmann::json& l : a_session_log()) text += l.dump() + "\n";
  const LiveLog log = parse_live_log(text, "session.jsonl");
  EXPECT_EQ(log.moves[1].from, 1);  // the header's pose indices
  EXPECT_EQ(log.moves[1].to, 2);
  const MotionClip clip = motion_clip(log);
  EXPECT_EQ(clip.source, "session.jsonl");  // for render's check of the motion against the model
  EXPECT_NO_THROW(check_motion(clip, robot::baxter()));
}

TEST(LiveLog, RefusesAPoseTheSessionDoesNotHave) {
  EXPECT_EQ(live_log_error([](auto& l) { l[4]["to"] = "nosuch"; }),
            "session.jsonl:5: move 1: \"to\" pose 'nosuch' is not one of the session's 3 poses");
  EXPECT_NE(live_log_error([](auto& l) { l[3]["from"] = "nosuch"; }).find("move 0: \"from\" pose 'nosuch'"),
            std::string::npos);
  EXPECT_NE(live_log_error([](auto& l) { l[3].erase("to"); }).find("move 0: no string \"to\""), std::string::npos);
  // A log whose header lists no poses has no moves to show.
  EXPECT_NE(live_log_error([](auto& l) { l[0]["session"].erase("poses"); })
                .find("session.jsonl:4: move 0: \"from\" pose 'home' is not one of the session's 0 poses"),
            std::string::npos);
}

TEST(LiveLog, RefusesAMoveThatDoesNotStartWhereA2LeftTheArms) {
  EXPECT_EQ(live_log_error([](auto& l) { l[4]["from"] = "home"; }),
            "session.jsonl:5: move 1: \"from\" is 'home', but the previous move left the arms on 'arms_up' (it "
            "earned +2)");
  // After a +1 (move 2 of a_session_log), a -1 or a fault, any pose.
  EXPECT_EQ(live_log_error([](auto& l) {
              l[3]["fault"] = "stopped";
              l[3]["reward"] = -1.0;
              l[4]["from"] = "home";
            }),
            "");
}

TEST(LiveLog, RefusesARewardTheSessionCannotGive) {
  for (double r : {7.0, 0.0, 1.5})
    EXPECT_NE(live_log_error([&](auto& l) { l[4]["reward"] = r; }).find("move 1: \"reward\" must be 2, 1 or -1"),
              std::string::npos)
        << r;
}

TEST(LiveLog, RefusesTraceAnglesNotOfTheRobot) {
  for (std::size_t n : {1u, 3u, 15u})
    EXPECT_EQ(live_log_error([&](auto& l) {
                nlohmann::json& row = l[4]["trace"][1];
                row = nlohmann::json(std::vector<double>(n + 1, 0.1));
              }),
              "session.jsonl:5: move 1: trace point 1 has " + std::to_string(n) +
                  (n == 1 ? " joint angle" : " joint angles") + "; the session's robot has 14");
  EXPECT_NE(live_log_error([](auto& l) { l[4]["trace"][0][4] = 50.0; })
                .find("move 1: trace point 0: joint 3 (counting from 0) is 50, not an angle within a full turn"),
            std::string::npos);
  EXPECT_NE(live_log_error([](auto& l) { l[4]["trace"][0][4] = "x"; })
                .find("trace point 0: joint 3 (counting from 0) is \"x\""),
            std::string::npos);
  EXPECT_NE(live_log_error([](auto& l) { l[3]["target"].erase(0); }).find("move 0: \"target\" has 13 joint angles"),
            std::string::npos);
  EXPECT_NE(live_log_error([](auto& l) { l[0]["session"]["poses"][2]["q"].push_back(0.0); })
                .find("session.jsonl:1: pose 'arms_out' has 15 joint angles"),
            std::string::npos);
  EXPECT_NE(live_log_error([](auto& l) { l[0]["session"]["poses"][1]["q"][0] = -50.0; })
                .find("session.jsonl:1: pose 'arms_up': joint 0 (counting from 0) is -50"),
            std::string::npos);
}

TEST(LiveLog, RefusesTimesBeforeTheSessionOrBeyondADay) {
  EXPECT_EQ(live_log_error([](auto& l) { l[3]["start"] = -5; }),
            "session.jsonl:4: move 0: \"start\" must be from 0 to 86400 s (24 h), got -5");
  EXPECT_NE(live_log_error([](auto& l) { l[5]["duration"] = 1e9; }).find("move 2: ends at 1000000010 s, more than"),
            std::string::npos);
  EXPECT_NE(live_log_error([](auto& l) { l[5]["duration"] = 0; }).find("move 2: \"duration\" must be above 0"),
            std::string::npos);
  EXPECT_EQ(live_log_error([](auto& l) { l[6]["end"] = 1e9; }),
            "session.jsonl:7: \"end\" must be from 0 to 86400 s (24 h), got 1e+09");
  EXPECT_NE(live_log_error([](auto& l) { l[5]["trace"][1][0] = 1e9; }).find("move 2: trace point 1: its time"),
            std::string::npos);
  for (double bpm : {0.0, -100.0, 1e300})
    EXPECT_NE(live_log_error([&](auto& l) { l[2]["tempo"] = bpm; }).find(":3: \"tempo\" must be above 0"),
              std::string::npos)
        << bpm;
}

TEST(LiveJson, ABeatIsExactlyThreeKeys) {
  const std::string line = json_line(LiveBeat{12.3456, 120.123, 0.4567, 11.0});
  EXPECT_EQ(line, R"({"beat":12.346,"bpm":120.12,"confidence":0.457})");
  const auto j = nlohmann::json::parse(json_line(LiveTempo{3.0, 100.0, 130.0, beat::TrackerState::context, 4}));
  EXPECT_FALSE(j.contains("beat"));
  EXPECT_EQ(j["tempo"], 130.0);
  std::ostringstream out;
  LiveConsole console(out, ConsoleFormat::json);
  console.on_beat(LiveBeat{1.0, 90.0, 0.5, 0.5});
  EXPECT_EQ(out.str(), "{\"beat\":1.0,\"bpm\":90.0,\"confidence\":0.5}\n");
}

TEST(TempoBands, GeometricBandsCoverTheRange) {
  TempoBands b;  // 40..240, 6 %
  EXPECT_EQ(b.count(), int(std::ceil(std::log(6.0) / std::log(1.06))));
  EXPECT_EQ(b.band_of(40.0), 0);
  EXPECT_EQ(b.band_of(10.0), 0);
  EXPECT_EQ(b.band_of(1000.0), b.count() - 1);
  for (double bpm : {45.0, 83.0, 111.89, 180.0}) {
    const int k = b.band_of(bpm);
    EXPECT_LE(b.lower(k), bpm);
    EXPECT_GT(b.upper(k), bpm);
    EXPECT_NEAR(b.upper(k) / b.lower(k), 1.06, 1e-12);
  }
}

TEST(LiveDance, BandTablesAreLearnedAtTheBandsFastestTempo) {
  // A learner that records the tempo it is asked for and returns a fresh table.
  const robot::PoseSet poses = robot::baxter_poses();
  std::vector<Bpm> asked;
  robot::KinematicBackend robot(robot::baxter());
  LiveDanceConfig cfg;
  cfg.learn_in_background = false;  // learned when a move needs it, on this thread
  LiveDancer dancer(robot, poses, cfg, [&](Bpm bpm) {
    asked.push_back(bpm);
    learn::LearningResult r;
    r.table = learn::QTable::for_poses(poses);
    r.rewards = {2.0, -1.0};
    return r;
  });
  Recorder rec;
  std::vector<LiveListener*> listeners{&rec};
  // Three beats at 100 BPM (one band), the next at 150 (another band).
  EXPECT_FALSE(dancer.on_beat({5.5, 100.0, 0.5, 5.0}, listeners));  // before context_s: nothing
  const auto first = dancer.on_beat({7.0, 100.0, 0.5, 6.0}, listeners);
  ASSERT_TRUE(first);
  EXPECT_NEAR(first->duration_s, 2.4, 1e-12);
  EXPECT_FALSE(dancer.on_beat({7.6, 100.0, 0.5, 7.0}, listeners)) << "a move is running";
  const auto second = dancer.on_beat({9.35, 150.0, 0.5, 9.0}, listeners);  // 0.05 s before the deadline (9.4)
  ASSERT_TRUE(second);
  EXPECT_DOUBLE_EQ(second->start_s, 9.4) << "cannot start before the previous deadline";
  EXPECT_NEAR(second->start_s + second->duration_s, 9.35 + 1.6, 1e-12) << "due 4 beats after its beat";
  const TempoBands& bands = cfg.bands;
  ASSERT_EQ(asked.size(), 2u);
  EXPECT_DOUBLE_EQ(asked[0], bands.upper(bands.band_of(100.0)));
  EXPECT_DOUBLE_EQ(asked[1], bands.upper(bands.band_of(150.0)));
  ASSERT_EQ(rec.learned.size(), 2u);
  EXPECT_DOUBLE_EQ(rec.learned[0].mean_reward, 0.5);
  EXPECT_EQ(dancer.bands_learned(), 2);
}

TEST(LiveDance, AMoveNeverStartsBeforeItIsScheduled) {
  // 60 BPM: a beat up to a quarter period after the previous deadline joins
  // the two moves (start at the deadline), but only while that deadline is
  // still ahead of the stream when the beat is announced.
  const robot::PoseSet poses = robot::baxter_poses();
  robot::KinematicBackend robot(robot::baxter());
  LiveDanceConfig cfg;
  cfg.learn_in_background = false;
  auto learner = [&](Bpm) {
    learn::LearningResult r;
    r.table = learn::QTable::for_poses(poses);
    r.rewards = {2.0};
    return r;
  };
  Recorder rec;
  std::vector<LiveListener*> listeners{&rec};
  {
    LiveDancer dancer(robot, poses, cfg, learner);
    ASSERT_TRUE(dancer.on_beat({7.0, 60.0, 0.5, 6.85}, listeners));  // due 11.0
    const auto joined = dancer.on_beat({11.1, 60.0, 0.5, 10.95}, listeners);
    ASSERT_TRUE(joined);
    EXPECT_DOUBLE_EQ(joined->start_s, 11.0) << "joined at the deadline";
  }
  robot::KinematicBackend robot2(robot::baxter());
  LiveDancer dancer(robot2, poses, cfg, learner);
  ASSERT_TRUE(dancer.on_beat({7.0, 60.0, 0.5, 6.85}, listeners));
  // The tempo slowed: the beat is announced after the deadline has passed.
  const auto late = dancer.on_beat({11.2, 60.0, 0.5, 11.05}, listeners);
  ASSERT_TRUE(late);
  EXPECT_GE(late->start_s, late->scheduled_at_s) << "a start in the past";
  EXPECT_DOUBLE_EQ(late->start_s, 11.2) << "on its beat";
  EXPECT_NEAR(late->start_s + late->duration_s, 15.2, 1e-12);
}

// A robot whose moves take real time: execute() blocks until the test opens
// the gate (so what the session does meanwhile does not depend on speed),
// and throws at move `fail_at` (a fault of the real robot).
class GatedBackend final : public robot::Backend {
 public:
  explicit GatedBackend(int fail_at = -1) : sim_(robot::baxter()), fail_at_(fail_at) {}
  std::string name() const override { return "gated"; }
  const robot::Model& model() const override { return sim_.model(); }
  robot::JointVector observe() override { return sim_.observe(); }
  void go_to(const robot::JointVector& q) override { sim_.go_to(q); }
  robot::MoveResult execute(const robot::MoveCommand& cmd) override {
    const int k = calls_++;
    thread_ = std::this_thread::get_id();  // before the flag the test waits on
    executing_.store(true);
    while (!open_.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    executing_.store(false);
    if (k == fail_at_) throw Error("gated backend", "the robot stopped (a fault)");
    return sim_.execute(cmd);
  }
  void stop() override { sim_.stop(); }
  void set_recording(double hz) override { sim_.set_recording(hz); }
  void open() { open_.store(true); }
  int calls() const { return calls_.load(); }
  bool executing() const { return executing_.load(); }
  std::thread::id thread() const { return thread_; }

 private:
  robot::KinematicBackend sim_;
  int fail_at_;
  std::atomic<int> calls_{0};
  std::atomic<bool> open_{false}, executing_{false};
  std::thread::id thread_;
};

LiveDanceConfig quick_dance() {
  LiveDanceConfig cfg;
  cfg.learning.moves = 200;
  cfg.learning.advanced_after = 100;
  cfg.learn_in_background = false;
  return cfg;
}

void push_track(const audio::SynthTrack& track, LiveSession& session, std::size_t from, std::size_t to) {
  for (std::size_t at = from; at < to; at += 512)
    session.push(std::span<const float>(track.samples).subspan(at, std::min<std::size_t>(512, to - at)));
}

TEST(LiveDance, ARealTimeRobotOnItsOwnThreadNeverHoldsUpTheBeats) {
  const audio::SynthTrack track = audio::synth_track({.bpm = 120, .duration_s = 20, .seed = 3});
  GatedBackend robot;
  LiveDancer dancer(robot, robot::baxter_poses(), quick_dance());
  LiveSession session;
  Recorder rec;
  session.add_listener(&rec);
  session.set_dancer(&dancer, /*own_thread=*/true);

  // The whole track goes in while the first move is still running: every
  // beat is reported on time, and no second move is started meanwhile.
  push_track(track, session, 0, track.samples.size());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!robot.executing() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(robot.executing()) << "no move started";
  EXPECT_NE(robot.thread(), std::this_thread::get_id()) << "the move runs on the dancer's thread";
  EXPECT_EQ(robot.calls(), 1);
  EXPECT_TRUE(rec.moves.empty()) << "a move is reported once it has run";
  EXPECT_GT(rec.times(15.0, 19.5).size(), 8u) << "beats to the end of the track while the robot moved";

  robot.open();
  session.finish();
  // Every move started was reported (none lost), beats still queued were
  // dropped at the end of the stream (a synchronous dancer makes ~6 moves
  // here), and nothing runs after finish().
  EXPECT_EQ(int(rec.moves.size()), robot.calls());
  EXPECT_LE(robot.calls(), 3);
  EXPECT_TRUE(rec.ended);
  ASSERT_FALSE(rec.moves.empty());
  EXPECT_GE(rec.moves[0].beat_s, 6.0);
  EXPECT_EQ(dancer.moves(), robot.calls());
}

TEST(LiveDance, AFaultOfTheRobotOnItsThreadReachesTheSessionAndEndsTheDance) {
  const audio::SynthTrack track = audio::synth_track({.bpm = 120, .duration_s = 30, .seed = 4});
  GatedBackend robot(/*fail_at=*/1);
  robot.open();
  LiveDancer dancer(robot, robot::baxter_poses(), quick_dance());
  LiveSession session;
  Recorder rec;
  session.add_listener(&rec);
  session.set_dancer(&dancer, true);
  std::string error;
  try {
    // Pushed in real-time-sized blocks with a pause, so the dancer's thread
    // gets to its moves while the stream goes on.
    for (std::size_t at = 0; at < track.samples.size(); at += 44100) {
      push_track(track, session, at, std::min(track.samples.size(), at + 44100));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (const Error& e) {
    error = e.what();
  }
  EXPECT_NO_THROW(session.finish()) << "the fault is reported once";
  EXPECT_NE(error.find("the robot stopped"), std::string::npos) << error;
  EXPECT_EQ(robot.calls(), 2) << "no move after the fault";
  EXPECT_EQ(rec.moves.size(), 1u);
  EXPECT_TRUE(rec.ended);
}

TEST(LiveDance, ANewBandIsLearnedInTheBackgroundWhileTheDanceGoesOn) {
  const robot::PoseSet poses = robot::baxter_poses();
  robot::KinematicBackend robot(robot::baxter());
  LiveDanceConfig cfg;  // background learning, the default
  std::atomic<int> calls{0};
  std::atomic<bool> release_first{false}, release{false};
  LiveDancer dancer(robot, poses, cfg, [&](Bpm) {
    // Each band's learning takes until the test lets it finish, so what the
    // dancer does meanwhile does not depend on how fast the thread runs.
    std::atomic<bool>& gate = calls++ == 0 ? release_first : release;
    while (!gate.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    learn::LearningResult r;
    r.table = learn::QTable::for_poses(poses);
    return r;
  });
  Recorder rec;
  std::vector<LiveListener*> listeners{&rec};
  const TempoBands& bands = cfg.bands;
  EXPECT_FALSE(dancer.on_beat({6.4, 100.0, 0.5, 6.0}, listeners)) << "no table yet: no move, no waiting";
  release_first.store(true);
  dancer.wait_for_learning(listeners);
  const auto first = dancer.on_beat({7.0, 100.0, 0.5, 6.0}, listeners);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->band, bands.band_of(100.0));
  dancer.on_tempo({8.0, 100.0, 150.0, beat::TrackerState::context, 4}, listeners);  // starts band(150), blocked
  const auto second = dancer.on_beat({9.4, 150.0, 0.5, 9.0}, listeners);
  ASSERT_TRUE(second) << "the dance did not wait for the new band";
  EXPECT_EQ(second->band, bands.band_of(100.0)) << "moves use the nearest learned band meanwhile";
  EXPECT_NEAR(second->duration_s, 1.6, 1e-12) << "at the new tempo already";
  release.store(true);
  dancer.wait_for_learning(listeners);
  const auto third = dancer.on_beat({11.0, 150.0, 0.5, 10.5}, listeners);
  ASSERT_TRUE(third);
  EXPECT_EQ(third->band, bands.band_of(150.0));
  EXPECT_EQ(calls.load(), 2);
  ASSERT_EQ(rec.learned.size(), 2u);
  EXPECT_EQ(rec.learned[1].band, bands.band_of(150.0));
}

}  // namespace
}  // namespace robodance::dance

namespace robodance::dance {
namespace {

// The live dancer checks its moves behind the gate the tables were learned
// behind: a collision margin the user set refuses a path live as it does
// in learning (it used to check live moves against the default margins).
TEST(LiveDance, TheUsersSafetyMarginsHoldLiveAsInLearning) {
  LiveDanceConfig cfg = quick_dance();
  cfg.learning.command.collision.margin_m = 0.12;
  const robot::Model model = robot::baxter();
  const robot::PoseSet poses = robot::baxter_poses();
  // The margin must matter: some pose pairs pass the default gate and not this one.
  auto refused = [&](const robot::JointVector& from, const robot::JointVector& to, const robot::CommandConfig& c) {
    try {
      robot::make_move_command(model, from, to, 0.0, 3.0, c);
      return false;
    } catch (const Error&) {
      return true;
    }
  };
  int only_by_margin = 0;
  for (const auto& a : poses.poses)
    for (const auto& b : poses.poses)
      if (&a != &b && !refused(a.q, b.q, {}) && refused(a.q, b.q, cfg.learning.command)) ++only_by_margin;
  ASSERT_GT(only_by_margin, 10) << "the test's margin refuses nothing the default does not";

  robot::KinematicBackend robot(model);
  LiveDancer dancer(robot, poses, cfg);
  LiveSession session;
  Recorder rec;
  session.add_listener(&rec);
  session.set_dancer(&dancer);
  const audio::SynthTrack track = audio::synth_track({.bpm = 80, .duration_s = 40, .seed = 3});
  push_track(track, session, 0, track.samples.size());
  session.finish();
  ASSERT_GE(rec.moves.size(), 5u);
  for (const LiveMove& m : rec.moves) {
    ASSERT_FALSE(m.trace.empty());
    EXPECT_FALSE(refused(m.trace.front().q, poses.poses[std::size_t(m.to)].q, cfg.learning.command))
        << "move " << m.index << " " << m.from_pose << " -> " << m.to_pose << " passed only the default gate";
  }
}

}  // namespace
}  // namespace robodance::dance
