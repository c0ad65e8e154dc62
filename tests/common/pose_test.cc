#include "replanbench/common/pose.h"

#include <gtest/gtest.h>

namespace replanbench {
namespace {

// The paper's convention, read in the robot's frame: a displacement to the robot's left (+y in
// WAIST) is "Left" (+x in the instruction frame), up (+z) is "Up" (+y).
TEST(InstructionFrameTest, PaperConventionIsPinned) {
  InstructionFrame f;
  const Vec3 left_W(0, 0.05, 0), right_W(0, -0.05, 0), up_W(0, 0, 0.05), down_W(0, 0, -0.05);
  EXPECT_GT(f.ToInstruction(left_W).x(), 0);
  EXPECT_LT(f.ToInstruction(right_W).x(), 0);
  EXPECT_GT(f.ToInstruction(up_W).y(), 0);
  EXPECT_LT(f.ToInstruction(down_W).y(), 0);
  EXPECT_EQ(DirectionAxis(Direction::kLeft), 0);
  EXPECT_EQ(DirectionSign(Direction::kLeft), 1);
  EXPECT_EQ(DirectionSign(Direction::kDown), -1);
  EXPECT_NEAR(f.R_IW().determinant(), 1.0, 1e-12);
  const Vec3 v(0.1, 0.2, 0.3);
  EXPECT_NEAR((f.ToWorld(f.ToInstruction(v)) - v).norm(), 0, 1e-12);
}

TEST(PoseTest, AngleBetween) {
  Quat a = Quat::Identity();
  Quat b(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  EXPECT_NEAR(AngleBetween(a, b), 0.3, 1e-12);
  Quat neg(-b.w(), -b.x(), -b.y(), -b.z());
  EXPECT_NEAR(AngleBetween(b, neg), 0.0, 1e-6);
}

}  // namespace
}  // namespace replanbench
