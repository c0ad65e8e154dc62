// The grip rules: direction and size verdicts from the numbers, the physical requirement, the
// stand-in's grip model, and the kinematic environment judging a played grip (a wrong-direction
// answer and a too-small change fail through the judge, a right one passes).
#include "replanbench/env/grip_rules.h"

#include <gtest/gtest.h>

#include "replanbench/env/kinematic_environment.h"

namespace replanbench::env {
namespace {

loop::GripExpectation Firmer(loop::GripSize size) {
  loop::GripExpectation e;
  e.force = loop::GripDirection::kIncrease;
  e.size = size;
  e.requirement.kind = loop::GripRequirement::Kind::kFirm;
  e.requirement.max_slip_mm = 2.0;
  e.requirement.push_n = 30.0;
  e.requirement.twist_nm = 0.5;
  return e;
}

TEST(GripRulesTest, DirectionAndSizeComeFromTheNumbers) {
  const GripLimits l = StandInGripLimits();  // force range 90 N
  const GripSetting now{70, 30};
  EXPECT_TRUE(JudgeGripChange(now, {70, 70.5}, Firmer(loop::GripSize::kLarge), l).ok());
  // the other way
  const GripChange opposite = JudgeGripChange(now, {70, 20}, Firmer(loop::GripSize::kLarge), l);
  EXPECT_FALSE(opposite.direction_ok);
  EXPECT_FALSE(opposite.ok());
  // the right way, too little for a large change (12 % of the range)
  const GripChange small = JudgeGripChange(now, {70, 40.8}, Firmer(loop::GripSize::kLarge), l);
  EXPECT_TRUE(small.direction_ok);
  EXPECT_FALSE(small.size_ok);
  // a slight change: 3..25 % of the range
  EXPECT_TRUE(JudgeGripChange(now, {70, 40.8}, Firmer(loop::GripSize::kSlight), l).ok());
  EXPECT_FALSE(JudgeGripChange(now, {70, 30.9}, Firmer(loop::GripSize::kSlight), l).ok());
  EXPECT_FALSE(JudgeGripChange(now, {70, 70.5}, Firmer(loop::GripSize::kSlight), l).ok());
  // no change at all is the wrong direction; the width (any) is not judged
  EXPECT_FALSE(JudgeGripChange(now, now, Firmer(loop::GripSize::kSlight), l).direction_ok);
  EXPECT_TRUE(JudgeGripChange(now, {140, 40.8}, Firmer(loop::GripSize::kSlight), l).ok());
}

TEST(GripRulesTest, SelectionJudgeRefusesWhatIsNoSettingInRange) {
  const GripLimits l = StandInGripLimits();
  loop::Selection s;
  s.ids = {GripId({30, 70})};  // the 40 mm piece does not fit
  EXPECT_FALSE(JudgeGripSelection(s, {70, 30}, Firmer(loop::GripSize::kLarge), l).ok);
  s.ids = {"7"};
  EXPECT_FALSE(JudgeGripSelection(s, {70, 30}, Firmer(loop::GripSize::kLarge), l).ok);
  s.ids = {GripId({70, 70.5})};
  const loop::JudgeResult ok = JudgeGripSelection(s, {70, 30}, Firmer(loop::GripSize::kLarge), l);
  EXPECT_TRUE(ok.ok);
  EXPECT_NE(ok.detail.find("\"direction_ok\":true"), std::string::npos);
}

TEST(GripRulesTest, StandInSlipFallsAndForceRisesWithTheCommandedForce) {
  const loop::GripRequirement firm = Firmer(loop::GripSize::kLarge).requirement;
  double last_slip = 1e9, last_force = -1;
  for (double f = 10; f <= 100; f += 10) {
    const GripMeasurement m = StandInGrip({70, f}, firm);
    EXPECT_LE(m.slip_mm, last_slip) << f;
    EXPECT_GT(m.peak_force_n, last_force) << f;
    last_slip = m.slip_mm;
    last_force = m.peak_force_n;
  }
  // 55 N of load against 2 mu F: held without slip from about 34 N
  EXPECT_GT(StandInGrip({70, 10}, firm).slip_mm, 10.0);
  EXPECT_EQ(StandInGrip({70, 40}, firm).slip_mm, 0.0);
  // the requirement on the measurements
  std::string why;
  EXPECT_FALSE(MeetsGripRequirement(StandInGrip({70, 25}, firm), firm, &why));
  EXPECT_FALSE(why.empty());
  EXPECT_TRUE(MeetsGripRequirement(StandInGrip({70, 40}, firm), firm));
  loop::GripRequirement light;
  light.kind = loop::GripRequirement::Kind::kLight;
  light.force_cap_n = 25;
  EXPECT_TRUE(MeetsGripRequirement(StandInGrip({70, 20}, light), light));
  EXPECT_FALSE(MeetsGripRequirement(StandInGrip({70, 30}, light), light));
  EXPECT_FALSE(MeetsGripRequirement(StandInGrip({70, 3}, light), light));  // drops it
}

// plays one grip answer in the kinematic environment and judges the step
loop::TransitionJudgement PlayAndJudge(const GripSetting& answer) {
  loop::Scenario s =
      loop::LoadScenario(std::string(RB_SOURCE_DIR) + "/tests/data/grip/grip_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 1, {});
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  loop::Selection sel;
  sel.ids = {GripId(answer)};
  loop::ExecuteRequest q{loop::TaskKind::kGrip, 0, 0, &sel, nullptr};
  const loop::ExecutionResult r = env->Execute(q);
  EXPECT_TRUE(r.grip.has_value());
  env->Capture(1, "after");
  return env->JudgeTransition(0, 1);
}

TEST(GripRulesTest, KinematicJudgeFailsAWrongDirectionAndATooSmallChange) {
  // "Hold it more firmly" from 30 N, a large change, 30 N push + 0.5 N m twist
  EXPECT_TRUE(PlayAndJudge({70, 70.5}).ok);
  const loop::TransitionJudgement opposite = PlayAndJudge({70, 20});
  EXPECT_FALSE(opposite.ok);
  EXPECT_NE(opposite.detail_json.find("\"direction_ok\":false"), std::string::npos);
  const loop::TransitionJudgement small = PlayAndJudge({70, 31});
  EXPECT_FALSE(small.ok);
  EXPECT_NE(small.detail_json.find("\"size_ok\":false"), std::string::npos);
  // and the slip the too-small grip let through
  EXPECT_NE(small.detail_json.find("\"requirement_ok\":false"), std::string::npos);
}

}  // namespace
}  // namespace replanbench::env
