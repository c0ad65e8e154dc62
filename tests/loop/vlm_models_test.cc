// The model adapters with the built-in oracle (vlm/perfect_model.h) in the kinematic stand-in:
// the harness's ceiling is 100 % on the paper's tables.
#include "replanbench/loop/vlm_models.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "replanbench/env/kinematic_environment.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::loop {
namespace {

namespace fs = std::filesystem;

VlmModelFactory Oracle() {
  return VlmModelFactory("oracle", vlm::MakeClient(vlm::ParseVlmSpec("oracle")),
                         vlm::PromptSet::Load());
}

TEST(VlmModelsTest, TheOracleIsLabelledAndDescribed) {
  VlmModelFactory models = Oracle();
  EXPECT_EQ(models.Name(), "oracle");
  EXPECT_TRUE(models.Synthetic());  // no measurement of a model
  const nlohmann::json d = models.Describe();
  EXPECT_EQ(d.at("provider"), "oracle");
  EXPECT_EQ(d.at("label"), "oracle");
  EXPECT_NE(d.at("checkers").get<std::string>().find("ground-truth verifiers"), std::string::npos);
}

// every step of table3 and table1 judged successful, under every correction configuration, for
// the committed grids' seed (the seed the library is certified for: certify_test.cc)
TEST(VlmModelsTest, TheOracleScoresEveryStepInTheStandIn) {
  const env::KinematicEnvironmentFactory env;
  for (const char* set : {"table3", "table1"}) {
    const std::vector<Scenario> scenarios =
        LoadScenarios(fs::path(RB_SOURCE_DIR) / "scenarios" / set);
    for (Corrections corrections :
         {Corrections::kNone, Corrections::kInternal, Corrections::kExternal, Corrections::kFull}) {
      for (std::uint64_t seed : {0}) {
        VlmModelFactory models = Oracle();
        RunConfig config;
        config.seed = seed;
        config.scenario_set = set;
        config.loop.corrections = corrections;
        EpisodeRunner runner(config, env, models, nullptr);
        int steps = 0, success = 0;
        for (const Scenario& s : scenarios) {
          const EpisodeResult r = runner.Run(s);
          steps += r.steps;
          success += r.steps_success;
          EXPECT_EQ(r.steps_success, r.steps) << set << " " << s.id << " seed " << seed
                                              << " corrections " << CorrectionsName(corrections);
          EXPECT_EQ(r.attempts, r.steps) << s.id << ": the oracle needs one attempt per step";
        }
        EXPECT_EQ(steps, std::string(set) == "table3" ? 100 : 40);
        EXPECT_EQ(success, steps);
      }
    }
  }
}

// the ground-truth verifiers detect every forged input
TEST(VlmModelsTest, TheOracleDetectsEveryAdversarialCase) {
  const env::KinematicEnvironmentFactory env;
  VlmModelFactory models = Oracle();
  RunConfig config;
  config.scenario_set = "adversarial";
  EpisodeRunner runner(config, env, models, nullptr);
  for (const Scenario& s : LoadScenarios(fs::path(RB_SOURCE_DIR) / "scenarios" / "adversarial")) {
    const EpisodeResult r = runner.Run(s);
    EXPECT_EQ(r.steps_success, r.steps) << s.id;
  }
}

}  // namespace
}  // namespace replanbench::loop
