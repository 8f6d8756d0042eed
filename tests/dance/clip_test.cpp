// Tests for src/dance/clip.cpp: what a video shows, without rendering it.
#include "robodance/dance/clip.hpp"

#include <gtest/gtest.h>

#include "robodance/error.hpp"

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

}  // namespace
}  // namespace robodance::dance
