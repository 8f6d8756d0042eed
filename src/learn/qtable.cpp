#include "robodance/learn/qtable.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "robodance/error.hpp"
#include "robodance/util/atomic_file.hpp"
#include "robodance/util/check.hpp"
#include "robodance/util/extension.hpp"
#include "robodance/util/fixed.hpp"
#include "robodance/util/read_file.hpp"

namespace robodance::learn {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "robodance-qtable";
constexpr int kVersion = 1;

std::string read_file(const std::string& path) {
  // Values, visits and reward sums of 2000 poses take about 200 MB of JSON.
  constexpr std::size_t kMaxBytes = std::size_t(256) << 20;
  return util::read_file(path, "Q table file", kMaxBytes);
}

void check_names(const std::vector<std::string>& names, const std::string& what) {
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (n.empty()) throw Error(what, "a pose name is empty");
    if (!seen.insert(n).second) throw Error(what, "pose name '" + n + "' appears twice");
  }
}

void check_finite(const QTable& t, const std::string& what) {
  for (int s = 0; s < t.size(); ++s)
    for (int a = 0; a < t.size(); ++a)
      if (!std::isfinite(t.value(s, a)))
        throw Error(what, "Q(" + t.pose_names()[std::size_t(s)] + ", " + t.pose_names()[std::size_t(a)] +
                              ") is not a finite number");
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

}  // namespace

QTable::QTable(std::vector<std::string> pose_names, std::string fingerprint, double initial)
    : n_(int(pose_names.size())), names_(std::move(pose_names)), fingerprint_(std::move(fingerprint)), initial_(initial) {
  util::require(std::isfinite(initial), "Q table", "the initial value", "finite", initial);
  check_names(names_, "Q table");
  q_.assign(std::size_t(n_) * std::size_t(n_), initial);
  visits_.assign(q_.size(), 0);
  reward_sum_.assign(q_.size(), 0.0);
}

void QTable::record(int s, int a, double reward) {
  const std::size_t i = index(s, a);
  util::require(std::isfinite(reward), "Q table", "a reward", "finite", reward);
  ++visits_[i];
  reward_sum_[i] += reward;
}

void QTable::set_observations(int s, int a, int visits, double reward_sum) {
  const std::size_t i = index(s, a);
  util::require(visits >= 0, "Q table", "visits", ">= 0", visits);
  util::require(std::isfinite(reward_sum), "Q table", "reward_sum", "finite", reward_sum);
  visits_[i] = visits;
  reward_sum_[i] = reward_sum;
}

double QTable::mean_reward(int s, int a) const {
  const std::size_t i = index(s, a);
  return visits_[i] ? reward_sum_[i] / visits_[i] : 0.0;
}

bool QTable::has_observations() const {
  return std::any_of(visits_.begin(), visits_.end(), [](int v) { return v > 0; });
}

QTable QTable::for_poses(const robot::PoseSet& poses, double initial) {
  std::vector<std::string> names;
  for (const robot::Pose& p : poses.poses) names.push_back(p.name);
  return QTable(std::move(names), poses.fingerprint(), initial);
}

std::size_t QTable::index(int s, int a) const {
  if (s < 0 || s >= n_ || a < 0 || a >= n_)
    throw Error("Q table", "Q(" + std::to_string(s) + ", " + std::to_string(a) + ") is outside the " +
                               std::to_string(n_) + " x " + std::to_string(n_) + " table");
  return std::size_t(s) * std::size_t(n_) + std::size_t(a);
}

int QTable::best_action(int s) const {
  int best = -1;
  for (int a = 0; a < n_; ++a)
    if (a != s && (best < 0 || value(s, a) > value(s, best))) best = a;
  return best;
}

double QTable::max_value(int s) const {
  const int a = best_action(s);
  if (a < 0) throw Error("Q table", "a table of fewer than 2 poses has no actions");
  return value(s, a);
}

void QTable::check_matches(const robot::PoseSet& poses, const std::string& what) const {
  std::vector<std::string> names;
  for (const robot::Pose& p : poses.poses) names.push_back(p.name);
  if (n_ != poses.size())
    throw Error(what, "made for another pose set (" + std::to_string(n_) + " poses, the pose set has " +
                          std::to_string(poses.size()) + ")");
  if (names != names_) throw Error(what, "made for another pose set (the pose names differ)");
  if (!fingerprint_.empty() && fingerprint_ != poses.fingerprint())
    throw Error(what, "made for another pose set (fingerprint " + fingerprint_ + ", the poses have " +
                          poses.fingerprint() + ")");
}

void save_json(const QTable& table, const std::string& path) {
  check_finite(table, path);
  // Written by hand rather than through json::dump so that every value keeps
  // its shortest round-trip form and a row stays on one line.
  std::ostringstream out;
  out << "{\n  \"format\": \"" << kFormat << "\",\n  \"version\": " << kVersion << ",\n  \"poses\": [";
  for (int i = 0; i < table.size(); ++i) out << (i ? ", " : "") << json(table.pose_names()[std::size_t(i)]).dump();
  out << "],\n  \"fingerprint\": " << json(table.fingerprint()).dump() << ",\n  \"initial_value\": "
      << util::shortest(table.initial_value()) << ",\n  \"params\": {";
  bool first = true;
  for (const auto& [k, v] : table.params()) {
    if (!std::isfinite(v)) throw Error(path, "learning parameter '" + k + "' is not a finite number");
    out << (first ? "" : ", ") << json(k).dump() << ": " << util::shortest(v);
    first = false;
  }
  out << "},\n  \"values\": [\n";
  for (int s = 0; s < table.size(); ++s) {
    out << "    [";
    for (int a = 0; a < table.size(); ++a) out << (a ? ", " : "") << util::shortest(table.value(s, a));
    out << "]" << (s + 1 < table.size() ? "," : "") << "\n";
  }
  out << "  ]";
  if (table.has_observations()) {
    out << ",\n  \"visits\": [\n";
    for (int s = 0; s < table.size(); ++s) {
      out << "    [";
      for (int a = 0; a < table.size(); ++a) out << (a ? ", " : "") << table.visits(s, a);
      out << "]" << (s + 1 < table.size() ? "," : "") << "\n";
    }
    out << "  ],\n  \"reward_sums\": [\n";
    for (int s = 0; s < table.size(); ++s) {
      out << "    [";
      for (int a = 0; a < table.size(); ++a) out << (a ? ", " : "") << util::shortest(table.reward_sum(s, a));
      out << "]" << (s + 1 < table.size() ? "," : "") << "\n";
    }
    out << "  ]";
  }
  out << "\n}\n";
  util::write_text_atomic(path, out.str());
}

QTable load_json(const std::string& path) { return parse_json(read_file(path), path); }

QTable parse_json(const std::string& text, const std::string& path) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw Error(path, "not a JSON Q table (parse error at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception& e) {  // e.g. a number too large for a double
    throw Error(path, std::string("not a JSON Q table (") + e.what() + ")");
  }
  // Compared as JSON: value("format", std::string()) throws on a number.
  if (!j.is_object() || !j.contains("format") || j["format"] != kFormat)
    throw Error(path, std::string("not a Q table (no \"format\": \"") + kFormat + "\")");
  // Compared as JSON: get<int>() would take 2^32 + 1 for version 1.
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != kVersion)
    throw Error(path, "unsupported Q table version (expected " + std::to_string(kVersion) + ")");
  if (!j.contains("poses") || !j["poses"].is_array()) throw Error(path, "no \"poses\" list");
  std::vector<std::string> names;
  for (const json& n : j["poses"]) {
    if (!n.is_string()) throw Error(path, "a pose name is not a string");
    names.push_back(n.get<std::string>());
  }
  check_names(names, path);
  std::string fingerprint;
  if (j.contains("fingerprint")) {
    if (!j["fingerprint"].is_string()) throw Error(path, "\"fingerprint\" is not a string");
    fingerprint = j["fingerprint"].get<std::string>();
  }
  double initial = kInitialQ;
  if (j.contains("initial_value")) {
    if (!j["initial_value"].is_number()) throw Error(path, "\"initial_value\" is not a number");
    initial = j["initial_value"].get<double>();
  }
  const int n = int(names.size());
  if (!j.contains("values") || !j["values"].is_array()) throw Error(path, "no \"values\" table");
  const json& v = j["values"];
  if (v.size() != names.size())
    throw Error(path, "\"values\" has " + std::to_string(v.size()) + " rows, expected " + std::to_string(n) +
                          " (one per pose)");
  // Every row's size before the n x n table is allocated: a short file
  // naming many poses must not ask for gigabytes.
  for (int s = 0; s < n; ++s) {
    const json& row = v[std::size_t(s)];
    if (!row.is_array() || row.size() != names.size())
      throw Error(path, "row " + std::to_string(s) + " ('" + names[std::size_t(s)] + "') does not have " +
                            std::to_string(n) + " values");
  }
  QTable t(names, fingerprint, std::isfinite(initial) ? initial : kInitialQ);
  for (int s = 0; s < n; ++s) {
    const json& row = v[std::size_t(s)];
    for (int a = 0; a < n; ++a) {
      const json& x = row[std::size_t(a)];
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        throw Error(path, "Q(" + names[std::size_t(s)] + ", " + names[std::size_t(a)] + ") is not a finite number");
      t.set(s, a, x.get<double>());
    }
  }
  if (j.contains("visits") || j.contains("reward_sums")) {
    const json* vis = j.contains("visits") ? &j["visits"] : nullptr;
    const json* sums = j.contains("reward_sums") ? &j["reward_sums"] : nullptr;
    if (!vis || !sums || !vis->is_array() || !sums->is_array() || int(vis->size()) != n || int(sums->size()) != n)
      throw Error(path, "\"visits\" and \"reward_sums\" must both be " + std::to_string(n) + " x " + std::to_string(n));
    for (int s = 0; s < n; ++s) {
      const json &vr = (*vis)[std::size_t(s)], &sr = (*sums)[std::size_t(s)];
      if (!vr.is_array() || !sr.is_array() || int(vr.size()) != n || int(sr.size()) != n)
        throw Error(path, "\"visits\" and \"reward_sums\" must both be " + std::to_string(n) + " x " + std::to_string(n));
      for (int a = 0; a < n; ++a) {
        const json &cnt = vr[std::size_t(a)], &r = sr[std::size_t(a)];
        if (!cnt.is_number_integer() || cnt.get<long long>() < 0 || cnt.get<long long>() > 1000000000)
          throw Error(path, "visits of (" + names[std::size_t(s)] + ", " + names[std::size_t(a)] + ") is not a count");
        if (!r.is_number() || !std::isfinite(r.get<double>()))
          throw Error(path, "reward sum of (" + names[std::size_t(s)] + ", " + names[std::size_t(a)] + ") is not a finite number");
        const int count = int(cnt.get<long long>());
        if (count == 0 && r.get<double>() != 0.0)
          throw Error(path, "reward sum of (" + names[std::size_t(s)] + ", " + names[std::size_t(a)] + ") without visits");
        t.set_observations(s, a, count, r.get<double>());
      }
    }
  }
  if (j.contains("params")) {
    if (!j["params"].is_object()) throw Error(path, "\"params\" is not an object");
    for (const auto& [k, x] : j["params"].items()) {
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        throw Error(path, "learning parameter '" + k + "' is not a finite number");
      t.params()[k] = x.get<double>();
    }
  }
  return t;
}

void save_csv(const QTable& table, const std::string& path) {
  check_finite(table, path);
  std::ostringstream out;
  out << "state";
  for (const std::string& n : table.pose_names()) {
    if (n.find_first_of(",\"\n\r") != std::string::npos)
      throw Error(path, "pose name '" + n + "' cannot be written to a CSV file");
    out << ',' << n;
  }
  out << '\n';
  for (int s = 0; s < table.size(); ++s) {
    out << table.pose_names()[std::size_t(s)];
    for (int a = 0; a < table.size(); ++a) out << ',' << util::shortest(table.value(s, a));
    out << '\n';
  }
  util::write_text_atomic(path, out.str());
}

QTable load_csv(const std::string& path) { return parse_csv(read_file(path), path); }

QTable parse_csv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto next_line = [&]() -> bool {
    while (std::getline(in, line)) {
      ++line_no;
      if (!trim(line).empty()) return true;
    }
    return false;
  };
  if (!next_line()) throw Error(path, "empty Q table file");
  std::vector<std::string> header = split_csv(trim(line));
  if (header.empty() || header[0] != "state")
    throw Error(path + ":" + std::to_string(line_no), "not a Q table CSV (the header must start with 'state')");
  std::vector<std::string> names(header.begin() + 1, header.end());
  check_names(names, path + ":" + std::to_string(line_no));
  // n rows of n values hold at least n * n commas: a short file naming many
  // poses must not ask for an n x n table of gigabytes.
  const auto commas = std::size_t(std::count(text.begin(), text.end(), ','));
  if (!names.empty() && commas / names.size() < names.size())
    throw Error(path, "too short for " + std::to_string(names.size()) + " rows of " + std::to_string(names.size()) +
                          " values");
  QTable t(names, "", kInitialQ);
  const int n = t.size();
  int s = 0;
  while (next_line()) {
    const std::string at = path + ":" + std::to_string(line_no);
    const std::vector<std::string> cells = split_csv(trim(line));
    if (s >= n) throw Error(at, "more rows than the " + std::to_string(n) + " poses of the header");
    if (int(cells.size()) != n + 1)
      throw Error(at, "row '" + cells[0] + "' has " + std::to_string(int(cells.size()) - 1) + " values, expected " +
                          std::to_string(n));
    if (cells[0] != names[std::size_t(s)])
      throw Error(at, "row " + std::to_string(s + 1) + " is '" + cells[0] + "', expected '" + names[std::size_t(s)] + "'");
    for (int a = 0; a < n; ++a) {
      const std::string& c = cells[std::size_t(a + 1)];
      double v = 0.0;
      const auto r = std::from_chars(c.data(), c.data() + c.size(), v);
      if (c.empty() || r.ec != std::errc() || r.ptr != c.data() + c.size() || !std::isfinite(v))
        throw Error(at, "Q(" + names[std::size_t(s)] + ", " + names[std::size_t(a)] + ") = '" + c +
                            "' is not a finite number");
      t.set(s, a, v);
    }
    ++s;
  }
  if (s != n) throw Error(path, std::to_string(s) + " rows, expected " + std::to_string(n) + " (one per pose)");
  return t;
}

namespace {
// Whatever the case: Q.CSV, from a system that names files so, is CSV.
bool is_csv(const std::string& path) { return util::has_extension(path, ".csv"); }
}  // namespace

void save_qtable(const QTable& table, const std::string& path) {
  if (is_csv(path))
    save_csv(table, path);
  else
    save_json(table, path);
}

QTable load_qtable(const std::string& path, const robot::PoseSet& poses) {
  QTable t = is_csv(path) ? load_csv(path) : load_json(path);
  t.check_matches(poses, path);
  return t;
}

}  // namespace robodance::learn
