// The text files a user hands robodance: poses, Q tables, choreographies,
// session logs, URDFs. Each parser has an in-memory entry point that its path
// function calls, so the input never touches the disk.
#include <optional>
#include <sstream>
#include <string>

#include "harness.hpp"
#include "robodance/dance/export.hpp"
#include "robodance/dance/live.hpp"
#include "robodance/learn/qtable.hpp"
#include "robodance/robot/model.hpp"
#include "robodance/robot/poses.hpp"

namespace robodance::fuzz {
namespace {

std::string text(Bytes data) { return std::string(reinterpret_cast<const char*>(data.data()), data.size()); }

const robot::Model& baxter() {
  static const robot::Model model = robot::baxter();
  return model;
}

// A table that parses is then checked against Baxter's poses, as
// load_qtable() does; that check refusing it is still an accepted parse.
bool qtable(Bytes data, learn::QTable (*parse)(const std::string&, const std::string&), const char* name) {
  static const robot::PoseSet poses = robot::baxter_poses();
  std::optional<learn::QTable> table;
  if (!accepts([&] { table = parse(text(data), name); })) return false;
  accepts([&] { table->check_matches(poses, name); });
  return true;
}

}  // namespace

bool poses(Bytes data) {
  quiet_warnings();
  const robot::Model& model = baxter();
  return accepts([&] {
    std::istringstream in(text(data));
    robot::read_poses(in, "poses.txt", model);
  });
}

bool qtable_json(Bytes data) {
  quiet_warnings();
  return qtable(data, learn::parse_json, "qtable.json");
}

bool qtable_csv(Bytes data) {
  quiet_warnings();
  return qtable(data, learn::parse_csv, "qtable.csv");
}

bool choreography(Bytes data) {
  quiet_warnings();
  return accepts([&] { dance::parse_choreography(text(data), "dance.json"); });
}

bool live_log(Bytes data) {
  quiet_warnings();
  return accepts([&] { dance::parse_live_log(text(data), "session.jsonl"); });
}

// The toy robot's link names (tests/fixtures/toy_robot); its meshes are not
// beside "toy.urdf" in the working folder, so a mesh is dropped with a
// (silenced) warning, as for a user's URDF without its package.
bool urdf(Bytes data) {
  quiet_warnings();
  return accepts([&] { robot::parse_urdf(text(data), "toy.urdf", {"base", "left_hand", "right_hand"}); });
}

}  // namespace robodance::fuzz
