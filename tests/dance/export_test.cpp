// Tests for dance/export.cpp: the choreography JSON, the trajectory and learning-curve CSVs.
#include "robodance/dance/export.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "robodance/dance/clip.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/kinematic_backend.hpp"
#include "robot/small_model.hpp"
#include "support/test_support.hpp"

namespace robodance::dance {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

using test::error_of;

struct Danced {
  learn::LearningResult learning;
  Choreography dance;
};

const Danced& danced() {
  static const Danced d = [] {
    const robot::Model m = test::small_model();
    const robot::PoseSet poses = test::small_poses();
    robot::KinematicBackend b(m);
    Danced out;
    learn::QLearningConfig cfg;
    cfg.moves = 200;
    out.learning = learn::learn(b, poses, 0.75, cfg);
    beat::Beats beats;
    beats.bpm = 80;
    beats.duration_s = 14.0;
    for (double t = 0.5; t < 14.0; t += 0.75) beats.times_s.push_back(t);
    out.dance = choreograph(b, poses, out.learning.table, beats);
    return out;
  }();
  return d;
}

TEST(Export, ChoreographyJsonHasExactlyTheAgreedShape) {
  test::TempDir dir;
  const Choreography& c = danced().dance;
  write_choreography(c, dir.file("dance.json"));
  const nlohmann::json j = nlohmann::json::parse(slurp(dir.file("dance.json")));
  EXPECT_DOUBLE_EQ(j.at("bpm").get<double>(), 80.0);
  EXPECT_EQ(j.at("beats_per_move").get<int>(), 4);
  ASSERT_EQ(j.at("moves").size(), c.moves.size());
  for (std::size_t k = 0; k < c.moves.size(); ++k) {
    const auto& m = j["moves"][k];
    EXPECT_DOUBLE_EQ(m.at("start").get<double>(), c.moves[k].start_s);
    EXPECT_DOUBLE_EQ(m.at("end").get<double>(), c.moves[k].end_s);
    EXPECT_EQ(m.at("from").get<std::string>(), c.moves[k].from_name);
    EXPECT_EQ(m.at("to").get<std::string>(), c.moves[k].to_name);
    EXPECT_TRUE(m.at("reward").is_number_integer());  // "reward": 2, as the paper counts
    EXPECT_EQ(m.at("reward").get<int>(), int(c.moves[k].reward));
  }
  EXPECT_EQ(j["moves"][0]["from"], "home");
  EXPECT_DOUBLE_EQ(j["moves"][0]["start"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["moves"][0]["end"].get<double>(), 3.5);
}

TEST(Export, ReadsBackWhatItWrote) {
  test::TempDir dir;
  const Choreography& c = danced().dance;
  write_choreography(c, dir.file("dance.json"));
  const Choreography r = read_choreography(dir.file("dance.json"));
  EXPECT_EQ(r.bpm, c.bpm);
  EXPECT_EQ(r.beats_per_move, c.beats_per_move);
  EXPECT_EQ(r.pose_names, c.pose_names);
  EXPECT_EQ(r.backend, "kinematic");
  ASSERT_EQ(r.moves.size(), c.moves.size());
  for (std::size_t k = 0; k < c.moves.size(); ++k) {
    EXPECT_EQ(r.moves[k].start_s, c.moves[k].start_s);  // exactly: shortest round-trip numbers
    EXPECT_EQ(r.moves[k].end_s, c.moves[k].end_s);
    EXPECT_EQ(r.moves[k].from, c.moves[k].from);
    EXPECT_EQ(r.moves[k].to, c.moves[k].to);
    EXPECT_EQ(r.moves[k].reward, c.moves[k].reward);
  }
}

TEST(Export, ReaderRefusesWhatIsNotAChoreography) {
  test::TempDir dir;
  const std::string p = dir.file("bad.json");
  auto err = [&](const std::string& text) {
    std::ofstream(p) << text;
    const std::string e = error_of([&] { read_choreography(p); });
    EXPECT_EQ(e.rfind(p, 0), 0u) << e;
    return e;
  };
  EXPECT_NE(err("{\"bpm\": 80,").find("parse error"), std::string::npos);
  EXPECT_NE(err("{\"beats_per_move\": 4, \"moves\": []}").find("\"bpm\""), std::string::npos);
  EXPECT_NE(err("{\"bpm\": 80, \"beats_per_move\": 4, \"moves\": [{\"start\": 1, \"end\": 2, \"from\": \"a\"}]}")
                .find("move 0: no string \"to\""),
            std::string::npos);
  EXPECT_NE(err("{\"bpm\": 80, \"beats_per_move\": 4, \"moves\": [{\"start\": 2, \"end\": 1, \"from\": \"a\", \"to\": "
                "\"b\", \"reward\": 2}]}")
                .find("ends before it starts"),
            std::string::npos);
  // A file without "poses" still reads: the names are collected.
  std::ofstream(p) << "{\"bpm\": 80, \"beats_per_move\": 4, \"moves\": [{\"start\": 0, \"end\": 3, \"from\": \"a\", "
                      "\"to\": \"b\", \"reward\": -1}]}";
  const Choreography c = read_choreography(p);
  EXPECT_EQ(c.pose_names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(c.moves[0].to, 1);
}

// A choreography as `dance -o` writes one: a +2, a +1 (the arms fell short,
// so the next move may start from any pose), a hold (-1, "to" is "from"),
// then a +2 from where the hold left the arms.
nlohmann::json a_choreography() {
  return nlohmann::json::parse(R"({"bpm": 80, "beats_per_move": 4, "moves": [
    {"start": 0.5, "end": 3.5, "from": "home", "to": "wave", "reward": 2},
    {"start": 3.5, "end": 6.5, "from": "wave", "to": "up", "reward": 1},
    {"start": 6.5, "end": 9.5, "from": "home", "to": "home", "reward": -1, "held": true},
    {"start": 9.5, "end": 12.5, "from": "home", "to": "wave", "reward": 2, "fault": "stopped"},
    {"start": 12.5, "end": 15.5, "from": "up", "to": "wave", "reward": -1}],
    "poses": ["home", "wave", "up"], "duration": 16.0})");
}

// The error of parse_choreography() on a_choreography() changed by `edit`
// ("" when it reads): one line, naming the file first.
std::string choreography_error(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = a_choreography();
  edit(j);
  const std::string e = error_of([&] { parse_choreography(j.dump(), "dance.json"); });
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  EXPECT_TRUE(e.empty() || e.rfind("dance.json: ", 0) == 0) << e;
  return e;
}

TEST(Export, ReaderTakesAChoreographyAsTheDanceWritesIt) {
  EXPECT_EQ(choreography_error([](nlohmann::json&) {}), "");
  const Choreography c = parse_choreography(a_choreography().dump(), "dance.json");
  EXPECT_EQ(c.source, "dance.json");  // for the errors of the pose names met later (render)
  EXPECT_EQ(clip_moves(c).source, "dance.json");
}

TEST(Export, ReaderRefusesATempoThatIsNoTempo) {
  for (double bpm : {0.0, -100.0, 1e300, kMaxTempo_bpm * 1.01})
    EXPECT_EQ(choreography_error([&](nlohmann::json& j) { j["bpm"] = bpm; })
                  .rfind("dance.json: \"bpm\" must be above 0 and at most 1000, got ", 0),
              0u)
        << bpm;
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["bpm"] = kMaxTempo_bpm; }), "");
}

TEST(Export, ReaderRefusesAMoveThatDoesNotStartWhereTheArmsWere) {
  // After a +2 the arms are on its pose.
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["moves"][1]["from"] = "home"; }),
            "dance.json: move 1: \"from\" is 'home', but the previous move left the arms on 'wave' (it earned +2)");
  // After a hold, where they were.
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["moves"][3]["from"] = "up"; }),
            "dance.json: move 3: \"from\" is 'up', but the previous move left the arms on 'home' (it held)");
  // After a +1 or a faulted +2 the arms may be nearest any pose: a_choreography's
  // moves 2 and 4 (it reads, above); after a -1 too.
  EXPECT_EQ(choreography_error([](nlohmann::json& j) {
              j["moves"][1]["reward"] = -1;
              j["moves"][3].erase("fault");
              j["moves"][4]["from"] = "wave";
            }),
            "");
  // A held move stays put and scores -1.
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["moves"][2]["to"] = "up"; })
                .find("move 2: a held move stays put: \"to\" must be its \"from\""),
            std::string::npos);
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["moves"][2]["reward"] = 1; }).find("move 2: a held move's"),
            std::string::npos);
}

TEST(Export, ReaderRefusesTimesBeforeTheTrackOrBeyondADay) {
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["moves"][0]["start"] = -5; }),
            "dance.json: move 0: \"start\" must be at least 0 s (times are from the start of the track), got -5");
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["moves"][4]["end"] = 1e9; })
                .find("move 4: \"end\" must be at most 86400 s (24 h), got 1e+09"),
            std::string::npos);
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["duration"] = 1e9; }).find("\"duration\" must be from 0"),
            std::string::npos);
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["duration"] = -1; }).find("\"duration\" must be from 0"),
            std::string::npos);
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["duration"] = "long"; }).find("no number \"duration\""),
            std::string::npos);
}

TEST(Export, ReaderRefusesARewardTheDanceCannotGive) {
  for (double r : {7.0, 0.0, -2.0, 1.5})
    EXPECT_NE(choreography_error([&](nlohmann::json& j) { j["moves"][1]["reward"] = r; })
                  .find("move 1: \"reward\" must be 2, 1 or -1 (the paper's)"),
              std::string::npos)
        << r;
}

TEST(Export, ReaderRefusesAPoseNotInTheFilesPoses) {
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["moves"][1]["to"] = "nosuchpose"; }),
            "dance.json: move 1: \"to\" pose 'nosuchpose' is not in the file's \"poses\"");
  EXPECT_NE(choreography_error([](nlohmann::json& j) { j["moves"][0]["from"] = "nosuchpose"; })
                .find("move 0: \"from\" pose 'nosuchpose'"),
            std::string::npos);
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["poses"][1] = 3; }),
            "dance.json: \"poses\" must be a list of pose names, not 3");
  EXPECT_EQ(choreography_error([](nlohmann::json& j) { j["policy"] = "wild"; }),
            "dance.json: policy 'wild': unknown (expected greedy or varied)");
}

TEST(Export, TrajectoryCsvIsTheTraceAt100HzUnderTheJointNames) {
  test::TempDir dir;
  const Choreography& c = danced().dance;
  write_trajectory_csv(c, dir.file("joints.csv"));
  const auto l = lines(dir.file("joints.csv"));
  ASSERT_EQ(l.size(), c.trace.size() + 1);
  EXPECT_EQ(l[0], "time,left_j0,left_j1,right_j0,right_j1");
  EXPECT_EQ(l[1].rfind("0,", 0), 0u) << l[1];
  EXPECT_EQ(l[2].rfind("0.01,", 0), 0u);
  // Row k is sample k, exactly.
  std::istringstream row(l[300]);
  std::string cell;
  std::getline(row, cell, ',');
  EXPECT_EQ(std::stod(cell), c.trace[299].t_s);
  for (int j = 0; j < 4; ++j) {
    std::getline(row, cell, ',');
    EXPECT_EQ(std::stod(cell), c.trace[299].q[j]);
  }
  Choreography no_trace = c;
  no_trace.trace.clear();
  EXPECT_NE(error_of([&] { write_trajectory_csv(no_trace, dir.file("x.csv")); }).find("recording was off"),
            std::string::npos);
}

TEST(Export, LearningCurveCsvHasOneRowPerMove) {
  test::TempDir dir;
  const learn::LearningResult& r = danced().learning;
  write_learning_curve_csv(r, dir.file("curve.csv"));
  const auto l = lines(dir.file("curve.csv"));
  ASSERT_EQ(l.size(), r.rewards.size() + 1);
  EXPECT_EQ(l[0], "move,state,action,reward,moving_average");
  EXPECT_EQ(l[1].rfind("1,home,", 0), 0u);
}

TEST(Export, WritesThroughATempFileAndLeavesNoneBehind) {
  test::TempDir dir;
  write_choreography(danced().dance, dir.file("dance.json"));
  write_trajectory_csv(danced().dance, dir.file("joints.csv"));
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 2);
  // An unwritable target leaves the old file alone and says where.
  EXPECT_NE(error_of([&] { write_choreography(danced().dance, dir.file("no/such/dir/dance.json")); }).find("dance.json"),
            std::string::npos);
}

}  // namespace
}  // namespace robodance::dance
