// The run record and the run directory: a deterministic run id and configuration hash, the
// provenance's documented choices, a resume that skips complete episodes, and a resume under
// another configuration that names the keys that differ.
#include <gtest/gtest.h>

#include <filesystem>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/env/kinematic_environment.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::loop {
namespace {

namespace fs = std::filesystem;

std::unique_ptr<VlmModelFactory> Models(const std::string& name) {
  return std::make_unique<VlmModelFactory>(name, vlm::MakeClient(vlm::ParseVlmSpec(name)),
                                           vlm::PromptSet::Load());
}

RunConfig Config() {
  RunConfig c;
  c.scenario_set = "table1";
  c.seed = 3;
  c.loop.corrections = Corrections::kInternal;
  return c;
}

TEST(RunRecordTest, TheRecordIsAFunctionOfTheConfiguration) {
  const env::KinematicEnvironmentFactory env;
  const auto models = Models("synthetic:o4-mini");
  const store::RunRecord a = MakeRunRecord(Config(), *models, env);
  const store::RunRecord b = MakeRunRecord(Config(), *models, env);
  EXPECT_EQ(a.run_id, "table1-synthetic_o4-mini-internal-s3");
  EXPECT_EQ(a.grid_hash, b.grid_hash);
  EXPECT_EQ(a.grid_hash, Sha256Hex(a.config_json));
  const auto config = nlohmann::json::parse(a.config_json);
  EXPECT_EQ(config.at("vlm"), "synthetic:o4-mini");
  EXPECT_EQ(config.at("environment"), "kinematic");
  EXPECT_EQ(config.at("seed"), 3);
  const auto prov = nlohmann::json::parse(a.provenance_json);
  EXPECT_EQ(prov.at("environment"), "kinematic");
  EXPECT_EQ(prov.at("synthetic_models"), true);
  EXPECT_TRUE(prov.at("choices").contains("after_failure"));
  RunConfig other = Config();
  other.seed = 4;
  EXPECT_NE(MakeRunRecord(other, *models, env).grid_hash, a.grid_hash);
}

TEST(RunRecordTest, ConfigurationDifferenceNamesTheKeys) {
  EXPECT_EQ(ConfigurationDifference(R"({"vlm": "a", "seed": 1})", R"({"vlm": "b", "seed": 1})"),
            R"(vlm (recorded "a", now "b"))");
  const std::string nested = ConfigurationDifference(R"({"vlm_config": {"model": "m1", "t": 0}})",
                                                     R"({"vlm_config": {"model": "m2"}})");
  EXPECT_NE(nested.find(R"(vlm_config/model (recorded "m1", now "m2"))"), std::string::npos)
      << nested;
  EXPECT_NE(nested.find("vlm_config/t (recorded 0, now absent)"), std::string::npos) << nested;
  // long values are cut
  const std::string long_value(500, 'x');
  const std::string cut =
      ConfigurationDifference(R"({"d": ")" + long_value + R"("})", R"({"d": "y"})");
  EXPECT_LT(cut.size(), 120u);
}

TEST(RunRecordTest, AResumeSkipsCompleteEpisodesAndRefusesAnotherConfiguration) {
  const fs::path out = fs::path(RB_BINARY_DIR) / "tests" / "loop" / "run_record";
  fs::remove_all(out);
  std::vector<Scenario> scenarios =
      LoadScenarios(fs::path(RB_SOURCE_DIR) / "scenarios/table1/fixation_01.json");
  scenarios[0].steps.resize(2);
  const env::KinematicEnvironmentFactory env;
  auto oracle = Models("oracle");
  const RunSummary first = RunScenarios(scenarios, Config(), env, *oracle, out, false);
  ASSERT_EQ(first.episodes.size(), 1u);
  EXPECT_FALSE(first.episodes[0].skipped);
  const RunSummary again = RunScenarios(scenarios, Config(), env, *oracle, out, true);
  EXPECT_EQ(again.skipped, 1);
  auto other = Models("synthetic:o4-mini");
  try {
    RunScenarios(scenarios, Config(), env, *other, out, true);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(R"(vlm (recorded "oracle", now "synthetic:o4-mini"))"), std::string::npos)
        << what;
    EXPECT_LT(what.size(), 800u) << what;
  }
  fs::remove_all(out);
}

}  // namespace
}  // namespace replanbench::loop
