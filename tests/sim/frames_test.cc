// SitePose against MuJoCo's own site frame, on an inline model with a rotated, offset site.
#include "replanbench/sim/frames.h"

#include <gtest/gtest.h>

#include <cmath>

#include "replanbench/sim/world.h"

namespace replanbench::sim {
namespace {

// a body turned 90 deg about z at (1, 2, 3) carries a site 0.5 m along its own x
constexpr const char* kXml = R"(
<mujoco>
  <worldbody>
    <body name="b" pos="1 2 3" euler="0 0 90">
      <site name="s" pos="0.5 0 0"/>
    </body>
  </worldbody>
</mujoco>)";

TEST(SitePoseTest, MatchesTheBodyFrameComposedWithTheSiteOffset) {
  auto world = World::LoadXmlString(kXml);
  Sim sim(world);
  sim.Forward();
  const Pose X_WS = SitePose(sim.data(), world->SiteId("s"));
  // the body's x axis is the world's y: the site lies at (1, 2.5, 3)
  EXPECT_NEAR(X_WS.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(X_WS.translation().y(), 2.5, 1e-12);
  EXPECT_NEAR(X_WS.translation().z(), 3.0, 1e-12);
  // its x axis points along world +y, its y axis along world -x
  EXPECT_NEAR(X_WS.linear()(1, 0), 1.0, 1e-12);
  EXPECT_NEAR(X_WS.linear()(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(X_WS.linear()(2, 2), 1.0, 1e-12);
  // and the rotation is the one of MuJoCo's quaternion of the body
  const mjData* d = sim.data();
  const int b = world->BodyId("b");
  const Quat q(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
  EXPECT_TRUE(X_WS.linear().isApprox(q.toRotationMatrix(), 1e-12));
}

}  // namespace
}  // namespace replanbench::sim
