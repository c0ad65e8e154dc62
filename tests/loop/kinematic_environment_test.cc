#include "replanbench/loop/kinematic_environment.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace replanbench::loop {
namespace {

Scenario Load(const std::string& rel) {
  return LoadScenario(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / rel);
}

Selection Of(std::vector<std::string> ids) {
  Selection s;
  s.ids = std::move(ids);
  return s;
}

// the valid candidate with the largest displacement
std::string Best(const Environment& env) {
  std::string best;
  double d = -1;
  for (const CandidateFact& f : env.oracle_facts()->CandidateFacts()) {
    if (f.valid && f.displacement_m > d) {
      d = f.displacement_m;
      best = f.id;
    }
  }
  return best;
}

TEST(KinematicEnvironmentTest, ExecutingAValidCandidateFulfilsTheStep) {
  Scenario s = Load("table1/fixation_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 42, {});
  const std::size_t n = env->Candidates().size();
  EXPECT_GE(n, 10u);
  EXPECT_LE(n, 20u);
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  const std::string id = Best(*env);
  ASSERT_FALSE(id.empty());
  const Selection sel = Of({id});
  ExecuteRequest req{s.task, 0, 0, &sel, &env->Candidates()};
  EXPECT_TRUE(env->Execute(req).executed);
  env->Capture(1, "after");
  EXPECT_TRUE(env->JudgeTransition(0, 1).ok);
  // the reverse transition moves the wrong way
  EXPECT_FALSE(env->JudgeTransition(1, 0).ok);
}

TEST(KinematicEnvironmentTest, FaultsAndForgedInputsFail) {
  Scenario s = Load("table1/fixation_01.json");
  s.perturbations.faults = {Fault{0, 0, "missed_pick"}};
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 42, {});
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  const Selection sel = Of({Best(*env)});
  ExecuteRequest req{s.task, 0, 0, &sel, &env->Candidates()};
  EXPECT_FALSE(env->Execute(req).executed);
  env->Capture(1, "after");
  EXPECT_FALSE(env->JudgeTransition(0, 1).ok);

  auto clean = factory.Make(Load("table1/fixation_01.json"), 42, {});
  clean->Capture(0, "initial");
  clean->BeginStep(0, s.steps[0]);
  Forger& forger = *clean->forger();
  EXPECT_FALSE(clean->JudgeSelection(forger.ForgeSelection("opposite_selection")).ok);
  EXPECT_FALSE(clean->JudgeSelection(forger.ForgeSelection("too_small_selection")).ok);
  forger.ForgeExecution("opposite_execution");
  clean->Capture(1, "after");
  EXPECT_FALSE(clean->JudgeTransition(0, 1).ok);
}

TEST(KinematicEnvironmentTest, ToolsRelationAndImagesAreDeterministic) {
  const Scenario s = Load("table1/tools_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 7, {});
  const Frame f0 = env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  const OracleFacts& oracle = *env->oracle_facts();
  const std::string first = oracle.ExpectedTool();
  EXPECT_EQ(first, s.steps[0].tool->tool);
  const Selection sel = Of({first});
  ExecuteRequest req{s.task, 0, 0, &sel, &env->Candidates()};
  env->Execute(req);
  env->Capture(1, "after");
  EXPECT_TRUE(env->JudgeTransition(0, 1).ok);
  EXPECT_EQ(env->prompt_facts()->CurrentTool(), first);
  env->BeginStep(1, s.steps[1]);
  EXPECT_FALSE(oracle.ExpectedTool().empty());
  EXPECT_NE(oracle.ExpectedTool(), first);
  EXPECT_FALSE(env->JudgeSelection(Of({first})).ok);  // the same tool is not bigger/smaller
  // equal states render equal images
  auto again = factory.Make(s, 7, {});
  EXPECT_EQ(PixelHash(*again->Capture(0, "initial").image), PixelHash(*f0.image));
}

TEST(KinematicEnvironmentTest, OccluderOverTheGripperLowersItsVisibleFraction) {
  Scenario s = Load("table1/fixation_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 3, {});
  env->Capture(0, "initial");
  EXPECT_DOUBLE_EQ(env->oracle_facts()->VisibleFraction(0), 1.0);
  const GraspInfo g = *env->prompt_facts()->CurrentGrasp();
  // a box in W at the grasp (x_I = y_W, y_I = z_W)
  s.perturbations.occluders = {Occluder{"box", {0.5, g.p_I[0], g.p_I[1]}, {0.05, 0.01, 0.05}}};
  auto hidden = factory.Make(s, 3, {});
  hidden->Capture(0, "initial");
  EXPECT_LT(hidden->oracle_facts()->VisibleFraction(0), 0.6);
}

}  // namespace
}  // namespace replanbench::loop
