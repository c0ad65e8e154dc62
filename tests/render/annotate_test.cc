// Camera projection and boxes: a camera 1 m above the origin looking down, on an inline model.
#include "replanbench/render/annotate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "replanbench/sim/world.h"

namespace replanbench::render {
namespace {

// the camera at z = 1 m looks along its -z, straight down onto the plane z = 0; 90 deg fovy
constexpr const char* kXml = R"(
<mujoco>
  <worldbody>
    <camera name="top" pos="0 0 1" fovy="90"/>
    <site name="origin" pos="0 0 0"/>
  </worldbody>
</mujoco>)";

class AnnotateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = sim::World::LoadXmlString(kXml);
    sim_ = std::make_unique<sim::Sim>(world_);
    sim_->Forward();
    cam_ = world_->CameraId("top");
  }
  std::optional<Pixel> Project(double x, double y, double z, int w = 200, int h = 100) {
    const double p[3] = {x, y, z};
    return ProjectToPixel(world_->model(), sim_->data(), cam_, p, w, h);
  }
  std::shared_ptr<const sim::World> world_;
  std::unique_ptr<sim::Sim> sim_;
  int cam_ = -1;
};

TEST_F(AnnotateTest, TheOpticalAxisLandsOnTheImageCentre) {
  const auto p = Project(0, 0, 0);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->u, 100);
  EXPECT_EQ(p->v, 50);
}

TEST_F(AnnotateTest, FocalLengthFollowsTheVerticalFieldOfView) {
  // fovy 90 deg: f = h / 2 = 50 px; a point 0.5 m off the axis at 1 m depth is 25 px off centre
  const auto right = Project(0.5, 0, 0);
  ASSERT_TRUE(right.has_value());
  EXPECT_EQ(right->u, 125);
  EXPECT_EQ(right->v, 50);
  // camera y is world y here (no rotation), and image rows grow downwards
  const auto up = Project(0, 0.5, 0);
  ASSERT_TRUE(up.has_value());
  EXPECT_EQ(up->u, 100);
  EXPECT_EQ(up->v, 25);
  // twice the depth, half the offset
  const auto far = Project(0.5, 0, -1);
  ASSERT_TRUE(far.has_value());
  EXPECT_EQ(far->u, 113);  // 100 + 12.5, rounded away from zero
}

TEST_F(AnnotateTest, PointsBehindTheCameraHaveNoPixel) {
  EXPECT_FALSE(Project(0, 0, 2).has_value());
  EXPECT_FALSE(Project(0, 0, 1).has_value());  // in the camera's plane
}

TEST(DrawBoxOutlineTest, DrawsTheOutlineOnlyAndClipsAtTheBorder) {
  Image img(10, 10, 3);
  DrawBoxOutline(&img, Pixel{5, 5}, 2, {200, 10, 20});
  EXPECT_EQ(img.At(3, 3)[0], 200);
  EXPECT_EQ(img.At(7, 5)[1], 10);
  EXPECT_EQ(img.At(5, 7)[2], 20);
  EXPECT_EQ(img.At(5, 5)[0], 0);  // inside stays
  EXPECT_EQ(img.At(8, 8)[0], 0);  // outside stays
  int painted = 0;
  for (int y = 0; y < 10; ++y) {
    for (int x = 0; x < 10; ++x) painted += img.At(x, y)[0] == 200 ? 1 : 0;
  }
  EXPECT_EQ(painted, 16);  // the 5 x 5 square's border
  // a box over the corner draws the part inside and nothing else
  Image corner(4, 4, 3);
  DrawBoxOutline(&corner, Pixel{0, 0}, 3, {1, 2, 3});
  EXPECT_EQ(corner.At(3, 0)[0], 1);
  EXPECT_EQ(corner.At(0, 3)[0], 1);
  EXPECT_EQ(corner.At(1, 1)[0], 0);
}

}  // namespace
}  // namespace replanbench::render
