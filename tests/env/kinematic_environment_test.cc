#include "replanbench/env/kinematic_environment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "replanbench/common/error.h"
#include "replanbench/sim/world.h"

namespace replanbench::env {
namespace {

loop::Scenario Load(const std::string& rel) {
  return loop::LoadScenario(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / rel);
}

loop::Selection Of(std::vector<std::string> ids) {
  loop::Selection s;
  s.ids = std::move(ids);
  return s;
}

// the valid candidate with the largest displacement
std::string Best(const loop::Environment& env) {
  std::string best;
  double d = -1;
  for (const loop::CandidateFact& f : env.oracle_facts()->CandidateFacts()) {
    if (f.valid && f.displacement_m > d) {
      d = f.displacement_m;
      best = f.id;
    }
  }
  return best;
}

TEST(KinematicEnvironmentTest, ExecutingAValidCandidateFulfilsTheStep) {
  loop::Scenario s = Load("table1/fixation_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 42, {});
  const std::size_t n = env->Candidates().size();
  EXPECT_GE(n, 10u);
  EXPECT_LE(n, 20u);
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  const std::string id = Best(*env);
  ASSERT_FALSE(id.empty());
  const loop::Selection sel = Of({id});
  loop::ExecuteRequest req{s.task, 0, 0, &sel, &env->Candidates()};
  EXPECT_TRUE(env->Execute(req).executed);
  env->Capture(1, "after");
  EXPECT_TRUE(env->JudgeTransition(0, 1).ok);
  // the reverse transition moves the wrong way
  EXPECT_FALSE(env->JudgeTransition(1, 0).ok);
}

TEST(KinematicEnvironmentTest, FaultsAndForgedInputsFail) {
  loop::Scenario s = Load("table1/fixation_01.json");
  s.perturbations.faults = {loop::Fault{0, 0, FaultKind::kMissedPick}};
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 42, {});
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  const loop::Selection sel = Of({Best(*env)});
  loop::ExecuteRequest req{s.task, 0, 0, &sel, &env->Candidates()};
  EXPECT_FALSE(env->Execute(req).executed);
  env->Capture(1, "after");
  EXPECT_FALSE(env->JudgeTransition(0, 1).ok);

  auto clean = factory.Make(Load("table1/fixation_01.json"), 42, {});
  clean->Capture(0, "initial");
  clean->BeginStep(0, s.steps[0]);
  loop::Forger& forger = *clean->forger();
  EXPECT_FALSE(
      clean->JudgeSelection(forger.ForgeSelection(loop::ForgedInput::kOppositeSelection)).ok);
  EXPECT_FALSE(
      clean->JudgeSelection(forger.ForgeSelection(loop::ForgedInput::kTooSmallSelection)).ok);
  forger.ForgeExecution(loop::ForgedInput::kOppositeExecution);
  clean->Capture(1, "after");
  EXPECT_FALSE(clean->JudgeTransition(0, 1).ok);
}

TEST(KinematicEnvironmentTest, AnUnknownStartKeyframeIsRefusedNamingTheFileAndValue) {
  loop::Scenario s = Load("table1/fixation_01.json");
  s.start_keyframe = "nowhere";
  try {
    KinematicEnvironmentFactory().Make(s, 1, {});
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(s.file), std::string::npos) << what;
    EXPECT_NE(what.find("$.start_keyframe"), std::string::npos) << what;
    EXPECT_NE(what.find("'nowhere'"), std::string::npos) << what;
  }
}

// the stand-in's keyframes are the cell's
TEST(KinematicEnvironmentTest, TheKeyframesAreTheCells) {
  const auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  std::vector<std::string> cell;
  for (int k = 0; k < m->nkey; ++k) cell.emplace_back(mj_id2name(m, mjOBJ_KEY, k));
  std::vector<std::string> stand_in(KinematicEnvironmentFactory::kKeyframes.begin(),
                                    KinematicEnvironmentFactory::kKeyframes.end());
  std::sort(cell.begin(), cell.end());
  std::sort(stand_in.begin(), stand_in.end());
  EXPECT_EQ(stand_in, cell);
}

TEST(KinematicEnvironmentTest, ToolsRelationAndImagesAreDeterministic) {
  const loop::Scenario s = Load("table1/tools_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 7, {});
  const loop::Frame f0 = env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  const loop::OracleFacts& oracle = *env->oracle_facts();
  const std::string first = oracle.ExpectedTool();
  EXPECT_EQ(first, s.steps[0].tool->tool);
  const loop::Selection sel = Of({first});
  loop::ExecuteRequest req{s.task, 0, 0, &sel, &env->Candidates()};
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
  loop::Scenario s = Load("table1/fixation_01.json");
  KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 3, {});
  env->Capture(0, "initial");
  EXPECT_DOUBLE_EQ(env->oracle_facts()->VisibleFraction(0), 1.0);
  const loop::GraspInfo g = *env->prompt_facts()->CurrentGrasp();
  // a box in W at the grasp (x_I = y_W, y_I = z_W)
  s.perturbations.occluders = {
      loop::Occluder{"box", {0.5, g.p_I[0], g.p_I[1]}, {0.05, 0.01, 0.05}}};
  auto hidden = factory.Make(s, 3, {});
  hidden->Capture(0, "initial");
  EXPECT_LT(hidden->oracle_facts()->VisibleFraction(0), 0.6);
}

}  // namespace
}  // namespace replanbench::env
