// The grip task in the simulated cell: answers played in MuJoCo and judged by the environment's
// judges (the direction and size of the change from the numbers, the requirement from what the
// played grip measured).
#include "replanbench/env/mujoco_grip.h"

#include <gtest/gtest.h>

#include "replanbench/env/grip_rules.h"
#include "replanbench/env/mujoco_environment.h"

namespace replanbench::env {
namespace {

std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::LoadCell();
  return world;
}

// one judged step from `start` on `arm`'s piece, then "Task Done"
loop::Scenario GripScenario(loop::Arm arm, GripSetting start, loop::GripExpectation e) {
  loop::Scenario s;
  s.id = "grip_test";
  s.file = "grip_test.json";
  s.task = loop::TaskKind::kGrip;
  s.start_keyframe = "fixation";
  s.arm = arm;
  s.grip_start = start;
  loop::ScenarioStep step;
  step.instruction = "Hold it more firmly";
  step.grip = e;
  loop::ScenarioStep done;
  done.instruction = "Task Done";
  done.task_done = true;
  s.steps = {step, done};
  return s;
}

loop::GripExpectation Firmer(double new_force) {
  loop::GripExpectation e;
  e.force = loop::GripDirection::kIncrease;
  e.size = loop::GripSize::kLarge;
  e.requirement.kind = loop::GripRequirement::Kind::kFirm;
  e.requirement.max_slip_mm = 2.0;
  e.requirement.push_n = 1.2 * new_force;
  e.requirement.twist_nm = 0.01 * new_force;
  e.requirement.duration_s = 0.5;
  return e;
}

loop::GripExpectation Lighter(double cap) {
  loop::GripExpectation e;
  e.force = loop::GripDirection::kDecrease;
  e.size = loop::GripSize::kLarge;
  e.requirement.kind = loop::GripRequirement::Kind::kLight;
  e.requirement.force_cap_n = cap;
  e.requirement.slide_force_n = 2.4 * cap;
  e.requirement.duration_s = 0.5;
  return e;
}

struct Played {
  bool selection_ok = false;
  bool transition_ok = false;
  loop::ExecutionResult result;
};

// makes the environment, judges the answer `to`, plays it and judges the transition
Played Play(const loop::Scenario& s, GripSetting to) {
  MujocoEnvironmentFactory factory(Cell());
  auto env = factory.Make(s, 1, {});
  const int initial = 0;
  env->Capture(initial, "initial");
  env->BeginStep(0, s.steps[0]);
  loop::Selection answer;
  answer.ids = {GripId(to)};
  Played p;
  p.selection_ok = env->JudgeSelection(answer).ok;
  loop::ExecuteRequest request;
  request.task = s.task;
  request.selection = &answer;
  p.result = env->Execute(request);
  env->Capture(1, "after");
  p.transition_ok = env->JudgeTransition(initial, 1).ok;
  EXPECT_EQ(env->prompt_facts()->CurrentGrip(), to);
  return p;
}

TEST(MujocoGripTest, AFirmerAnswerPassesTheJudge) {
  const loop::Scenario s = GripScenario(loop::Arm::kLeft, {85.0, 40.0}, Firmer(80.5));
  const Played p = Play(s, {85.0, 80.5});
  EXPECT_TRUE(p.selection_ok);
  EXPECT_TRUE(p.transition_ok) << p.result.detail;
  EXPECT_TRUE(p.result.executed);
  EXPECT_EQ(p.result.failure_kind, FailureKind::kNone);
  ASSERT_TRUE(p.result.grip.has_value());
  EXPECT_TRUE(p.result.grip->held);
  EXPECT_LE(p.result.grip->slip_mm, 2.0);
  EXPECT_NEAR(p.result.grip->push_n, 96.6, 1e-9);
}

TEST(MujocoGripTest, AWrongDirectionFailsThroughTheJudge) {
  // "hold it more firmly" answered by loosening: the judge's direction verdict fails, and the
  // worker's push pulls the piece through the pads
  const loop::Scenario s = GripScenario(loop::Arm::kLeft, {85.0, 40.0}, Firmer(80.5));
  const Played p = Play(s, {85.0, 10.0});
  EXPECT_FALSE(p.selection_ok);
  EXPECT_FALSE(p.transition_ok);
  EXPECT_TRUE(p.result.failure_kind == FailureKind::kGripSlip ||
              p.result.failure_kind == FailureKind::kGripDropped)
      << FailureKindName(p.result.failure_kind);
}

TEST(MujocoGripTest, ATooSmallChangeFailsThroughTheJudge) {
  // one newton more is no large change (1 / 90 of the range)
  const loop::Scenario s = GripScenario(loop::Arm::kRight, {85.0, 40.0}, Firmer(80.5));
  const Played p = Play(s, {85.0, 41.0});
  EXPECT_FALSE(p.selection_ok);
  EXPECT_FALSE(p.transition_ok);
}

TEST(MujocoGripTest, ALightRequirementCapsThePadForce) {
  const loop::Scenario s = GripScenario(loop::Arm::kRight, {85.0, 60.0}, Lighter(25.0));
  const Played light = Play(s, {85.0, 19.5});
  EXPECT_TRUE(light.selection_ok);
  EXPECT_TRUE(light.transition_ok) << light.result.detail;
  ASSERT_TRUE(light.result.grip.has_value());
  EXPECT_LE(light.result.grip->peak_force_n, 25.0);
  // a slight loosening only: the size verdict fails and the pads press over the cap
  const Played slight = Play(s, {85.0, 50.0});
  EXPECT_FALSE(slight.selection_ok);
  EXPECT_FALSE(slight.transition_ok);
  EXPECT_EQ(slight.result.failure_kind, FailureKind::kGripTooFirm);
}

TEST(MujocoGripTest, StartSettingAndRangesAsThePromptStatesThem) {
  const loop::Scenario s = GripScenario(loop::Arm::kLeft, {70.0, 30.0}, Firmer(70.5));
  MujocoEnvironmentFactory factory(Cell());
  auto env = factory.Make(s, 1, {});
  EXPECT_TRUE(env->Candidates().empty());
  ASSERT_TRUE(env->prompt_facts()->GripRanges().has_value());
  EXPECT_EQ(env->prompt_facts()->GripRanges()->force_max_n, 100.0);
  EXPECT_EQ(env->prompt_facts()->CurrentGrip(), (GripSetting{70.0, 30.0}));
  loop::Scenario bad = s;
  bad.grip_start = GripSetting{30.0, 30.0};  // the 40 mm piece does not fit a 30 mm opening
  EXPECT_THROW(factory.Make(bad, 1, {}), InputError);
}

TEST(GripFailureKindTest, FromTheMeasurement) {
  loop::GripRequirement firm;
  firm.kind = loop::GripRequirement::Kind::kFirm;
  firm.max_slip_mm = 2.0;
  GripMeasurement m;
  m.held = true;
  m.slip_mm = 0.5;
  EXPECT_EQ(GripFailureKind(m, firm), FailureKind::kNone);
  m.slip_mm = 3.0;
  EXPECT_EQ(GripFailureKind(m, firm), FailureKind::kGripSlip);
  m.held = false;
  EXPECT_EQ(GripFailureKind(m, firm), FailureKind::kGripDropped);
  loop::GripRequirement light;
  light.kind = loop::GripRequirement::Kind::kLight;
  light.force_cap_n = 20.0;
  m = {};
  m.held = true;
  m.peak_force_n = 25.0;
  EXPECT_EQ(GripFailureKind(m, light), FailureKind::kGripTooFirm);
}

}  // namespace
}  // namespace replanbench::env
