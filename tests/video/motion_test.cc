// The motion recorder: what it samples, and that observing a Sim changes nothing in it.
#include "replanbench/video/motion.h"

#include <gtest/gtest.h>

#include <cstring>

#include "replanbench/sim/world.h"

namespace replanbench::video {
namespace {

// a box dropped onto a plane, a hinged pendulum swinging beside it
constexpr const char* kScene = R"(
<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.3"><freejoint/><geom type="box" size="0.05 0.05 0.05" mass="0.2"/></body>
    <body pos="0.3 0 0.5">
      <joint type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>)";

std::vector<mjtNum> StateOf(const sim::Sim& s) {
  const mjData* d = s.data();
  const mjModel* m = s.model();
  std::vector<mjtNum> v(d->qpos, d->qpos + m->nq);
  v.insert(v.end(), d->qvel, d->qvel + m->nv);
  v.push_back(d->time);
  return v;
}

TEST(MotionRecorderTest, ObservingChangesNoBit) {
  auto world = sim::World::LoadXmlString(kScene, "drop");
  sim::Sim plain(world), observed(world);
  plain.Step(400);
  MotionRecorder recorder(0.1);
  {
    sim::ScopedStepObserver observe(&recorder);
    recorder.Start(observed);
    for (int i = 0; i < 4; ++i) observed.Step(100);
    recorder.Stop();
  }
  const std::vector<mjtNum> a = StateOf(plain), b = StateOf(observed);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(mjtNum)), 0);
  // the start, one sample per 0.1 s of the 0.8 s, and the end
  const std::vector<MotionSample> samples = recorder.Take();
  ASSERT_EQ(samples.size(), 2u + 8u);
  EXPECT_DOUBLE_EQ(samples.front().time, 0.0);
  EXPECT_NEAR(samples[1].time, 0.1, 1e-9);
  EXPECT_NEAR(samples.back().time, 0.8, 1e-9);
  // the box fell
  EXPECT_LT(samples.back().qpos[2], samples.front().qpos[2] - 0.1);
  EXPECT_TRUE(recorder.Take().empty());
}

TEST(MotionRecorderTest, RecordsOnlyItsSimAndOnlyWhileStarted) {
  auto world = sim::World::LoadXmlString(kScene, "drop");
  sim::Sim mine(world), other(world);
  MotionRecorder recorder(0.05);
  sim::ScopedStepObserver observe(&recorder);
  mine.Step(50);  // not started yet
  EXPECT_TRUE(recorder.samples().empty());
  recorder.StartOnNextStep();
  mine.Step(1);  // the first Sim to step is the one recorded
  other.Step(100);
  mine.Step(49);
  recorder.Stop();
  mine.Step(100);
  const std::vector<MotionSample> samples = recorder.Take();
  ASSERT_EQ(samples.size(), 3u);  // after the first step, at 0.15 s, at the stop
  EXPECT_NEAR(samples[0].time, 0.102, 1e-9);
  EXPECT_NEAR(samples[1].time, 0.152, 1e-9);
  EXPECT_NEAR(samples[2].time, 0.2, 1e-9);
}

TEST(MotionRecorderTest, NoObserverOutsideItsScope) {
  auto world = sim::World::LoadXmlString(kScene, "drop");
  sim::Sim s(world);
  MotionRecorder recorder(0.01);
  {
    sim::ScopedStepObserver observe(&recorder);
    recorder.Start(s);
  }
  s.Step(100);
  EXPECT_EQ(recorder.samples().size(), 1u);  // only the start
}

}  // namespace
}  // namespace replanbench::video
