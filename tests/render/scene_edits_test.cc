// Scene edits: a default edit draws the model as it is, each edit changes what it should, and
// the colour temperature follows the documented fit.
#include "replanbench/render/scene_edits.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "replanbench/common/image.h"
#include "replanbench/render/annotate.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/world.h"

namespace replanbench::render {
namespace {

constexpr int kW = 320, kH = 180;

std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::Load(std::string(RB_SOURCE_DIR) + "/models/cell.xml");
  return world;
}

double MeanChannel(const Image& img, int c) {
  double s = 0;
  for (std::size_t i = c; i < img.pixels.size(); i += 3) s += img.pixels[i];
  return s / (img.pixels.size() / 3.0);
}

double MeanGrey(const Image& img) {
  return (MeanChannel(img, 0) + MeanChannel(img, 1) + MeanChannel(img, 2)) / 3;
}

TEST(KelvinToRgbTest, WhiteAt6600AndWarmerBelow) {
  const auto white = KelvinToRgb(6600);
  EXPECT_NEAR(white[0], 1, 1e-9);
  EXPECT_NEAR(white[1], 1, 0.01);
  EXPECT_NEAR(white[2], 1, 1e-9);
  const auto warm = KelvinToRgb(3000);
  EXPECT_DOUBLE_EQ(warm[0], 1);
  EXPECT_LT(warm[2], 0.7);
  EXPECT_GT(warm[1], warm[2]);
  const auto cold = KelvinToRgb(12000);
  EXPECT_LT(cold[0], cold[2]);
}

TEST(SceneEditsTest, DefaultIsTheModelAndEachEditChangesWhatItShould) {
  auto world = Cell();
  sim::Sim sim(world);
  sim.ResetToKeyframe("tools");
  sim.Forward();
  Renderer r(*world, {kW, kH, Quality::kFast});
  const Image plain = r.Rgb(sim.data(), "webcam", kW, kH);
  r.SetEdits(SceneEdits{});
  EXPECT_EQ(r.Rgb(sim.data(), "webcam", kW, kH).pixels, plain.pixels);

  SceneEdits warm;
  warm.temperature_k = 2500;
  r.SetEdits(warm);
  const Image w = r.Rgb(sim.data(), "webcam", kW, kH);
  EXPECT_LT(MeanChannel(w, 2) / MeanChannel(w, 0), MeanChannel(plain, 2) / MeanChannel(plain, 0));

  SceneEdits turned;
  turned.key_light = mj_name2id(world->model(), mjOBJ_LIGHT, "key");
  turned.key_azimuth_deg = 90;
  r.SetEdits(turned);
  EXPECT_NE(r.Rgb(sim.data(), "webcam", kW, kH).pixels, plain.pixels);

  // a moved camera: the image and the projection of a point move together
  SceneEdits moved;
  moved.camera = world->CameraId("webcam");
  moved.camera_rotation_deg = {5, 0, 0};
  r.SetEdits(moved);
  EXPECT_NE(r.Rgb(sim.data(), "webcam", kW, kH).pixels, plain.pixels);
  const double* p = sim.data()->xpos + 3 * world->BodyId("driver_3");
  const auto a = ProjectToPixel(world->model(), sim.data(), moved.camera, p, kW, kH);
  const auto b = ProjectToPixel(
      EffectiveCameraPose(world->model(), sim.data(), moved.camera, moved), p, kW, kH);
  ASSERT_TRUE(a && b);
  EXPECT_GT(b->u, a->u + 5);  // panned left (about +y): the scene moves right

  // a colour on the tool stand's geoms
  SceneEdits white;
  const int stand = world->BodyId("tool_stand");
  for (int g = 0; g < world->model()->ngeom; ++g) {
    if (world->model()->geom_bodyid[g] == stand) white.colors.push_back({g, {1, 1, 1, 1}});
  }
  r.SetEdits(white);
  EXPECT_GT(MeanGrey(r.Rgb(sim.data(), "webcam", kW, kH)), MeanGrey(plain));

  // an extra geom in front of the driver hides it, and is no body of the segmentation
  SceneEdits hand;
  ExtraGeom box;
  box.size = {0.1, 0.1, 0.1};
  const double* c = sim.data()->cam_xpos + 3 * world->CameraId("webcam");
  for (int k = 0; k < 3; ++k) box.pos[k] = 0.5 * (c[k] + p[k]);
  hand.extra = {box};
  r.SetEdits({});
  const long before = r.VisiblePixels(sim.data(), "webcam", "driver_3", kW, kH);
  r.SetEdits(hand);
  EXPECT_LT(r.VisiblePixels(sim.data(), "webcam", "driver_3", kW, kH), before / 4);
  EXPECT_EQ(r.CoveredPixels(sim.data(), "webcam", "driver_3", kW, kH), [&] {
    r.SetEdits({});
    return r.CoveredPixels(sim.data(), "webcam", "driver_3", kW, kH);
  }());
  r.SetEdits({});
  EXPECT_EQ(r.Rgb(sim.data(), "webcam", kW, kH).pixels, plain.pixels);
}

}  // namespace
}  // namespace replanbench::render
