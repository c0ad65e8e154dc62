// The MuJoCo environment's drawing and keying helpers: the evidence labels mark the target and
// the acting arm's gripper only, the boxes land on the image, and the key bytes follow every
// field of a State and the boundaries of texts.
#include "../../src/env/cell_render.h"

#include <gtest/gtest.h>

namespace replanbench::env {
namespace {

TEST(CellRenderTest, LabelsMarkTheTargetAndTheActingGripper) {
  const auto world = sim::World::LoadCell();
  render::Segmentation seg;
  seg.width = 4;
  seg.height = 1;
  seg.body = {world->BodyId("extrusion_300"), world->BodyId("LARM_gripper_finger_a"),
              world->BodyId("RARM_gripper_finger_a"), -1};
  const auto left = TargetAndGripperLabels(*world, seg, "extrusion_300", true);
  EXPECT_EQ(left->bits[0], LabelMask::kTarget);
  EXPECT_EQ(left->bits[1], LabelMask::kGripper);
  EXPECT_EQ(left->bits[2], 0);  // the other arm's gripper
  EXPECT_EQ(left->bits[3], 0);  // background
  const auto right = TargetAndGripperLabels(*world, seg, "", false);
  EXPECT_EQ(right->bits[0], 0);  // no target
  EXPECT_EQ(right->bits[1], 0);
  EXPECT_EQ(right->bits[2], LabelMask::kGripper);
}

TEST(CellRenderTest, BoxesAreDrawnWhereTheTcpsAndTheTargetProject) {
  const auto world = sim::World::LoadCell();
  sim::Sim sim(world);
  sim.ResetToKeyframe("fixation");
  Image img(640, 360, 3);
  AnnotateTcpsAndTarget(&img, *world, sim.data(), "webcam",
                        {world->SiteId("LARM_tcp"), world->SiteId("RARM_tcp")}, "extrusion_300",
                        {});
  int red = 0, green = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.At(x, y);
      red += p[0] == 230 && p[1] == 30 && p[2] == 30;
      green += p[0] == 30 && p[1] == 200 && p[2] == 60;
    }
  }
  EXPECT_GT(red, 0);
  EXPECT_GT(green, 0);
}

TEST(CellRenderTest, KeyBytesFollowEveryFieldAndTextBoundaries) {
  sim::State a;
  a.qpos = {1.0, 2.0};
  sim::State b = a;
  std::string x, y;
  AppendState(a, &x);
  AppendState(b, &y);
  EXPECT_EQ(x, y);
  b.qvel = {0.0};
  y.clear();
  AppendState(b, &y);
  EXPECT_NE(x, y);
  b = a;
  b.warning_counts[0] = 1;
  y.clear();
  AppendState(b, &y);
  EXPECT_NE(x, y);
  // "ab" + "c" is not "a" + "bc"
  std::string s, t;
  AppendText("ab", &s);
  AppendText("c", &s);
  AppendText("a", &t);
  AppendText("bc", &t);
  EXPECT_NE(s, t);
}

}  // namespace
}  // namespace replanbench::env
