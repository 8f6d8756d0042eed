// The live session's events as lines: on the console (text or JSON) and in
// the session log (JSON Lines, appended and flushed per event), and the log
// read back.
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <cmath>
#include <cstring>
#include <ctime>
#include <iostream>
#include <optional>
#include <sstream>
#include <nlohmann/json.hpp>

#include "robodance/dance/choreography.hpp"
#include "robodance/dance/clip.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/error.hpp"
#include "robodance/learn/move.hpp"
#include "robodance/util/fixed.hpp"
#include "robodance/util/read_file.hpp"
#include "robodance/util/warning.hpp"

namespace robodance::dance {
namespace {

using Json = nlohmann::ordered_json;

// Rounded to a decimal unit (1e-3, 0.01, ...) so the JSON shows the short
// decimal: dividing by the exact power of ten, not multiplying by the unit
// (0.3 stays 0.3, not 0.30000000000000004).
double round_to(double v, double unit) {
  const double scale = std::round(1.0 / unit);
  return std::round(v * scale) / scale;
}
double ms(double t_s) { return round_to(t_s, 1e-3); }

const char* state_name(beat::TrackerState s) { return s == beat::TrackerState::context ? "context" : "general"; }

Json joints(const robot::JointVector& q, double unit) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < q.size(); ++i) a.push_back(round_to(q[i], unit));
  return a;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string quoted(const char* key) { return std::string("\"") + key + "\""; }

// A number of the log, finite (a JSON 1e400 reads as infinity). Absent: the
// fallback, or an error when there is none.
double real(const Json& j, const char* key, const std::string& where, std::optional<double> fallback = std::nullopt) {
  if (!j.contains(key)) {
    if (fallback) return *fallback;
    throw Error(where, "no " + quoted(key));
  }
  const Json& v = j[key];
  if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error(where, quoted(key) + " is not a finite number");
  return v.get<double>();
}

// A time of the session [s]: from its start to at most a day later.
double stream_time(const Json& j, const char* key, const std::string& where,
                   std::optional<double> fallback = std::nullopt) {
  const double t = real(j, key, where, fallback);
  if (!(t >= 0.0 && t <= kMaxDanceLength_s))
    throw Error(where,
                quoted(key) + " must be from 0 to " + util::shortest(kMaxDanceLength_s) + " s (24 h), got " + util::shortest(t));
  return t;
}

// A tempo of the log [BPM]: 0 only where the log means "unknown".
double tempo(const Json& j, const char* key, const std::string& where, bool may_be_zero,
             std::optional<double> fallback = std::nullopt) {
  const double bpm = real(j, key, where, fallback);
  if (!((may_be_zero ? bpm >= 0.0 : bpm > 0.0) && bpm <= kMaxTempo_bpm))
    throw Error(where, quoted(key) + " must be " + (may_be_zero ? "from 0" : "above 0") + " and at most " +
                           util::shortest(kMaxTempo_bpm) + " BPM, got " + util::shortest(bpm));
  return bpm;
}

// Joint angles [rad] of the session's robot: `count` of them (the header
// poses'), none beyond a full turn. `first` skips a leading time.
robot::JointVector joints_of(const Json& a, Eigen::Index count, const std::string& where, const std::string& what,
                             std::size_t first = 0) {
  if (!a.is_array()) throw Error(where, what + " is not a list of joint angles");
  const Eigen::Index n = Eigen::Index(a.size()) - Eigen::Index(first);
  if (n != count)
    throw Error(where, what + " has " + std::to_string(std::max<Eigen::Index>(n, 0)) +
                           (n == 1 ? " joint angle" : " joint angles") + "; the session's robot has " +
                           std::to_string(count));
  robot::JointVector q(count);
  for (Eigen::Index i = 0; i < count; ++i) {
    const Json& v = a[std::size_t(i) + first];
    if (!v.is_number() || !(std::abs(v.get<double>()) <= kMaxJointAngle_rad))
      throw Error(where, what + ": joint " + std::to_string(i) + " (counting from 0) is " +
                             (v.is_number() ? util::shortest(v.get<double>()) : v.dump()) +
                             ", not an angle within a full turn (" + fmt("%.4g", kMaxJointAngle_rad) +
                             " rad) either way");
    q[i] = v.get<double>();
  }
  return q;
}

// A whole number of the log (a count, an index, a rate): nlohmann's get<int>()
// of 1e300 is undefined behaviour and of 2^32 + 1 a silent 1. Absent: the
// fallback, or an error when there is none.
int whole(const Json& j, const char* key, const std::string& where, std::optional<int> fallback = std::nullopt) {
  if (!j.contains(key)) {
    if (fallback) return *fallback;
    throw Error(where, std::string("no \"") + key + "\"");
  }
  const Json& v = j[key];
  const bool fits = v.is_number_unsigned() ? v.get<std::uint64_t>() <= std::uint64_t(INT_MAX)
                    : v.is_number_integer() ? v.get<std::int64_t>() >= INT_MIN && v.get<std::int64_t>() <= INT_MAX
                                            : false;
  if (!fits) throw Error(where, std::string("\"") + key + "\" is not a whole number of int's range");
  return int(v.get<std::int64_t>());
}

}  // namespace

// ---- JSON lines ----------------------------------------------------------

std::string json_line(const LiveBeat& b) {
  Json j;
  j["beat"] = ms(b.time_s);
  j["bpm"] = round_to(b.bpm, 0.01);
  j["confidence"] = round_to(b.confidence, 0.001);
  return j.dump();
}

std::string json_line(const LiveTempo& t) {
  Json j;
  j["tempo"] = round_to(t.bpm, 0.01);
  j["from"] = round_to(t.from_bpm, 0.01);
  j["at"] = ms(t.at_s);
  j["state"] = state_name(t.state);
  j["meter"] = t.meter;
  return j.dump();
}

std::string json_line(const LiveMove& m, bool with_trace) {
  Json j;
  j["move"] = m.index;
  j["start"] = ms(m.start_s);
  j["duration"] = ms(m.duration_s);
  j["on_beat"] = ms(m.beat_s);
  j["bpm"] = round_to(m.bpm, 0.01);
  j["band"] = m.band;
  j["from"] = m.from_pose;
  j["to"] = m.to_pose;
  j["reward"] = m.reward;
  j["reached"] = {m.reached[0], m.reached[1]};
  j["scheduled_at"] = ms(m.scheduled_at_s);
  if (!m.fault.empty()) j["fault"] = m.fault;
  if (with_trace) {
    j["target"] = joints(m.target, 1e-6);
    Json tr = Json::array();
    for (const robot::JointSample& s : m.trace) {
      Json row = Json::array();
      row.push_back(round_to(s.t_s, 1e-4));
      for (Eigen::Index i = 0; i < s.q.size(); ++i) row.push_back(round_to(s.q[i], 1e-5));
      tr.push_back(std::move(row));
    }
    j["trace"] = std::move(tr);
  }
  return j.dump();
}

std::string json_line(const LiveLearned& l) {
  Json j;
  j["learned"] = l.band;
  j["lower_bpm"] = round_to(l.lower_bpm, 0.01);
  j["upper_bpm"] = round_to(l.upper_bpm, 0.01);
  j["moves"] = l.moves;
  j["mean_reward"] = round_to(l.mean_reward, 0.001);
  j["ms"] = round_to(l.took_ms, 0.1);
  j["at"] = ms(l.at_s);
  return j.dump();
}

std::string json_warning(Seconds at_s, const std::string& message) {
  Json j;
  j["warning"] = message;
  j["at"] = ms(at_s);
  return j.dump();
}

std::string json_end(Seconds at_s, std::int64_t beats, int moves) {
  Json j;
  j["end"] = ms(at_s);
  j["beats"] = beats;
  j["moves"] = moves;
  return j.dump();
}

// ---- Console -------------------------------------------------------------

LiveConsole::LiveConsole(std::ostream& out, ConsoleFormat format, bool show_moves)
    : out_(out), format_(format), show_moves_(show_moves) {}

void LiveConsole::on_beat(const LiveBeat& b) {
  if (format_ == ConsoleFormat::json)
    out_ << json_line(b) << std::endl;
  else
    out_ << "beat   " << fmt("%9.3f s", b.time_s) << fmt("  %6.1f BPM", b.bpm) << fmt("  confidence %.2f", b.confidence)
         << std::endl;
}

void LiveConsole::on_tempo(const LiveTempo& t) {
  if (format_ == ConsoleFormat::json) {
    out_ << json_line(t) << std::endl;
    return;
  }
  out_ << "tempo  " << fmt("%9.3f s", t.at_s) << "  "
       << (t.from_bpm > 0.0 ? fmt("%.1f -> ", t.from_bpm) : std::string()) << fmt("%.1f BPM", t.bpm);
  if (t.meter > 0) out_ << " (" << t.meter << "/4)";
  out_ << std::endl;
}

void LiveConsole::on_move(const LiveMove& m) {
  if (!show_moves_) return;
  if (format_ == ConsoleFormat::json) {
    out_ << json_line(m, false) << std::endl;
    return;
  }
  out_ << "move   " << fmt("%9.3f s", m.start_s) << fmt("  %5.3f s  ", m.duration_s) << m.from_pose << " -> "
       << m.to_pose << fmt("  (%.1f BPM", m.bpm) << ", band " << m.band << ")" << fmt("  reward %+.0f", m.reward)
       << fmt("  scheduled %.2f s ahead", m.start_s - m.scheduled_at_s);
  if (!m.fault.empty()) out_ << "  fault: " << m.fault;
  out_ << std::endl;
}

void LiveConsole::on_learned(const LiveLearned& l) {
  if (!show_moves_) return;
  if (format_ == ConsoleFormat::json) {
    out_ << json_line(l) << std::endl;
    return;
  }
  out_ << "learn  " << fmt("%9.3f s", l.at_s) << fmt("  band %.1f", l.lower_bpm) << fmt("-%.1f BPM: ", l.upper_bpm)
       << l.moves << fmt(" moves in %.0f ms", l.took_ms) << fmt(", mean reward %+.2f", l.mean_reward) << std::endl;
}

void LiveConsole::on_warning(Seconds at_s, const std::string& message) {
  if (format_ == ConsoleFormat::json)
    out_ << json_warning(at_s, message) << std::endl;
  else
    util::warn(message);  // beside the beats on stdout, as every warning of the program
}

void LiveConsole::on_end(Seconds at_s) {
  if (format_ == ConsoleFormat::json) {
    Json j;
    j["end"] = ms(at_s);
    out_ << j.dump() << std::endl;
  } else {
    out_ << "end    " << fmt("%9.3f s", at_s) << std::endl;
  }
}

// ---- Log -------------------------------------------------------------------

LiveLogWriter::LiveLogWriter(const std::string& path, const LiveLogHeader& header) : path_(path) {
  // Appended line by line: a killed session must keep what it logged, and
  // every line is complete once flushed. The header goes to a temp file
  // first (renamed at the first event, the descriptor writing on), so a
  // session whose input never opens does not cost the user an older log.
  target_ = std::make_unique<util::AtomicFile>(path);
  file_ = std::fopen(target_->temp_path().c_str(), "w");
  if (!file_) throw Error(path, std::string("cannot write here (") + std::strerror(errno) + ")");
  Json h;
  h["version"] = header.version;
  h["input"] = header.input;
  h["sample_rate"] = header.sample_rate;
  h["backend"] = header.backend;
  h["beats_per_move"] = header.beats_per_move;
  h["started"] = header.started_unix_s > 0 ? header.started_unix_s : double(std::time(nullptr));
  Json poses = Json::array();
  for (const robot::Pose& p : header.poses) poses.push_back({{"name", p.name}, {"q", joints(p.q, 1e-9)}});
  h["poses"] = std::move(poses);
  Json j;
  j["session"] = std::move(h);
  write(j.dump());
}

LiveLogWriter::~LiveLogWriter() {
  if (file_) std::fclose(file_);
}

void LiveLogWriter::write(const std::string& s) {
  if (std::fputs(s.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF || std::fflush(file_) != 0)
    throw Error(path_, std::string("write error (") + std::strerror(errno) + ")");
}

void LiveLogWriter::line(const std::string& s) {
  write(s);
  if (target_) {  // the first event: the session has started
    target_->commit();
    target_.reset();
  }
}

void LiveLogWriter::on_beat(const LiveBeat& b) {
  ++beats_;
  line(json_line(b));
}
void LiveLogWriter::on_tempo(const LiveTempo& t) { line(json_line(t)); }
void LiveLogWriter::on_move(const LiveMove& m) {
  ++moves_;
  line(json_line(m, true));
}
void LiveLogWriter::on_learned(const LiveLearned& l) { line(json_line(l)); }
void LiveLogWriter::on_warning(Seconds at_s, const std::string& message) { line(json_warning(at_s, message)); }
void LiveLogWriter::on_end(Seconds at_s) { line(json_end(at_s, beats_, moves_)); }

LiveLog read_live_log(const std::string& path) {
  return parse_live_log(util::read_file(path, "session log", kMaxDanceFileBytes), path);
}

LiveLog parse_live_log(const std::string& content, const std::string& path) {
  LiveLog log;
  log.source = path;
  std::vector<std::string> lines;
  {
    std::istringstream in(content);
    for (std::string text; std::getline(in, text);) lines.push_back(text);
  }
  // A line is complete once its newline is written; a file not ending in one
  // was cut off mid-line.
  const bool last_complete = content.empty() || content.back() == '\n';
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::string& l = lines[n];
    if (l.empty()) continue;
    const std::string where = path + ":" + std::to_string(n + 1);
    Json j;
    try {
      j = Json::parse(l);
    } catch (const std::exception&) {
      if (n + 1 == lines.size() && !last_complete) {
        log.truncated = true;
        break;
      }
      throw Error(where, "not a JSON line");
    }
    try {
      if (!j.is_object()) throw Error(where, "not a JSON object");
      if (j.contains("session")) {
        const Json& h = j["session"];
        log.header.version = h.value("version", "");
        log.header.input = h.value("input", "");
        log.header.sample_rate = whole(h, "sample_rate", where, 0);
        log.header.backend = h.value("backend", "");
        log.header.beats_per_move = whole(h, "beats_per_move", where, 4);
        if (log.header.beats_per_move < 1) throw Error(where, "beats_per_move must be >= 1");
        log.header.started_unix_s = h.value("started", 0.0);
        // Every pose has the robot's joint count: the first one's.
        log.header.poses.clear();
        for (const Json& p : h.value("poses", Json::array())) {
          const std::string name = p.at("name").get<std::string>();
          const Json& q = p.at("q");
          if (!q.is_array() || q.empty()) throw Error(where, "pose '" + name + "' has no list of joint angles");
          const Eigen::Index count =
              log.header.poses.empty() ? Eigen::Index(q.size()) : log.header.poses.front().q.size();
          log.header.poses.push_back({name, joints_of(q, count, where, "pose '" + name + "'")});
        }
      } else if (j.contains("move")) {
        LiveMove m;
        m.index = whole(j, "move", where);
        const std::string at = where + ": move " + std::to_string(m.index);
        m.start_s = stream_time(j, "start", at);
        m.duration_s = real(j, "duration", at);
        if (!(m.duration_s > 0.0)) throw Error(at, "\"duration\" must be above 0 s, got " + util::shortest(m.duration_s));
        if (m.start_s + m.duration_s > kMaxDanceLength_s)
          throw Error(at, "ends at " + util::shortest(m.start_s + m.duration_s) + " s, more than " +
                              util::shortest(kMaxDanceLength_s) + " s (24 h) into the session");
        m.beat_s = real(j, "on_beat", at, m.start_s);
        if (j.contains("bpm")) m.bpm = tempo(j, "bpm", at, false);
        m.band = whole(j, "band", where, -1);
        // The poses are the header's: their names, and their joint count is the robot's.
        const std::vector<robot::Pose>& poses = log.header.poses;
        auto pose_of = [&](const char* key, std::string& name) {
          if (!j.contains(key) || !j[key].is_string()) throw Error(at, "no string " + quoted(key));
          name = j[key].get<std::string>();
          const auto it =
              std::find_if(poses.begin(), poses.end(), [&](const robot::Pose& p) { return p.name == name; });
          if (it == poses.end())
            throw Error(at, quoted(key) + " pose '" + name + "' is not one of the session's " +
                                std::to_string(poses.size()) + " poses");
          return int(it - poses.begin());
        };
        m.from = pose_of("from", m.from_pose);
        m.to = pose_of("to", m.to_pose);
        m.reward = real(j, "reward", at);
        if (!learn::is_reward(m.reward))
          throw Error(at, "\"reward\" must be 2, 1 or -1 (the paper's), got " + util::shortest(m.reward));
        if (j.contains("reached")) m.reached = {j["reached"].at(0).get<bool>(), j["reached"].at(1).get<bool>()};
        m.scheduled_at_s = real(j, "scheduled_at", at, 0.0);
        m.fault = j.value("fault", "");
        if (!log.moves.empty()) {
          const LiveMove& prev = log.moves.back();
          if (leaves_arms_on_its_pose(prev.reward, false, !prev.fault.empty()) && m.from != prev.to)
            throw Error(at, "\"from\" is '" + m.from_pose + "', but the previous move left the arms on '" +
                                prev.to_pose + "' (it earned +2)");
        }
        const Eigen::Index count = poses.front().q.size();
        if (j.contains("target")) m.target = joints_of(j["target"], count, at, "\"target\"");
        const Json trace = j.value("trace", Json::array());
        for (std::size_t k = 0; k < trace.size(); ++k) {
          const Json& row = trace[k];
          const std::string point = "trace point " + std::to_string(k);
          if (!row.is_array() || row.empty()) throw Error(at, point + " is not a list [time, angles...]");
          robot::JointSample s;
          s.t_s = row[0].is_number() ? row[0].get<double>() : -1.0;
          if (!(s.t_s >= 0.0 && s.t_s <= kMaxDanceLength_s))
            throw Error(at, point + ": its time must be from 0 to " + util::shortest(kMaxDanceLength_s) + " s (24 h), got " +
                                row[0].dump());
          s.q = joints_of(row, count, at, point, 1);
          m.trace.push_back(std::move(s));
        }
        log.moves.push_back(std::move(m));
      } else if (j.contains("tempo")) {
        LiveTempo t;
        t.bpm = tempo(j, "tempo", where, false);
        t.from_bpm = tempo(j, "from", where, true, 0.0);
        t.at_s = stream_time(j, "at", where, 0.0);
        t.state = j.value("state", "") == "context" ? beat::TrackerState::context : beat::TrackerState::general;
        t.meter = whole(j, "meter", where, 0);
        log.tempo.push_back(t);
      } else if (j.contains("learned")) {
        LiveLearned x;
        x.band = whole(j, "learned", where);
        x.lower_bpm = j.value("lower_bpm", 0.0);
        x.upper_bpm = j.value("upper_bpm", 0.0);
        x.moves = whole(j, "moves", where, 0);
        x.mean_reward = j.value("mean_reward", 0.0);
        x.took_ms = j.value("ms", 0.0);
        x.at_s = j.value("at", 0.0);
        log.learned.push_back(x);
      } else if (j.contains("warning")) {
        log.warnings.push_back(j.at("warning").get<std::string>());
      } else if (j.contains("end")) {
        log.end_s = stream_time(j, "end", where);  // the video's length
      } else if (j.contains("beat")) {
        log.beats.push_back({real(j, "beat", where), j.value("bpm", 0.0), j.value("confidence", 0.0), 0.0});
      } else {
        throw Error(where, "unknown event (first key '" + (j.empty() ? std::string() : j.begin().key()) + "')");
      }
    } catch (const nlohmann::json::exception& e) {
      throw Error(where, std::string("bad event (") + e.what() + ")");
    }
  }
  return log;
}

MotionClip motion_clip(const LiveLog& log) {
  MotionClip clip;
  clip.source = log.source;
  for (const LiveBeat& b : log.beats) clip.beats_s.push_back(b.time_s);
  for (const LiveMove& m : log.moves) {
    for (const robot::JointSample& s : m.trace)
      if (clip.motion.empty() || s.t_s > clip.motion.back().t_s) clip.motion.push_back(s);
    clip.poses.push_back({m.start_s, m.to_pose});
  }
  clip.bpm = !log.tempo.empty() ? log.tempo.back().bpm : 0.0;
  // The tempo as the session heard it change, and its meter once known
  // (bars are counted from the first move: the log has no downbeats).
  for (const LiveTempo& t : log.tempo) {
    if (t.bpm > 0.0) clip.tempo.push_back({t.at_s, t.bpm});
    if (t.meter > 0) clip.meter = t.meter;
  }
  clip.beats_per_move = log.header.beats_per_move;
  clip.duration_s = log.end_s.value_or(0.0);
  return clip;
}

}  // namespace robodance::dance
