#include "robodance/dance/export.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/learn/move.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/check.hpp"
#include "robodance/util/fixed.hpp"
#include "robodance/util/read_file.hpp"

namespace robodance::dance {
namespace {

using ojson = nlohmann::ordered_json;

std::string number(double v) {  // shortest text that reads back as the same double
  if (!std::isfinite(v)) throw Error("export", "a value to write is not a finite number");
  return util::shortest(v);
}

ojson reward_json(double r) {  // +2 stays "2", as in the paper
  return r == std::floor(r) && std::abs(r) < 1e9 ? ojson(static_cast<long long>(r)) : ojson(r);
}

double get_number(const ojson& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) throw Error(where, std::string("no number \"") + key + "\"");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) throw Error(where, std::string("\"") + key + "\" is not a finite number");
  return v;
}

std::string get_string(const ojson& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_string()) throw Error(where, std::string("no string \"") + key + "\"");
  return j[key].get<std::string>();
}

}  // namespace

void write_choreography(const Choreography& c, const std::string& path) {
  std::ostringstream out;
  out << "{\n  \"bpm\": " << number(c.bpm) << ",\n  \"beats_per_move\": " << c.beats_per_move << ",\n  \"moves\": [";
  for (std::size_t i = 0; i < c.moves.size(); ++i) {
    const DanceMove& m = c.moves[i];
    ojson j;
    j["start"] = m.start_s;
    j["end"] = m.end_s;
    j["from"] = m.from_name;
    j["to"] = m.to_name;
    j["reward"] = reward_json(m.reward);
    if (m.held) j["held"] = true;
    if (!m.fault.empty()) j["fault"] = m.fault;
    if (!std::isfinite(m.start_s) || !std::isfinite(m.end_s)) throw Error(path, "a move time is not finite");
    out << (i ? ",\n    " : "\n    ") << j.dump();
  }
  out << (c.moves.empty() ? "" : "\n  ") << "],\n";
  ojson rest;
  rest["policy"] = to_string(c.policy);
  rest["poses"] = c.pose_names;
  rest["duration"] = c.duration_s;
  rest["backend"] = c.backend;
  rest["fraction_plus2"] = c.fraction_with_reward(2.0);
  rest["distinct_poses"] = c.distinct_poses();
  std::size_t k = 0;
  for (auto it = rest.begin(); it != rest.end(); ++it, ++k)
    out << "  " << ojson(it.key()).dump() << ": " << it.value().dump() << (k + 1 < rest.size() ? ",\n" : "\n");
  out << "}\n";
  util::write_text_atomic(path, out.str());
}

Choreography read_choreography(const std::string& path) {
  return parse_choreography(util::read_file(path, "choreography file", kMaxDanceFileBytes), path);
}

Choreography parse_choreography(const std::string& text, const std::string& path) {
  ojson j;
  try {
    j = ojson::parse(text);
  } catch (const ojson::parse_error& e) {
    throw Error(path, "not a JSON choreography (parse error at byte " + std::to_string(e.byte) + ")");
  } catch (const ojson::exception& e) {
    throw Error(path, std::string("not a JSON choreography (") + e.what() + ")");
  }
  if (!j.is_object()) throw Error(path, "not a choreography (expected a JSON object)");
  Choreography c;
  c.source = path;
  c.bpm = get_number(j, "bpm", path);
  if (!(c.bpm > 0.0 && c.bpm <= kMaxTempo_bpm))
    throw Error(path, "\"bpm\" must be above 0 and at most " + util::shortest(kMaxTempo_bpm) + ", got " + util::shortest(c.bpm));
  const double bpm_beats = get_number(j, "beats_per_move", path);
  // The upper bound: int(2e13) would be undefined behaviour.
  if (bpm_beats != std::floor(bpm_beats) || bpm_beats < 1 || bpm_beats > 1e6)
    throw Error(path, "\"beats_per_move\" must be a whole number from 1 to 1000000");
  c.beats_per_move = int(bpm_beats);
  if (j.contains("policy") && j["policy"].is_string()) {
    try {
      c.policy = parse_policy(j["policy"].get<std::string>());
    } catch (const Error& e) {
      throw Error(path, e.what());  // the file first, as every error of the file
    }
  }
  if (j.contains("duration")) {
    // The video's length when it is there: bounded like the moves.
    c.duration_s = get_number(j, "duration", path);
    if (!(c.duration_s >= 0.0 && c.duration_s <= kMaxDanceLength_s))
      throw Error(path, "\"duration\" must be from 0 to " + util::shortest(kMaxDanceLength_s) + " s (24 h), got " +
                            util::shortest(c.duration_s));
  }
  if (j.contains("backend") && j["backend"].is_string()) c.backend = j["backend"].get<std::string>();
  if (j.contains("poses")) {
    if (!j["poses"].is_array()) throw Error(path, "\"poses\" must be a list of pose names");
    for (const ojson& p : j["poses"]) {
      if (!p.is_string()) throw Error(path, "\"poses\" must be a list of pose names, not " + p.dump());
      c.pose_names.push_back(p.get<std::string>());
    }
  }
  if (!j.contains("moves") || !j["moves"].is_array()) throw Error(path, "no \"moves\" list");
  // The writer lists every pose of the set danced, so a move may name only
  // those; a file without "poses" has its names collected as they come.
  const bool listed = !c.pose_names.empty();
  auto index_of = [&](const std::string& name, const char* key, const std::string& where) {
    for (std::size_t i = 0; i < c.pose_names.size(); ++i)
      if (c.pose_names[i] == name) return int(i);
    if (listed) throw Error(where, std::string("\"") + key + "\" pose '" + name + "' is not in the file's \"poses\"");
    c.pose_names.push_back(name);
    return int(c.pose_names.size()) - 1;
  };
  for (std::size_t i = 0; i < j["moves"].size(); ++i) {
    const ojson& m = j["moves"][i];
    const std::string where = path + ": move " + std::to_string(i);
    if (!m.is_object()) throw Error(where, "not an object");
    DanceMove d;
    d.start_s = get_number(m, "start", where);
    d.end_s = get_number(m, "end", where);
    d.from_name = get_string(m, "from", where);
    d.to_name = get_string(m, "to", where);
    d.reward = get_number(m, "reward", where);
    if (d.start_s < 0.0)
      throw Error(where, "\"start\" must be at least 0 s (times are from the start of the track), got " +
                             util::shortest(d.start_s));
    if (!(d.end_s > d.start_s)) throw Error(where, "ends before it starts");
    if (d.end_s > kMaxDanceLength_s)
      throw Error(where,
                  "\"end\" must be at most " + util::shortest(kMaxDanceLength_s) + " s (24 h), got " + util::shortest(d.end_s));
    if (!c.moves.empty() && d.start_s < c.moves.back().end_s - 1e-9) throw Error(where, "starts before the previous move ends");
    if (!learn::is_reward(d.reward))
      throw Error(where, "\"reward\" must be 2, 1 or -1 (the paper's), got " + util::shortest(d.reward));
    d.from = index_of(d.from_name, "from", where);
    d.to = index_of(d.to_name, "to", where);
    if (m.contains("held") && !m["held"].is_boolean()) throw Error(where, "\"held\" must be true or false");
    if (m.contains("fault") && !m["fault"].is_string()) throw Error(where, "\"fault\" must be a string");
    d.held = m.value("held", false);
    d.fault = m.value("fault", std::string());
    // A held move leaves the arms where they are and scores as a refusal.
    if (d.held && d.to != d.from) throw Error(where, "a held move stays put: \"to\" must be its \"from\"");
    if (d.held && d.reward != learn::reward_of(learn::Outcome::refused))
      throw Error(where, "a held move's \"reward\" is -1, got " + util::shortest(d.reward));
    if (!c.moves.empty()) {
      const DanceMove& prev = c.moves.back();
      if (leaves_arms_on_its_pose(prev.reward, prev.held, !prev.fault.empty()) && d.from != prev.to)
        throw Error(where, "\"from\" is '" + d.from_name + "', but the previous move left the arms on '" +
                               prev.to_name + "' (" + (prev.held ? "it held" : "it earned +2") + ")");
    }
    d.outcome = d.held ? learn::Outcome::refused
                : d.reward >= 2.0 ? learn::Outcome::both
                : d.reward >= 1.0 ? learn::Outcome::one
                                  : learn::Outcome::neither;
    c.moves.push_back(std::move(d));
  }
  return c;
}

void write_trajectory_csv(const Choreography& c, const std::string& path) {
  if (c.trace.empty()) throw Error(path, "the dance has no recorded trajectory (recording was off)");
  std::string out = "time";
  for (const std::string& n : c.joint_names) {
    out += ',';
    out += n;
  }
  out += '\n';
  for (const robot::JointSample& s : c.trace) {
    util::check_size(path, "a trace sample needs", c.joint_names.size(), std::size_t(s.q.size()),
                     "joint angles (one per joint name)");
    out += number(s.t_s);
    for (Eigen::Index i = 0; i < s.q.size(); ++i) {
      out += ',';  // (not "," + number(): GCC 12 warns falsely on it, -Wrestrict)
      out += number(s.q[i]);
    }
    out += '\n';
  }
  util::write_text_atomic(path, out);
}

void write_learning_curve_csv(const learn::LearningResult& r, const std::string& path) {
  std::string out = "move,state,action,reward,moving_average\n";
  const auto& names = r.table.pose_names();
  for (std::size_t m = 0; m < r.rewards.size(); ++m) {
    for (const std::string& cell : {std::to_string(m + 1), names.at(std::size_t(r.states[m])),
                                     names.at(std::size_t(r.actions[m])), number(r.rewards[m]), number(r.moving_average[m])}) {
      out += cell;
      out += ',';
    }
    out.back() = '\n';
  }
  util::write_text_atomic(path, out);
}

}  // namespace robodance::dance
