// Wall-clock times (UseRealTime): llvmpipe draws on worker threads, so the main thread's CPU
// time says little.
//
// Speed of the cell: model load, off-screen frames at two sizes and two qualities (through
// render::Renderer and through a bare MuJoCo + OSMesa loop for comparison), segmentation, and
// mj_step of the cell.
//
//   build/bench/bench_render                      # everything
//   build/bench/bench_render --benchmark_filter=Rgb
#include <GL/osmesa.h>
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "replanbench/render/renderer.h"
#include "replanbench/sim/mujoco_guard.h"
#include "replanbench/sim/world.h"

namespace {

using replanbench::render::Quality;
using replanbench::render::Renderer;
using replanbench::sim::Sim;
using replanbench::sim::World;

const std::string kCell = std::string(RB_SOURCE_DIR) + "/models/cell.xml";

std::shared_ptr<const World> Cell() {
  static auto world = World::Load(kCell);
  return world;
}

void BM_ModelLoad(benchmark::State& state) {
  for (auto _ : state) {
    auto world = World::Load(kCell);
    benchmark::DoNotOptimize(world->model());
  }
}
BENCHMARK(BM_ModelLoad)->Unit(benchmark::kMillisecond)->UseRealTime();

// args: width, height, quality (0 fast, 1 high)
void BM_RendererRgb(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Quality q = state.range(2) ? Quality::kHigh : Quality::kFast;
  Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  Renderer renderer(*Cell(), {w, h, q});
  for (auto _ : state) {
    auto img = renderer.Rgb(sim.data(), "webcam", w, h);
    benchmark::DoNotOptimize(img.pixels.data());
  }
  state.SetLabel(q == Quality::kHigh ? "shadows+4xMSAA" : "fast");
}
BENCHMARK(BM_RendererRgb)
    ->Args({640, 480, 0})
    ->Args({1280, 720, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

// The same frame drawn by a bare loop straight on MuJoCo and OSMesa (no wrapper, no row flip).
void BM_BareMujocoOsmesa(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const bool high = state.range(2) != 0;
  replanbench::sim::InstallMujocoHooks();
  const mjModel* m = Cell()->model();
  Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  std::vector<unsigned char> buffer(std::size_t(w) * h * 4);
  OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h);
  mjModel settings = *m;
  settings.vis.global.offwidth = w;
  settings.vis.global.offheight = h;
  settings.vis.quality.offsamples = high ? 4 : 0;
  if (!high) settings.vis.quality.shadowsize = 0;
  mjvScene scn;
  mjrContext con;
  mjvOption opt;
  mjvCamera cam;
  mjv_defaultScene(&scn);
  mjr_defaultContext(&con);
  mjv_defaultOption(&opt);
  mjv_defaultCamera(&cam);
  mjv_makeScene(m, &scn, 2000);
  mjr_makeContext(&settings, &con, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &con);
  cam.type = mjCAMERA_FIXED;
  cam.fixedcamid = mj_name2id(m, mjOBJ_CAMERA, "webcam");
  std::vector<unsigned char> rgb(std::size_t(w) * h * 3);
  const mjrRect viewport = {0, 0, w, h};
  for (auto _ : state) {
    mjv_updateScene(m, sim.data(), &opt, nullptr, &cam, mjCAT_ALL, &scn);
    scn.flags[mjRND_SHADOW] = high;
    mjr_render(viewport, &scn, &con);
    mjr_readPixels(rgb.data(), nullptr, viewport, &con);
    benchmark::DoNotOptimize(rgb.data());
  }
  mjr_freeContext(&con);
  mjv_freeScene(&scn);
  OSMesaDestroyContext(ctx);
  state.SetLabel(high ? "shadows+4xMSAA" : "fast");
}
BENCHMARK(BM_BareMujocoOsmesa)
    ->Args({640, 480, 0})
    ->Args({1280, 720, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

void BM_RendererSegment(benchmark::State& state) {
  Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  Renderer renderer(*Cell(), {640, 480, Quality::kFast});
  for (auto _ : state) {
    auto seg = renderer.Segment(sim.data(), "webcam", 640, 480);
    benchmark::DoNotOptimize(seg.body.data());
  }
}
BENCHMARK(BM_RendererSegment)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RendererVisibleFraction(benchmark::State& state) {
  Sim sim(Cell());
  sim.ResetToKeyframe("tools");
  Renderer renderer(*Cell(), {640, 480, Quality::kFast});
  for (auto _ : state) {
    benchmark::DoNotOptimize(renderer.VisibleFraction(sim.data(), "webcam", "driver_2", 640, 480));
  }
}
BENCHMARK(BM_RendererVisibleFraction)->Unit(benchmark::kMillisecond)->UseRealTime();

// One Sim::Step (mj_step1 + gravity feed-forward + mj_step2) of the cell, in `fixation` (both
// grippers holding, all objects in contact).
void BM_SimStep(benchmark::State& state) {
  Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  int n = 0;
  for (auto _ : state) {
    sim.Step(1);
    if (++n == 5000) {
      state.PauseTiming();
      sim.ResetToKeyframe("fixation");
      n = 0;
      state.ResumeTiming();
    }
  }
  state.counters["ncon"] = sim.data()->ncon;
}
BENCHMARK(BM_SimStep)->Unit(benchmark::kMicrosecond);

// Plain mj_step on the same state, for comparison.
void BM_MjStep(benchmark::State& state) {
  Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  const mjModel* m = Cell()->model();
  mjData* d = sim.data();
  int n = 0;
  for (auto _ : state) {
    mj_step(m, d);
    if (++n == 5000) {
      state.PauseTiming();
      sim.ResetToKeyframe("fixation");
      n = 0;
      state.ResumeTiming();
    }
  }
}
BENCHMARK(BM_MjStep)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
