// The grip task through Algorithm 1 end to end on the kinematic stand-in: the oracle solves every
// step, the synthetic models play it with the gripper's measurements option on, the format check
// names the range a setting breaks, the scenario schema is strict, and what the store records of
// a grip step.
#include <gtest/gtest.h>

#include <filesystem>

#include "replanbench/env/kinematic_environment.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::loop {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::path(RB_BINARY_DIR) / "tests" / "loop" / "scratch" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<Scenario> GripSet() {
  return LoadScenarios(fs::path(RB_SOURCE_DIR) / "tests" / "data" / "grip");
}

RunSummary Play(const std::string& vlm, const LoopOptions& options, const fs::path& out) {
  RunConfig c;
  c.scenario_set = "grip";
  c.seed = 3;
  c.loop = options;
  env::KinematicEnvironmentFactory env;
  VlmModelFactory models(vlm, vlm::MakeClient(vlm::ParseVlmSpec(vlm)), vlm::PromptSet::Load());
  return RunScenarios(GripSet(), c, env, models, out, false);
}

std::int64_t Count(store::Store& s, const std::string& sql) {
  Result<std::int64_t> n = s.db().QueryInt(sql);
  EXPECT_TRUE(n.has_value()) << sql;
  return n ? *n : -1;
}

TEST(GripRunnerTest, TheOracleSolvesEveryStepUnderEveryCorrection) {
  for (Corrections c :
       {Corrections::kNone, Corrections::kInternal, Corrections::kExternal, Corrections::kFull}) {
    LoopOptions o;
    o.corrections = c;
    const fs::path out = Scratch(std::string("grip_oracle_") + CorrectionsName(c)) / "run";
    const RunSummary summary = Play("oracle", o, out);
    ASSERT_EQ(summary.episodes.size(), 2u);
    for (const EpisodeResult& e : summary.episodes) {
      EXPECT_EQ(e.outcome, store::Outcome::kSuccess) << e.scenario_id << " " << e.error;
      EXPECT_EQ(e.steps_success, e.steps) << e.scenario_id;
    }
    store::Store s = store::Store::OpenReadOnly(out);
    EXPECT_EQ(Count(s, "SELECT COUNT(*) FROM steps WHERE category != 'grip_adjustment'"), 0);
    // the judge's figures per step: the setting, the slip and the pad force
    EXPECT_EQ(Count(s,
                    "SELECT COUNT(*) FROM attempts WHERE judge_detail_json NOT LIKE "
                    "'%\"slip_mm\":%' OR judge_detail_json NOT LIKE '%\"peak_force_n\":%'"),
              0);
  }
}

TEST(GripRunnerTest, SyntheticModelsPlayItWithTheGripperMeasurementsOptionOn) {
  LoopOptions o;
  o.corrections = Corrections::kFull;
  o.external_grip_measurements = true;
  const fs::path out = Scratch("grip_synthetic") / "run";
  const RunSummary summary = Play("synthetic:o4-mini", o, out);
  ASSERT_EQ(summary.episodes.size(), 2u);
  for (const EpisodeResult& e : summary.episodes) {
    EXPECT_NE(e.outcome, store::Outcome::kInfraError) << e.error;
    EXPECT_GT(e.model_calls, 0);
  }
  store::Store s = store::Store::OpenReadOnly(out);
  EXPECT_GT(Count(s, "SELECT COUNT(*) FROM model_calls WHERE role = 'external'"), 0);
  EXPECT_EQ(Count(s,
                  "SELECT COUNT(*) FROM attempts WHERE selection_json IS NOT NULL AND "
                  "selection_json NOT LIKE '%width=%mm,force=%N%' AND selection_json != '[]'"),
            0);
}

TEST(GripRunnerTest, FormatCheckNamesTheRangeItBreaks) {
  const GripLimits l{45, 140, 10, 100, 40};
  Selection s;
  s.ids = {GripId({30, 50})};
  FormatCheck f = ValidateGripFormat(s, l);
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.reason.find("does not fit"), std::string::npos) << f.reason;
  s.ids = {GripId({60, 120})};
  f = ValidateGripFormat(s, l);
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.reason.find("outside the gripper's range"), std::string::npos) << f.reason;
  s.ids = {"3"};
  EXPECT_FALSE(ValidateGripFormat(s, l).ok);
  s.ids = {GripId({60, 50})};
  EXPECT_TRUE(ValidateGripFormat(s, l).ok);
  s.parsed = false;
  s.parse_error = "schema_error: missing key \"force_n\"";
  f = ValidateGripFormat(s, l);
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.reason.find("force_n"), std::string::npos) << f.reason;
}

TEST(GripRunnerTest, ScenarioSchemaIsStrict) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "schema": "replanbench.scenario/1", "id": "g", "task": "grip", "start_keyframe": "fixation",
    "arm": "left", "seed": 1, "grip_start": {"width_mm": 70, "force_n": 30},
    "steps": [{"instruction": "Hold it firmly", "expect": {"width": "any", "force": "increase",
      "size": "large", "requirement": {"kind": "firm", "max_slip_mm": 2, "push_n": 30,
      "twist_nm": 0.5, "duration_s": 1}}}]})");
  const Scenario s = ParseScenario(j, "g.json");
  ASSERT_TRUE(s.steps[0].grip.has_value());
  EXPECT_EQ(s.steps[0].grip->force, GripDirection::kIncrease);
  EXPECT_EQ(s.grip_start, (GripSetting{70, 30}));
  auto bad = [&](auto edit) {
    nlohmann::json k = j;
    edit(k);
    EXPECT_THROW(ParseScenario(k, "g.json"), InputError) << k.dump();
  };
  bad([](nlohmann::json& k) { k.erase("grip_start"); });
  bad([](nlohmann::json& k) { k["steps"][0]["expect"]["force"] = "any"; });
  bad([](nlohmann::json& k) { k["steps"][0]["expect"]["size"] = "medium"; });
  bad([](nlohmann::json& k) { k["steps"][0]["expect"]["requirement"].erase("max_slip_mm"); });
  bad([](nlohmann::json& k) { k["steps"][0]["expect"]["requirement"]["force_cap_n"] = 3; });
}

}  // namespace
}  // namespace replanbench::loop
