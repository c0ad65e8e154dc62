// The runner on the simulated cell: one fixation step with the built-in oracle (slow: the grasp
// funnel plans ~100 candidates and the regrasp runs in MuJoCo).
#include "replanbench/env/mujoco_environment.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "replanbench/common/error.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::env {
namespace {

namespace fs = std::filesystem;

TEST(MujocoEnvironmentTest, PlaysAFixationStepWithTheCellsJudges) {
  const loop::Scenario s =
      loop::LoadScenario(fs::path(RB_SOURCE_DIR) / "scenarios/table1/fixation_01.json");
  MujocoEnvironmentFactory factory(sim::World::LoadCell());
  auto env = factory.Make(s, 1, {});
  ASSERT_FALSE(env->Candidates().empty());
  EXPECT_EQ(env->prompt_facts()->Grasps().size(), env->Candidates().size());
  ASSERT_TRUE(env->CandidateFunnel().plannable.has_value());
  EXPECT_EQ(*env->CandidateFunnel().plannable, static_cast<int>(env->Candidates().size()));
  const loop::Frame f0 = env->Capture(0, "initial");
  EXPECT_GT(GreyStdDev(*f0.image), 5.0);
  EXPECT_GT(env->oracle_facts()->VisibleFraction(0), 0.0);
  env->BeginStep(0, s.steps[0]);
  // nothing executed: the transition fails; a forged wrong-way selection is invalid
  env->Capture(1, "unchanged");
  EXPECT_FALSE(env->JudgeTransition(0, 1).ok);
  EXPECT_FALSE(
      env->JudgeSelection(env->forger()->ForgeSelection(loop::ForgedInput::kOppositeSelection)).ok);

  // the whole runner on it, with the perfect model: the harness's ceiling is a success, judged
  // by the cell's own judges (a loss here is a harness defect)
  const fs::path out = fs::path(RB_BINARY_DIR) / "tests/loop/scratch/mujoco_run";
  fs::remove_all(out);
  loop::VlmModelFactory models("oracle", vlm::MakeClient(vlm::ParseVlmSpec("oracle")),
                               vlm::PromptSet::Load());
  loop::RunConfig config;
  config.scenario_set = "table1";
  config.loop.annotate_images = true;
  const loop::RunSummary summary = RunScenarios({s}, config, factory, models, out, false);
  ASSERT_EQ(summary.episodes.size(), 1u);
  const loop::EpisodeResult& r = summary.episodes[0];
  EXPECT_EQ(r.outcome, store::Outcome::kSuccess) << r.error;
  EXPECT_EQ(r.steps, 1);
  EXPECT_EQ(r.steps_success, 1);
  store::Store db = store::Store::OpenReadOnly(out);
  EXPECT_EQ(*db.db().QueryInt("SELECT COUNT(*) FROM steps"), 1);
  EXPECT_EQ(*db.db().QueryInt("SELECT COUNT(*) FROM steps WHERE outcome = 'Success' AND "
                              "judge_task_success = 1"),
            1);
  // one executed attempt, judged on the measured travel of the grasp
  EXPECT_EQ(*db.db().QueryInt("SELECT COUNT(*) FROM attempts WHERE executed = 1 AND "
                              "judge_detail_json LIKE '%travel_range_m%'"),
            1);
}

// Without evidence (no external check in the run) a capture is one render pass: no labels, and
// the visible fraction, asked for anyway, is measured on demand from the frame's saved state,
// equal to the one measured at capture. The images are the same.
TEST(MujocoEnvironmentTest, EvidenceOnlyWhereTheExternalCheckReadsIt) {
  const loop::Scenario s =
      loop::LoadScenario(fs::path(RB_SOURCE_DIR) / "scenarios/table1/fixation_01.json");
  MujocoEnvironmentFactory factory(sim::World::LoadCell());
  loop::ImageOptions with, without;
  without.evidence = false;
  auto a = factory.Make(s, 1, with);
  auto b = factory.Make(s, 1, without);
  const loop::Frame fa = a->Capture(0, "initial");
  const loop::Frame fb = b->Capture(0, "initial");
  ASSERT_NE(fa.labels, nullptr);
  EXPECT_EQ(fb.labels, nullptr);
  EXPECT_EQ(fa.image->pixels, fb.image->pixels);
  EXPECT_GT(a->oracle_facts()->VisibleFraction(0), 0.0);
  EXPECT_DOUBLE_EQ(a->oracle_facts()->VisibleFraction(0), b->oracle_facts()->VisibleFraction(0));
}

// The factory names its physics mode in its settings; hybrid is the default.
TEST(MujocoEnvironmentTest, PhysicsModeIsNamed) {
  MujocoEnvironmentOptions o;
  EXPECT_EQ(MujocoEnvironmentFactory(sim::World::LoadCell(), o).Settings().at("physics"), "hybrid");
  o.physics = skills::PhysicsMode::kFull;
  EXPECT_EQ(MujocoEnvironmentFactory(sim::World::LoadCell(), o).Settings().at("physics"), "full");
}

}  // namespace
}  // namespace replanbench::env
