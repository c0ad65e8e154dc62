// The recorder turns the loop's records into the database's rows: an executed attempt's
// columns (execution, judge, truth), the step's final selection, outcome and
// valid candidates, the progress line and the episode's counts; unplayed steps are InfraErrors.
#include "../../src/loop/recorder.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "replanbench/env/kinematic_environment.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::loop {
namespace {

namespace fs = std::filesystem;

class RecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // one folder per test: ctest runs them in parallel processes
    dir_ = fs::path(RB_BINARY_DIR) / "tests" / "loop" /
           (std::string("recorder_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    scenario_ = LoadScenario(fs::path(RB_SOURCE_DIR) / "scenarios/table1/fixation_01.json");
    models_ = std::make_unique<VlmModelFactory>(
        "oracle", vlm::MakeClient(vlm::ParseVlmSpec("oracle")), vlm::PromptSet::Load());
    config_.scenario_set = "table1";
    db_.emplace(store::Store::Create(dir_, MakeRunRecord(config_, *models_, factory_)));
    const EpisodeRunner rows(config_, factory_, *models_, nullptr);
    row_ = rows.EpisodeRow(scenario_);
    ASSERT_TRUE(db_->BeginEpisode(row_));
    env_ = factory_.Make(scenario_, row_.seed, {});
  }
  void TearDown() override {
    db_.reset();
    fs::remove_all(dir_);
  }

  // one attempt that executes `ids` with an injected drop, judged from frame 0 to frame 1
  AttemptRecord Executed(const std::vector<std::string>& ids) {
    AttemptRecord a;
    a.before = env_->Capture(0, "initial");
    env_->BeginStep(0, scenario_.steps[0]);
    Selection s;
    s.ids = ids;
    a.selection = s;
    a.format = FormatCheck{true, ""};
    a.selection_judge = env_->JudgeSelection(s);
    const ExecuteRequest request{scenario_.task, 0, 0, &*a.selection, &env_->Candidates()};
    a.execution = env_->Execute(request);
    a.execution->detail = "regrasp completed (fault grasp_slip)";
    a.execution->failure_kind = FailureKind::kDrop;
    a.after = env_->Capture(1, "after");
    const TransitionJudgement t = env_->JudgeTransition(0, 1);
    a.state_judge = JudgeResult{t.ok, t.measure, t.detail_json};
    return a;
  }

  fs::path dir_;
  Scenario scenario_;
  RunConfig config_;
  env::KinematicEnvironmentFactory factory_;
  std::unique_ptr<VlmModelFactory> models_;
  std::optional<store::Store> db_;
  store::EpisodeRecord row_;
  std::unique_ptr<Environment> env_;
};

TEST_F(RecorderTest, AnExecutedAttemptAndItsStepBecomeRows) {
  EpisodeResult result;
  CallLog calls;
  std::vector<AttemptLine> lines;
  const std::function<void(const AttemptLine&)> printer = [&](const AttemptLine& l) {
    lines.push_back(l);
  };
  Recorder recorder(scenario_, config_.loop, env_.get(), calls, &*db_, row_.Key(), printer,
                    &result);
  std::vector<std::string> valid;
  env_->BeginStep(0, scenario_.steps[0]);
  for (const CandidateFact& f : env_->oracle_facts()->CandidateFacts()) {
    if (f.valid && valid.size() < 3) valid.push_back(f.id);
  }
  ASSERT_EQ(valid.size(), 3u);
  const AttemptRecord a = Executed(valid);
  recorder.OnAttempt(a);
  StepRecord step;
  step.step = 0;
  step.instruction = scenario_.steps[0].instruction;
  step.outcome = StepOutcome::kSuccess;
  step.attempts = {a};
  step.final_judge = a.state_judge;
  recorder.OnStep(step, ReasoningContext());

  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].step, 1);
  EXPECT_EQ(lines[0].attempt, 1);
  EXPECT_EQ(lines[0].judge, a.state_judge->ok ? "ok" : "fail");
  EXPECT_EQ(result.steps, 1);
  EXPECT_EQ(result.attempts, 1);
  EXPECT_EQ(result.steps_success, a.state_judge->ok ? 1 : 0);
  EXPECT_EQ(result.step_outcomes.at("Success"), 1);

  const std::vector<store::StepRecord> steps = db_->ReadSteps(row_.Key());
  ASSERT_EQ(steps.size(), 1u);
  const store::StepRecord& r = steps.front();
  EXPECT_EQ(r.outcome, store::Outcome::kSuccess);
  EXPECT_EQ(r.final_selection, valid);
  EXPECT_EQ(r.judge_selection_valid, true);
  EXPECT_EQ(r.judge_task_success, a.state_judge->ok);
  ASSERT_EQ(r.attempts.size(), 1u);
  const store::AttemptRecord& ra = r.attempts[0];
  EXPECT_TRUE(ra.executed);
  EXPECT_EQ(ra.execution_ok, a.execution->executed);
  EXPECT_EQ(ra.truth_selection_consistent, true);
  EXPECT_EQ(ra.truth_execution_succeeded, env_->JudgeTransition(0, 1).ok);
  // the skill's account beside the judge's numbers
  const auto detail = nlohmann::json::parse(ra.judge_detail_json);
  EXPECT_EQ(detail.at("execution"), "regrasp completed (fault grasp_slip)");
  EXPECT_EQ(detail.at("executed_id"), a.execution->executed_id);
}

TEST_F(RecorderTest, UnplayedStepsAreInfrastructureErrorsWithTheFunnel) {
  EpisodeResult result;
  CallLog calls;
  const std::function<void(const AttemptLine&)> printer;
  Recorder recorder(scenario_, config_.loop, nullptr, calls, &*db_, row_.Key(), printer, &result);
  recorder.RecordUnplayedSteps(Funnel{100, 40, 0, 0}, "no candidate is reachable");
  EXPECT_EQ(result.steps, scenario_.JudgedSteps());
  EXPECT_EQ(result.steps_success, 0);
  const std::vector<store::StepRecord> steps = db_->ReadSteps(row_.Key());
  ASSERT_EQ(static_cast<int>(steps.size()), scenario_.JudgedSteps());
  for (const store::StepRecord& r : steps) {
    EXPECT_EQ(r.outcome, store::Outcome::kInfraError);
    EXPECT_EQ(r.error, "no candidate is reachable");
    EXPECT_EQ(r.funnel.sampled, 100);
    EXPECT_EQ(r.funnel.reachable, 0);
    EXPECT_TRUE(r.attempts.empty());
  }
}

TEST(RecorderOutcomeTest, TheFirstFailedStepIsTheEpisodesOutcome) {
  using O = store::Outcome;
  EXPECT_EQ(EpisodeOutcome({O::kSuccess, O::kSuccess}), O::kSuccess);
  EXPECT_EQ(EpisodeOutcome({O::kSuccess, O::kExecutionFailure, O::kNotReached}),
            O::kExecutionFailure);
  EXPECT_EQ(EpisodeOutcome({O::kNotReached, O::kSelectionFailure, O::kInfraError}),
            O::kSelectionFailure);
  EXPECT_EQ(EpisodeOutcome({}), O::kSuccess);
}

}  // namespace
}  // namespace replanbench::loop
