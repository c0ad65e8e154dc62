#include "replanbench/video/motion.h"

#include <algorithm>

#include "replanbench/common/check.h"
#include "replanbench/render/renderer.h"
#include "replanbench/sim/data_pool.h"
#include "replanbench/sim/mujoco_guard.h"

namespace replanbench::video {

MotionRecorder::MotionRecorder(double period_s) : period_(period_s > 0 ? period_s : 0.1) {}

void MotionRecorder::Keep(const sim::Sim& sim) {
  const mjData* d = sim.data();
  samples_.push_back(
      MotionSample{d->time, std::vector<mjtNum>(d->qpos, d->qpos + sim.model()->nq)});
  next_ = d->time + period_;
}

void MotionRecorder::Start(const sim::Sim& sim) {
  sim_ = &sim;
  waiting_ = false;
  Keep(sim);
}

void MotionRecorder::StartOnNextStep() {
  sim_ = nullptr;
  waiting_ = true;
}

void MotionRecorder::Stop() {
  if (sim_) Keep(*sim_);
  sim_ = nullptr;
  waiting_ = false;
}

std::vector<MotionSample> MotionRecorder::Take() {
  std::vector<MotionSample> out;
  out.swap(samples_);
  return out;
}

void MotionRecorder::OnStep(const sim::Sim& sim) noexcept {
  // a state at or past the next sample time; a rolled-back stride moves the time back
  if (waiting_) {
    waiting_ = false;
    sim_ = &sim;
    Keep(sim);
    return;
  }
  if (&sim != sim_) return;
  const double t = sim.data()->time;
  if (t + 1e-9 >= next_) {
    Keep(sim);
  } else if (t < next_ - period_) {
    next_ = t + period_;
  }
}

std::vector<Image> RenderMotion(const sim::World& world, const std::vector<MotionSample>& samples,
                                const std::string& camera, int width, int height) {
  std::vector<Image> frames;
  if (samples.empty()) return frames;
  render::RenderOptions options;
  options.max_width = std::max(width, 16);
  options.max_height = std::max(height, 16);
  render::Renderer renderer(world, options);
  const mjModel* m = world.model();
  mjData* d = nullptr;
  sim::GuardedCallOrThrow("video::RenderMotion", [&] { d = sim::MakeData(m); });
  RB_CHECK(d != nullptr);
  struct Release {
    mjData* d;
    ~Release() { sim::ReleaseData(d); }
  } release{d};
  for (const MotionSample& s : samples) {
    std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
    std::fill(d->qvel, d->qvel + m->nv, 0.0);
    d->time = s.time;
    sim::GuardedCallOrThrow("video::RenderMotion", [&] { mj_forward(m, d); });
    frames.push_back(renderer.Rgb(d, camera, width, height));
  }
  return frames;
}

}  // namespace replanbench::video
