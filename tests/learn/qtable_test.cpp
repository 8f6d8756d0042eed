// Tests for learn/qtable.cpp: the table, its best action, its files.
#include "robodance/learn/qtable.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "robodance/error.hpp"
#include "robot/small_model.hpp"
#include "support/test_support.hpp"

namespace robodance::learn {
namespace {

using test::error_of;

void write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

QTable sample_table() {
  QTable t = QTable::for_poses(test::small_poses());
  for (int s = 0; s < t.size(); ++s)
    for (int a = 0; a < t.size(); ++a) t.set(s, a, 0.1 * s - 0.37 * a + 1.0 / 3.0);
  t.params()["alpha"] = 0.5;
  t.params()["bpm"] = 113.0;
  return t;
}

TEST(QTable, StartsOptimisticAtTen) {
  const QTable t = QTable::for_poses(test::small_poses());
  ASSERT_EQ(t.size(), 4);
  for (double v : t.values()) EXPECT_EQ(v, 10.0);
  EXPECT_EQ(t.pose_names()[2], "open");
  EXPECT_EQ(t.fingerprint(), test::small_poses().fingerprint());
}

TEST(QTable, BestActionExcludesTheStateItselfAndBreaksTiesLow) {
  QTable t = QTable::for_poses(test::small_poses());
  EXPECT_EQ(t.best_action(0), 1);  // all equal: lowest index other than 0
  EXPECT_EQ(t.best_action(1), 0);
  t.set(2, 2, 100.0);  // Q(s, s) is never an action
  t.set(2, 3, 11.0);
  EXPECT_EQ(t.best_action(2), 3);
  EXPECT_DOUBLE_EQ(t.max_value(2), 11.0);
  t.set(2, 1, 11.0);  // a tie: the lower index wins
  EXPECT_EQ(t.best_action(2), 1);
  EXPECT_THROW(t.value(4, 0), Error);
}

TEST(QTable, JsonRoundTripsExactly) {
  test::TempDir dir;
  const QTable t = sample_table();
  save_json(t, dir.file("q.json"));
  const QTable u = load_json(dir.file("q.json"));
  EXPECT_EQ(u.pose_names(), t.pose_names());
  EXPECT_EQ(u.fingerprint(), t.fingerprint());
  EXPECT_EQ(u.values(), t.values());  // bit for bit
  EXPECT_EQ(u.params(), t.params());
  EXPECT_NO_THROW(load_qtable(dir.file("q.json"), test::small_poses()));
}

TEST(QTable, ADirectoryIsNamedAsOne) {
  test::TempDir dir;
  try {
    load_qtable(dir.path().string(), test::small_poses());
    FAIL() << "a directory loaded as a Q table";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir.path().string() + ": is a directory, not a Q table file");
  }
}

TEST(QTable, KeepsWhatLearningSawAndSavesItInJsonOnly) {
  test::TempDir dir;
  QTable t = sample_table();
  EXPECT_FALSE(t.has_observations());
  t.record(0, 1, 2.0);
  t.record(0, 1, -1.0);
  t.record(2, 3, 1.0);
  EXPECT_EQ(t.visits(0, 1), 2);
  EXPECT_DOUBLE_EQ(t.mean_reward(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(t.mean_reward(1, 0), 0.0);
  save_json(t, dir.file("q.json"));
  const QTable u = load_json(dir.file("q.json"));
  ASSERT_TRUE(u.has_observations());
  EXPECT_EQ(u.visits(0, 1), 2);
  EXPECT_DOUBLE_EQ(u.reward_sum(0, 1), 1.0);
  EXPECT_EQ(u.visits(2, 3), 1);
  EXPECT_EQ(u.visits(3, 2), 0);
  save_csv(t, dir.file("q.csv"));
  EXPECT_FALSE(load_csv(dir.file("q.csv")).has_observations());
}

TEST(QTable, CsvRoundTripsExactlyWithAHeaderOfPoseNames) {
  test::TempDir dir;
  const QTable t = sample_table();
  save_csv(t, dir.file("q.csv"));
  std::ifstream in(dir.file("q.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "state,home,wave,open,reach");
  const QTable u = load_qtable(dir.file("q.csv"), test::small_poses());
  EXPECT_EQ(u.values(), t.values());
  // By its extension in any case: Q.CSV is CSV too.
  save_qtable(t, dir.file("Q.CSV"));
  std::ifstream upper(dir.file("Q.CSV"));
  std::getline(upper, header);
  EXPECT_EQ(header, "state,home,wave,open,reach");
  EXPECT_EQ(load_qtable(dir.file("Q.CSV"), test::small_poses()).values(), t.values());
}

TEST(QTable, RefusesATableMadeForAnotherPoseSet) {
  test::TempDir dir;
  save_json(sample_table(), dir.file("q.json"));
  robot::PoseSet moved = test::small_poses();
  moved.poses[3].q[0] += 0.1;  // same names, other angles: another fingerprint
  const std::string e = error_of([&] { load_qtable(dir.file("q.json"), moved); });
  EXPECT_NE(e.find(dir.file("q.json")), std::string::npos) << e;
  EXPECT_NE(e.find("made for another pose set (fingerprint"), std::string::npos) << e;
  robot::PoseSet fewer = test::small_poses();
  fewer.poses.pop_back();
  EXPECT_NE(error_of([&] { load_qtable(dir.file("q.json"), fewer); }).find("4 poses, the pose set has 3"),
            std::string::npos);
  save_csv(sample_table(), dir.file("q.csv"));
  robot::PoseSet renamed = test::small_poses();
  renamed.poses[1].name = "wiggle";
  EXPECT_NE(error_of([&] { load_qtable(dir.file("q.csv"), renamed); }).find("the pose names differ"),
            std::string::npos);
}

TEST(QTable, RefusesBrokenFilesWithOneLineNamingTheFile) {
  test::TempDir dir;
  const std::string p = dir.file("bad.json");
  auto load_error = [&](const std::string& text) {
    write(p, text);
    const std::string e = error_of([&] { load_json(p); });
    EXPECT_EQ(e.rfind(p + ": ", 0), 0u) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    return e;
  };
  EXPECT_NE(load_error("{\"format\": \"robodance-qtable\", ").find("parse error"), std::string::npos);
  EXPECT_NE(load_error("[1, 2]").find("not a Q table"), std::string::npos);
  const std::string head = "{\"format\": \"robodance-qtable\", \"version\": 1, \"poses\": [\"a\", \"b\"], ";
  EXPECT_NE(load_error(head + "\"values\": [[1, 2]]}").find("1 rows, expected 2"), std::string::npos);
  EXPECT_NE(load_error(head + "\"values\": [[1, 2], [3]]}").find("does not have 2 values"), std::string::npos);
  EXPECT_NE(load_error(head + "\"values\": [[1, 2], [3, null]]}").find("Q(b, b) is not a finite number"),
            std::string::npos);
  EXPECT_NE(load_error(head + "\"values\": [[1, 2], [3, 1e999]]}").find("number"), std::string::npos);
  EXPECT_NE(load_error("{\"format\": \"robodance-qtable\", \"version\": 1, \"poses\": [\"a\", \"a\"], \"values\": []}")
                .find("appears twice"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load_json(dir.file("absent.json")); }).find("cannot open"), std::string::npos);

  const std::string c = dir.file("bad.csv");
  write(c, "state,a,b\na,1,2\nb,3,nan\n");
  EXPECT_NE(error_of([&] { load_csv(c); }).find(c + ":3: Q(b, b) = 'nan' is not a finite number"), std::string::npos);
  write(c, "state,a,b\na,1,2\n");
  EXPECT_NE(error_of([&] { load_csv(c); }).find("1 rows, expected 2"), std::string::npos);
  write(c, "state,a,b\na,1,2\nb,3\n");
  EXPECT_NE(error_of([&] { load_csv(c); }).find("has 1 values, expected 2"), std::string::npos);
  write(c, "a,b\n1,2\n");
  EXPECT_NE(error_of([&] { load_csv(c); }).find("must start with 'state'"), std::string::npos);
}

TEST(QTable, WritesAtomically) {
  test::TempDir dir;
  const std::string p = dir.file("q.json");
  save_json(sample_table(), p);
  QTable bad = sample_table();
  bad.set(1, 2, std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(save_json(bad, p), Error);           // refused before writing
  EXPECT_EQ(load_json(p).values(), sample_table().values());  // the old file is intact
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);  // no temp file left behind
}

}  // namespace
}  // namespace robodance::learn
