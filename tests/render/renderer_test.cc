// Off-screen rendering of the cell: non-blank images, segmentation, depth, visibility.
#include "replanbench/render/renderer.h"

#include <gtest/gtest.h>
#include <link.h>

#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/sim/mujoco_guard.h"
#include "replanbench/sim/world.h"

namespace replanbench::render {
namespace {

constexpr int kW = 640, kH = 360;

std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::Load(std::string(RB_SOURCE_DIR) + "/models/cell.xml");
  return world;
}

// One renderer per test binary (per thread), reused by every test, as in production.
Renderer& SharedRenderer() {
  static Renderer renderer(*Cell(), {kW, kH, Quality::kFast});
  return renderer;
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override { sim::TakeThreadWarnings(); }
  void TearDown() override {
    for (const std::string& w : sim::TakeThreadWarnings()) ADD_FAILURE() << "MuJoCo: " << w;
  }
};

int CountLoaded(const char* needle) {
  struct Ctx {
    const char* needle;
    int count;
  } ctx{needle, 0};
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* data) {
        auto* c = static_cast<Ctx*>(data);
        if (info->dlpi_name && std::string(info->dlpi_name).find(c->needle) != std::string::npos)
          ++c->count;
        return 0;
      },
      &ctx);
  return ctx.count;
}

TEST_F(RenderTest, NoEglInTheProcess) {
  // MuJoCo 2.2.2 probes eglGetProcAddress first: an EGL library in the process would take GL
  // away from OSMesa
  SharedRenderer();
  EXPECT_EQ(CountLoaded("libEGL"), 0);
  EXPECT_EQ(CountLoaded("libglfw"), 0);
  EXPECT_EQ(CountLoaded("libOSMesa"), 1);
}

TEST_F(RenderTest, EveryKeyframeWebcamViewIsNotBlankAndShowsTheTaskObjects) {
  auto world = Cell();
  const char* bodies[] = {"extrusion_300", "extrusion_200", "driver_2", "driver_2_5",
                          "driver_3",      "driver_4",      "driver_5", "driver_6"};
  for (const char* key : {"home", "fixation", "tools"}) {
    sim::Sim sim(world);
    sim.ResetToKeyframe(key);
    const Image rgb = SharedRenderer().Rgb(sim.data(), "webcam", kW, kH);
    ASSERT_EQ(rgb.width, kW);
    EXPECT_GT(GreyStdDev(rgb), 10.0) << key;
    const Segmentation seg = SharedRenderer().Segment(sim.data(), "webcam", kW, kH);
    for (const char* b : bodies) {
      EXPECT_GT(seg.Count(world->BodyId(b)), 20) << key << ": " << b << " not in view";
    }
    for (const std::string arm : {"LARM", "RARM"}) {
      long gripper = 0;
      for (const char* part : {"_gripper_base", "_gripper_finger_a", "_gripper_finger_b"}) {
        gripper += seg.Count(world->BodyId(arm + part));
      }
      EXPECT_GT(gripper, 20) << key << ": " << arm << " gripper not in view";
    }
  }
}

// Projects a point into the webcam image; false when behind the camera or outside.
bool Project(const mjModel* m, const mjData* d, int cam, const double* p, int* u, int* v,
             double* depth) {
  const double* c = d->cam_xpos + 3 * cam;
  const double* R = d->cam_xmat + 9 * cam;
  double pc[3];
  for (int i = 0; i < 3; ++i) {
    pc[i] = R[0 + i] * (p[0] - c[0]) + R[3 + i] * (p[1] - c[1]) + R[6 + i] * (p[2] - c[2]);
  }
  if (pc[2] >= 0) return false;
  const double f = 0.5 * kH / std::tan(0.5 * m->cam_fovy[cam] * M_PI / 180.0);
  *u = static_cast<int>(std::lround(0.5 * kW + f * pc[0] / -pc[2]));
  *v = static_cast<int>(std::lround(0.5 * kH - f * pc[1] / -pc[2]));
  *depth = -pc[2];
  return *u >= 0 && *u < kW && *v >= 0 && *v < kH;
}

// Depth and segmentation agree with the geometry: the pixel a driver handle projects to shows
// that driver at the handle's distance (less its 20 mm radius).
TEST_F(RenderTest, DepthAndSegmentationMatchProjectedGeometry) {
  auto world = Cell();
  sim::Sim sim(world);
  sim.ResetToKeyframe("home");
  const std::vector<float> depth = SharedRenderer().Depth(sim.data(), "webcam", kW, kH);
  const Segmentation seg = SharedRenderer().Segment(sim.data(), "webcam", kW, kH);
  const int cam = world->CameraId("webcam");
  for (const char* name : {"driver_2", "driver_4", "driver_6"}) {
    const int body = world->BodyId(name);
    double p[3];
    for (int i = 0; i < 3; ++i) p[i] = sim.data()->xpos[3 * body + i];
    p[2] += 0.1;  // handle centre
    int u = 0, v = 0;
    double z = 0;
    ASSERT_TRUE(Project(world->model(), sim.data(), cam, p, &u, &v, &z)) << name;
    EXPECT_EQ(seg.At(u, v), body) << name << " at pixel " << u << "," << v;
    EXPECT_NEAR(depth[std::size_t(v) * kW + u], z - 0.02, 0.02) << name;
  }
}

TEST_F(RenderTest, VisibleFractionDropsWhenSomethingIsInFront) {
  auto world = Cell();
  sim::Sim sim(world);
  sim.ResetToKeyframe("home");
  const double clear = SharedRenderer().VisibleFraction(sim.data(), "webcam", "driver_6", kW, kH);
  EXPECT_GT(clear, 0.9);
  EXPECT_LE(clear, 1.0);
  // hold the 300 mm extrusion upright in the air between the webcam and driver_6
  const int d6 = world->BodyId("driver_6");
  const int cam = world->CameraId("webcam");
  const double* c = sim.data()->cam_xpos + 3 * cam;
  double target[3];
  for (int i = 0; i < 3; ++i) target[i] = sim.data()->xpos[3 * d6 + i];
  target[2] += 0.1;
  const int a = world->JointQposAddress("extrusion_300");
  for (int i = 0; i < 3; ++i) sim.data()->qpos[a + i] = 0.5 * (c[i] + target[i]);
  sim.data()->qpos[a + 3] = 1;
  sim.data()->qpos[a + 4] = sim.data()->qpos[a + 5] = sim.data()->qpos[a + 6] = 0;
  sim.Forward();
  const double occluded =
      SharedRenderer().VisibleFraction(sim.data(), "webcam", "driver_6", kW, kH);
  EXPECT_LT(occluded, 0.5 * clear);
  // a body out of view
  EXPECT_EQ(SharedRenderer().VisibleFraction(sim.data(), "head_left", "WAIST", kW, kH), 0.0);
}

double MeanGrey(const Image& img) {
  double s = 0;
  for (auto p : img.pixels) s += p;
  return s / img.pixels.size();
}

TEST_F(RenderTest, LightScaleDarkensAndRenderingIsRepeatable) {
  auto world = Cell();
  sim::Sim sim(world);
  sim.ResetToKeyframe("tools");
  Renderer& r = SharedRenderer();
  const Image a = r.Rgb(sim.data(), "webcam", kW, kH);
  const Image b = r.Rgb(sim.data(), "webcam", kW, kH);
  EXPECT_EQ(PixelHash(a), PixelHash(b));
  r.SetLightScale(0.4);
  const Image dark = r.Rgb(sim.data(), "webcam", kW, kH);
  r.SetLightScale(1.0);
  EXPECT_LT(MeanGrey(dark), 0.8 * MeanGrey(a));
}

TEST_F(RenderTest, HighQualityRendersAndHeadCamerasSeeTheBench) {
  auto world = Cell();
  sim::Sim sim(world);
  sim.ResetToKeyframe("fixation");
  Renderer high(*world, {320, 240, Quality::kHigh});
  const Image img = high.Rgb(sim.data(), "webcam", 320, 240);
  EXPECT_GT(GreyStdDev(img), 10.0);
  // segmentation of a multisampled renderer still gives clean ids
  const Segmentation seg = high.Segment(sim.data(), "head_left", 320, 240);
  EXPECT_GT(seg.Count(world->BodyId("extrusion_300")) + seg.Count(world->BodyId("extrusion_200")),
            50);
  for (int id : seg.body) ASSERT_GE(id, -1);
  for (int id : seg.body) ASSERT_LT(id, world->model()->nbody);
}

// One World shared by threads, one Sim and one Renderer per thread: every thread draws the same
// picture as a single thread does.
TEST_F(RenderTest, ThreadsWithTheirOwnRenderersAgree) {
  auto world = Cell();
  sim::Sim ref_sim(world);
  ref_sim.ResetToKeyframe("fixation");
  ref_sim.Step(20);
  const std::string expected = PixelHash(SharedRenderer().Rgb(ref_sim.data(), "webcam", 160, 120));
  std::vector<std::string> hashes(3);
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      sim::Sim sim(world);
      sim.ResetToKeyframe("fixation");
      sim.Step(20);
      Renderer renderer(*world, {160, 120, Quality::kFast});
      hashes[t] = PixelHash(renderer.Rgb(sim.data(), "webcam", 160, 120));
    });
  }
  for (auto& th : threads) th.join();
  for (const std::string& h : hashes) EXPECT_EQ(h, expected);
}

TEST_F(RenderTest, BadRequestsAreInputErrors) {
  auto world = Cell();
  sim::Sim sim(world);
  EXPECT_THROW(SharedRenderer().Rgb(sim.data(), "no_camera", kW, kH), InputError);
  EXPECT_THROW(SharedRenderer().Rgb(sim.data(), "webcam", kW * 2, kH), InputError);
  EXPECT_THROW(SharedRenderer().VisibleFraction(sim.data(), "webcam", "nobody", kW, kH),
               InputError);
  EXPECT_THROW(ParseQuality("ultra"), InputError);
}

}  // namespace
}  // namespace replanbench::render
