// CountValidCandidates, the count steps.valid_candidates records: the valid facts of a
// fixation step, the tools the selection judge accepts alone, nothing without the facts.
#include "replanbench/loop/environment.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "replanbench/env/kinematic_environment.h"

namespace replanbench::loop {
namespace {

Scenario Load(const std::string& rel) {
  return LoadScenario(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / rel);
}

TEST(EnvironmentTest, CountsTheValidCandidatesOfAFixationStep) {
  const Scenario s = Load("table1/fixation_01.json");
  const auto env = env::KinematicEnvironmentFactory().Make(s, 42, {});
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  int valid = 0, invalid = 0;
  for (const CandidateFact& f : env->oracle_facts()->CandidateFacts())
    (f.valid ? valid : invalid)++;
  ASSERT_GT(valid, 0);
  ASSERT_GT(invalid, 0);  // the count is not simply the size of O
  EXPECT_EQ(CountValidCandidates(*env, TaskKind::kFixation), valid);
}

TEST(EnvironmentTest, CountsTheToolsTheJudgeAcceptsAlone) {
  const Scenario s = Load("table1/tools_01.json");
  const auto env = env::KinematicEnvironmentFactory().Make(s, 1, {});
  env->Capture(0, "initial");
  env->BeginStep(0, s.steps[0]);
  int accepted = 0;
  for (const ToolInfo& t : env->prompt_facts()->Tools()) {
    Selection one;
    one.ids = {t.name};
    accepted += env->JudgeSelection(one).ok;
  }
  EXPECT_GE(accepted, 1);
  EXPECT_LT(accepted, static_cast<int>(env->prompt_facts()->Tools().size()));
  EXPECT_EQ(CountValidCandidates(*env, TaskKind::kTools), accepted);
}

// an environment that offers neither prompt nor oracle facts
class Bare : public Environment {
 public:
  ExecutionResult Execute(const ExecuteRequest&) override { return {}; }
  Frame Capture(int index, const std::string& label) override { return {index, label, nullptr}; }
  const std::vector<Candidate>& Candidates() const override { return candidates_; }
  void BeginStep(int, const ScenarioStep&) override {}
  JudgeResult JudgeSelection(const Selection&) const override { return {}; }
  TransitionJudgement JudgeTransition(int, int) const override { return {}; }
  int StepStartFrame() const override { return 0; }
  int LastFrame() const override { return 0; }

 private:
  std::vector<Candidate> candidates_;
};

TEST(EnvironmentTest, NothingWithoutTheFacts) {
  const Bare bare;
  EXPECT_EQ(CountValidCandidates(bare, TaskKind::kFixation), std::nullopt);
  EXPECT_EQ(CountValidCandidates(bare, TaskKind::kTools), std::nullopt);
}

}  // namespace
}  // namespace replanbench::loop
