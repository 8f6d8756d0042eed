#include "robodance/robot/poses.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "robodance/error.hpp"
#include "support/test_support.hpp"

namespace robodance::robot {
namespace {

const char* kHome = "0 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0";
const char* kUp = "0.2 -1.45 0 0.1 0 0.3 0  -0.2 -1.45 0 0.1 0 0.3 0";

std::string write(const test::TempDir& dir, const std::string& text, const std::string& name = "poses.txt") {
  const std::string path = dir.file(name);
  std::ofstream(path) << text;
  return path;
}

/// The message load_poses throws for `text`, or "" when it loads.
std::string load_error(const std::string& text) {
  test::TempDir dir;
  const std::string path = write(dir, text);
  try {
    load_poses(path, baxter());
  } catch (const Error& e) {
    const std::string msg = e.what();
    // Messages name the file as given; compare without the temp folder.
    return msg.rfind(path, 0) == 0 ? "poses.txt" + msg.substr(path.size()) : msg;
  }
  return "";
}

TEST(BaxterPoses, TwentyOneValidPosesStartingAtHome) {
  const Model m = baxter();
  const PoseSet set = baxter_poses();
  ASSERT_EQ(set.size(), 21);
  EXPECT_EQ(set.poses[0].name, "home");
  JointVector home(14);
  home << 0, -0.55, 0, 0.75, 0, 1.26, 0, 0, -0.55, 0, 0.75, 0, 1.26, 0;
  EXPECT_EQ(set.poses[0].q, home);
  EXPECT_NO_THROW(validate_poses(set, m, "baxter_poses()"));
}

TEST(BaxterPoses, ShippedFileIsTheSameSet) {
  const std::string path = std::string(ROBODANCE_SOURCE_DIR) + "/data/baxter_poses.txt";
  const PoseSet file = load_poses(path, baxter());
  const PoseSet built = baxter_poses();
  ASSERT_EQ(file.size(), built.size());
  for (int i = 0; i < built.size(); ++i) {
    EXPECT_EQ(file.poses[i].name, built.poses[i].name);
    EXPECT_EQ(file.poses[i].q, built.poses[i].q) << built.poses[i].name;
  }
  EXPECT_EQ(file.fingerprint(), built.fingerprint());
}

TEST(BaxterPoses, TransitionsSpreadOverTheTempi) {
  // 4 beats: 1.33 s at 180 BPM, 3.0 s at 80 BPM.
  const Model m = baxter();
  const PoseSet set = baxter_poses();
  int fast = 0, slow = 0, never = 0, total = 0, colliding = 0;
  for (int i = 0; i < set.size(); ++i)
    for (int j = 0; j < set.size(); ++j) {
      if (i == j) continue;
      ++total;
      const double t = transition_time_s(m, set.poses[i].q, set.poses[j].q);
      if (t <= 4 * 60.0 / 180) ++fast;
      if (t <= 4 * 60.0 / 80) ++slow;
      else ++never;
      if (i < j && find_path_collision(m, set.poses[i].q, set.poses[j].q)) colliding += 2;
    }
  ASSERT_EQ(total, 420);
  EXPECT_GE(fast, 0.20 * total);
  EXPECT_LE(fast, 0.40 * total);
  EXPECT_GE(slow, 0.60 * total);
  EXPECT_LE(slow, 0.90 * total);
  EXPECT_GT(never, 0);
  EXPECT_LE(colliding, 0.05 * total);  // the straight paths between poses are nearly all free
}

TEST(TransitionTime, IsTheMinimumJerkVelocityRule) {
  const Model m = baxter();
  const JointVector q0 = baxter_poses().poses[0].q;
  JointVector q1 = q0;
  q1[0] += 0.8;                                             // left_s0: 1.875 * 0.8 / 1.5 = 1.0 s
  EXPECT_DOUBLE_EQ(transition_time_s(m, q0, q1), 1.0);
  q1[13] += 2.4;                                            // right_w2: 1.875 * 2.4 / 4.0 = 1.125 s
  EXPECT_DOUBLE_EQ(transition_time_s(m, q0, q1), 1.125);
  EXPECT_DOUBLE_EQ(transition_time_s(m, q1, q0), 1.125);
  EXPECT_DOUBLE_EQ(transition_time_s(m, q0, q0), 0.0);
  EXPECT_THROW(transition_time_s(m, q0, JointVector::Zero(3)), Error);
}

TEST(PoseSet, NearestIsTheMaxNormNeighbour) {
  const PoseSet set = baxter_poses();
  for (int i = 0; i < set.size(); ++i) {
    JointVector q = set.poses[i].q;
    q[i % 14] += 0.01;
    EXPECT_EQ(set.nearest(q), i) << set.poses[i].name;
  }
  // Max-norm, not Euclidean: b differs from q by 0.3 at one joint, a by 0.2 at many.
  PoseSet two;
  JointVector a = JointVector::Zero(14), b = JointVector::Zero(14);
  a.setConstant(0.2);
  b[0] = 0.3;
  two.poses = {Pose{"a", a}, Pose{"b", b}};
  EXPECT_EQ(two.nearest(JointVector::Zero(14)), 0);
  EXPECT_EQ(set.index_of("flex"), set.size() - 1);
  EXPECT_EQ(set.index_of("moonwalk"), -1);
}

TEST(PoseSet, FingerprintFollowsNamesAndRoundedAngles) {
  const PoseSet set = baxter_poses();
  const std::string f = set.fingerprint();
  EXPECT_TRUE(std::regex_match(f, std::regex("[0-9a-f]{16}"))) << f;
  EXPECT_EQ(baxter_poses().fingerprint(), f);
  PoseSet tiny = set;
  tiny.poses[3].q[2] += 1e-6;  // below the 1e-4 rounding
  EXPECT_EQ(tiny.fingerprint(), f);
  PoseSet moved = set;
  moved.poses[3].q[2] += 1e-3;
  EXPECT_NE(moved.fingerprint(), f);
  PoseSet renamed = set;
  renamed.poses[3].name += "2";
  EXPECT_NE(renamed.fingerprint(), f);
  PoseSet reordered = set;
  std::swap(reordered.poses[1], reordered.poses[2]);
  EXPECT_NE(reordered.fingerprint(), f);
}

TEST(PoseFile, RoundTripsExactly) {
  test::TempDir dir;
  const Model m = baxter();
  const PoseSet set = baxter_poses();
  const std::string path = dir.file("out.txt");
  save_poses(path, set, m);
  const PoseSet back = load_poses(path, m);
  ASSERT_EQ(back.size(), set.size());
  for (int i = 0; i < set.size(); ++i) {
    EXPECT_EQ(back.poses[i].name, set.poses[i].name);
    EXPECT_EQ(back.poses[i].q, set.poses[i].q);
  }
  // Awkward numbers survive too.
  PoseSet odd = set;
  odd.poses[1].q[4] = 0.1 + 0.2;
  odd.poses[1].q[5] = -1.0 / 3.0;
  save_poses(path, odd, m);
  EXPECT_EQ(load_poses(path, m).poses[1].q, odd.poses[1].q);
  // Only the file: the temp file was renamed over it.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(PoseFile, CommentsBlankLinesAndSpacing) {
  test::TempDir dir;
  const std::string path = write(dir, std::string("# a comment\n\n  home :") + kHome + "   # trailing\n" +
                                          "arms_up:" + kUp + "\n");
  const PoseSet set = load_poses(path, baxter());
  ASSERT_EQ(set.size(), 2);
  EXPECT_EQ(set.poses[1].name, "arms_up");
  EXPECT_DOUBLE_EQ(set.poses[1].q[1], -1.45);
}

TEST(PoseFile, AngleAboveItsLimitNamesFileLinePoseAndJoint) {
  EXPECT_EQ(load_error(std::string("home: ") + kHome + "\n# comment\narms_up: 0.2 -1.45 0 2.9 0 0.3 0  " +
                       "-0.2 -1.45 0 0.1 0 0.3 0\n"),
            "poses.txt:3: pose 'arms_up': joint left_e1 = 2.9 is above its limit 2.618");
}

TEST(PoseFile, AngleBelowItsLimit) {
  EXPECT_EQ(load_error("low: 0 -0.55 0 0.75 0 1.26 0  0 -2.5 0 0.75 0 1.26 0\n"),
            "poses.txt:1: pose 'low': joint right_s1 = -2.5 is below its limit -2.147");
}

TEST(PoseFile, WrongJointCount) {
  EXPECT_EQ(load_error("short: 0 -0.55 0 0.75 0 1.26 0\n"),
            "poses.txt:1: pose 'short': has 7 angles, expected 14 (left s0..w2, then right s0..w2)");
}

TEST(PoseFile, NotANumber) {
  EXPECT_EQ(load_error("bad: 0 -0.55 zero 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n"),
            "poses.txt:1: pose 'bad': 'zero' is not a number");
}

TEST(PoseFile, NonFiniteAngle) {
  EXPECT_EQ(load_error("nan: 0 -0.55 0 nan 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n"),
            "poses.txt:1: pose 'nan': joint left_e1 is not a finite number");
  EXPECT_EQ(load_error("big: 0 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 1e999\n"),
            "poses.txt:1: pose 'big': joint right_w2 is not a finite number");
}

// A value too small for a double is zero, not "not finite" (strtod's rounding).
TEST(PoseFile, AnUnderflowingAngleIsZero) {
  test::TempDir dir;
  const std::string path =
      write(dir, std::string("tiny: 1e-400 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\nup: ") + kUp + "\n");
  const PoseSet set = load_poses(path, baxter());
  EXPECT_EQ(set.poses[0].q[0], 0.0);
}

// The error stays one short line whatever the file holds.
TEST(PoseFile, AHugeBadTokenIsCutShortInTheError) {
  const std::string name(1 << 20, '?');
  const std::string msg = load_error(name + ": " + kHome + "\n");
  EXPECT_LT(msg.size(), 200u) << msg.substr(0, 200);
  EXPECT_NE(msg.find("is not a pose name"), std::string::npos) << msg.substr(0, 200);
  EXPECT_LT(load_error("bad: 0 -0.55 " + std::string(1 << 20, 'x') + " 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n").size(),
            200u);
}

TEST(PoseFile, ADirectoryIsNamedAsOne) {
  test::TempDir dir;
  try {
    load_poses(dir.path().string(), baxter());
    FAIL() << "a directory loaded as poses";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir.path().string() + ": is a directory, not a pose file");
  }
}

TEST(PoseFile, SyntaxErrors) {
  EXPECT_EQ(load_error(std::string("home: ") + kHome + "\njust some words\n"),
            "poses.txt:2: expected 'name: angles', found no ':'");
  EXPECT_EQ(load_error(std::string("two words: ") + kHome + "\n"),
            "poses.txt:1: 'two words' is not a pose name (letters, digits, '_', '-' or '.', without spaces)");
  EXPECT_EQ(load_error(std::string(": ") + kHome + "\n"),
            "poses.txt:1: '' is not a pose name (letters, digits, '_', '-' or '.', without spaces)");
  EXPECT_EQ(load_error("# only comments\n\n"), "poses.txt: no poses in the file");
}

TEST(PoseFile, DuplicateName) {
  EXPECT_EQ(load_error(std::string("home: ") + kHome + "\n\nhome: " + kUp + "\n"),
            "poses.txt:3: pose 'home': the name is used twice (also pose 'home' on line 1)");
}

TEST(PoseFile, DuplicateAngles) {
  EXPECT_EQ(load_error(std::string("home: ") + kHome +
                       "\nhome2: 0.03 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n"),
            "poses.txt:2: pose 'home2': is the same as pose 'home' on line 1: no joint differs by 0.05 rad or "
            "more (largest: left_s0 by 0.03)");
  // 0.06 apart at one joint is another pose.
  EXPECT_EQ(load_error(std::string("home: ") + kHome +
                       "\nhome2: 0.06 -0.55 0 0.75 0 1.26 0  0 -0.55 0 0.75 0 1.26 0\n"),
            "");
}

TEST(PoseFile, CollidingPose) {
  // The forearms crossed through each other.
  const std::string msg = load_error("crossed: -1.3 0 0 0.4 0 0 0  1.3 0 0 0.4 0 0 0\n");
  EXPECT_EQ(msg.rfind("poses.txt:1: pose 'crossed': collides: left_", 0), 0u) << msg;
  EXPECT_NE(msg.find(" / right_"), std::string::npos) << msg;
}

TEST(PoseFile, MissingFile) {
  EXPECT_THROW(
      {
        try {
          load_poses("/nonexistent/poses.txt", baxter());
        } catch (const Error& e) {
          EXPECT_STREQ(e.what(), "/nonexistent/poses.txt: cannot open the pose file (No such file or directory)");
          throw;
        }
      },
      Error);
}

TEST(ValidatePoses, NamesTheOriginAndThePose) {
  const Model m = baxter();
  PoseSet set = baxter_poses();
  set.poses[set.index_of("wave_left_b")].q[3] = 2.9;  // left_e1
  try {
    validate_poses(set, m, "learned.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "learned.json: pose 'wave_left_b': joint left_e1 = 2.9 is above its limit 2.618");
  }
  PoseSet twice = baxter_poses();
  twice.poses[4].name = "home";
  try {
    validate_poses(twice, m, "learned.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "learned.json: pose 'home': the name is used twice (also pose 'home', number 0)");
  }
  EXPECT_THROW(validate_poses(PoseSet{}, m, "empty"), Error);
}

TEST(SavePoses, RefusesWhatCouldNotBeReadBack) {
  test::TempDir dir;
  PoseSet set = baxter_poses();
  set.poses[2].name = "two words";
  EXPECT_THROW(save_poses(dir.file("p.txt"), set, baxter()), Error);
  EXPECT_FALSE(std::filesystem::exists(dir.file("p.txt")));
}

}  // namespace
}  // namespace robodance::robot
