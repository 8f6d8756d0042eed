// Tests for src/dance/clip.cpp: what a video shows, without rendering it.
#include "robodance/dance/clip.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "robodance/audio/decoder.hpp"
#include "robodance/error.hpp"
#include "robodance/robot/poses.hpp"
#include "support/test_support.hpp"

namespace robodance::dance {
namespace {

TEST(VideoClipTest, JointsAndPoseAtInterpolate) {
  MotionClip clip;
  robot::JointVector a = robot::JointVector::Zero(2), b = robot::JointVector::Constant(2, 1.0);
  clip.motion = {{1.0, a}, {2.0, b}};
  clip.poses = {{1.0, "x"}, {2.0, "y"}};
  EXPECT_DOUBLE_EQ(joints_at(clip, 1.25)[1], 0.25);
  EXPECT_DOUBLE_EQ(joints_at(clip, 0.0)[0], 0.0);
  EXPECT_DOUBLE_EQ(joints_at(clip, 9.0)[0], 1.0);
  EXPECT_EQ(pose_at(clip, 0.5), "");
  EXPECT_EQ(pose_at(clip, 1.5), "x");
  EXPECT_EQ(pose_at(clip, 2.0), "y");
  EXPECT_THROW(joints_at(MotionClip{}, 0.0), Error);
}

TEST(VideoClipTest, MotionIsCheckedAgainstTheRobotThatDrawsIt) {
  const robot::Model model = robot::baxter();
  const robot::PoseSet poses = robot::baxter_poses();
  MotionClip clip;
  clip.source = "session.jsonl";
  clip.motion = {{0.0, poses.poses[0].q}, {0.5, poses.poses[1].q}};
  EXPECT_NO_THROW(check_motion(clip, model));
  // A joint count not the robot's would pose it from the wrong angles.
  for (int n : {1, 3, 15}) {
    clip.motion[1].q = robot::JointVector::Constant(n, 0.1);
    EXPECT_EQ(test::error_of([&] { check_motion(clip, model); }),
              "session.jsonl: the motion at 0.500 s (the " + model.name + " model): expected 14 joint angles, got " +
                  std::to_string(n));
  }
  // An angle within a full turn but past the joint's limit.
  clip.motion[1].q = poses.poses[1].q;
  clip.motion[1].q[3] = model.limits(3).upper + 2.0 * kMotionLimitSlack_rad;
  EXPECT_NE(test::error_of([&] { check_motion(clip, model); }).find("session.jsonl: the motion at 0.500 s"),
            std::string::npos);
  // Within the slack a physics simulator's soft limits allow.
  clip.motion[1].q[3] = model.limits(3).upper + 0.5 * kMotionLimitSlack_rad;
  EXPECT_NO_THROW(check_motion(clip, model));
  clip.source.clear();
  clip.motion[1].q[3] = 50.0;
  EXPECT_EQ(test::error_of([&] { check_motion(clip, model); }).rfind("video: the motion at 0.500 s", 0), 0u);
}

TEST(VideoClipTest, NextPoseAndTempo) {
  MotionClip clip;
  clip.poses = {{1.0, "x"}, {2.0, "y"}};
  ASSERT_NE(next_pose_after(clip, 0.5), nullptr);
  EXPECT_EQ(next_pose_after(clip, 0.5)->pose, "x");
  EXPECT_EQ(next_pose_after(clip, 1.0)->pose, "y");
  EXPECT_EQ(next_pose_after(clip, 2.0), nullptr);
  clip.bpm = 100.0;
  EXPECT_DOUBLE_EQ(tempo_at(clip, 5.0), 100.0);
  clip.tempo = {{1.0, 120.0}, {3.0, 90.0}};
  EXPECT_DOUBLE_EQ(tempo_at(clip, 0.0), 120.0);
  EXPECT_DOUBLE_EQ(tempo_at(clip, 2.9), 120.0);
  EXPECT_DOUBLE_EQ(tempo_at(clip, 3.0), 90.0);
}

TEST(VideoClipTest, EnvelopeOfAnAudioFile) {
  // 1 s of silence, then 1 s of a tone at half scale, at 44.1 kHz.
  test::TempDir dir;
  const std::string wav = dir.file("tone.wav");
  std::vector<float> x(88200, 0.0f);
  for (std::size_t i = 44100; i < x.size(); ++i) x[i] = 0.5f * float(std::sin(2.0 * 3.14159265 * 440.0 * i / 44100.0));
  audio::write_wav(wav, x, 44100, 1);
  const std::vector<float> env = audio_envelope(wav, 50.0);
  ASSERT_NEAR(double(env.size()), 100.0, 2.0);
  EXPECT_LT(env[10], 0.05f);
  EXPECT_LT(env[45], 0.05f);
  EXPECT_GT(env[60], 0.9f);  // scaled: the loudest is 1
  EXPECT_GT(env[95], 0.9f);
  EXPECT_THROW(audio_envelope(dir.file("missing.wav")), Error);
}

}  // namespace
}  // namespace robodance::dance
