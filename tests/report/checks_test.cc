// Harness checks on hand-made episodes: physics warnings and the infeasible-step rule.
#include "replanbench/report/checks.h"

#include <gtest/gtest.h>

namespace replanbench::report {
namespace {

using store::CorrectionMode;
using store::Outcome;

AttemptRow Executed(std::vector<std::string> warnings, const std::string& detail = "{}") {
  AttemptRow a;
  a.format_valid = a.executed = true;
  a.execution_ok = true;
  a.judge_detail_json = detail;
  a.physics_warnings = std::move(warnings);
  return a;
}

StepRow Step(int index, std::optional<int> valid, std::vector<AttemptRow> attempts = {},
             const std::string& expectation = "{}") {
  store::StepRecord r;
  r.step_index = index;
  r.outcome = Outcome::kSuccess;
  r.judge_task_success = true;
  r.valid_candidates = valid;
  r.expectation_json = expectation;
  r.attempts = std::move(attempts);
  return StepRow(std::move(r));
}

RunData OneCell(std::vector<EpisodeRow> episodes) {
  RunData run;
  ConfigRow c;
  c.key = "k";
  c.vlm_config = "synthetic:o4-mini";
  c.scenario_set = "table3";
  c.variant = "paper";
  c.corrections = CorrectionMode::kFull;
  c.synthetic = true;
  run.configs[c.key] = c;
  for (EpisodeRow& e : episodes) {
    e.config_key = c.key;
    run.episodes.push_back(std::move(e));
  }
  return run;
}

TEST(ChecksTest, WarningKinds) {
  EXPECT_EQ(WarningKind("mjWARN_BADQACC x3 (info 7)"), "mjWARN_BADQACC");
  EXPECT_EQ(WarningKind("mjWARN_CONTACTFULL (info 100)"), "mjWARN_CONTACTFULL");
  EXPECT_EQ(WarningKind("Nan, Inf or huge value in QACC at DOF 3."),
            "Nan, Inf or huge value in QACC at DOF 3.");
  EXPECT_EQ(WarningKind(std::string(80, 'w')).size(), 60u);
}

TEST(ChecksTest, FixationStepsWithFewerThanThreeValidCandidatesAreInfeasible) {
  EpisodeRow e;
  e.task = "fixation";
  e.steps = {Step(1, 5), Step(2, 2), Step(3, std::nullopt), Step(4, 3)};
  e.steps[3].funnel.plannable = 2;  // O itself too small
  EXPECT_EQ(StepInfeasibility(e, e.steps[0]), Infeasibility::kFeasible);
  EXPECT_EQ(StepInfeasibility(e, e.steps[1]), Infeasibility::kTooFewValid);
  EXPECT_EQ(StepInfeasibility(e, e.steps[2]), Infeasibility::kFeasible);  // not recorded
  EXPECT_EQ(StepInfeasibility(e, e.steps[3]), Infeasibility::kTooFewCandidates);
  // an unplayed step is judged by the funnel alone
  StepRow unplayed;
  unplayed.step_index = 5;
  unplayed.valid_candidates = 0;
  EXPECT_EQ(StepInfeasibility(e, unplayed), Infeasibility::kFeasible);
}

TEST(ChecksTest, ToolStepsNeedAnAskedForToolThatIsNotHeld) {
  EpisodeRow e;
  e.task = "tools";
  const std::string named = R"({"tool":"driver_3"})";
  e.steps = {
      // hands over driver_3 (MuJoCo's detail key), so asking for it again is infeasible
      Step(1, 1, {Executed({}, R"({"handed_over":"driver_3","expected":"driver_3"})")}, named),
      Step(2, 1, {}, named),
      // nothing bigger than the held tool
      Step(3, 0, {}, R"({"relation":"bigger"})"),
      Step(4, 2, {}, R"({"relation":"smaller"})"),
  };
  EXPECT_EQ(StepInfeasibility(e, e.steps[0]), Infeasibility::kFeasible);
  EXPECT_EQ(StepInfeasibility(e, e.steps[1]), Infeasibility::kToolHeld);
  EXPECT_EQ(StepInfeasibility(e, e.steps[2]), Infeasibility::kNoSuchTool);
  EXPECT_EQ(StepInfeasibility(e, e.steps[3]), Infeasibility::kFeasible);
  // the kinematic stand-in's detail key
  e.steps[0].attempts[0].judge_detail_json = R"({"held":"driver_4"})";
  EXPECT_EQ(StepInfeasibility(e, e.steps[1]), Infeasibility::kFeasible);
}

TEST(ChecksTest, CountsPerCellAndTheNote) {
  EpisodeRow a;
  a.task = "fixation";
  a.steps = {
      Step(1, 6,
           {Executed({"mjWARN_BADQACC x3 (info 7)", "mjWARN_BADQACC x1 (info 2)"}), Executed({})}),
      Step(2, 1, {Executed({})})};
  EpisodeRow b;
  b.task = "fixation";
  b.steps = {Step(1, std::nullopt, {Executed({"mjWARN_CONTACTFULL x1 (info 100)"})}), StepRow()};
  const RunData run = OneCell({a, b});
  const auto cells = ComputeCellChecks(run);
  ASSERT_EQ(cells.size(), 1u);
  const CellChecks& c = cells[0];
  EXPECT_EQ(c.attempts, 4);
  EXPECT_EQ(c.warned_attempts, 2);
  EXPECT_EQ(c.warnings, 3);
  EXPECT_EQ(c.warning_kinds.at("mjWARN_BADQACC"), 2);
  EXPECT_EQ(c.warning_kinds.at("mjWARN_CONTACTFULL"), 1);
  EXPECT_EQ(c.played_steps, 3);  // the placeholder of b is not played
  EXPECT_EQ(c.unknown_validity, 1);
  EXPECT_EQ(c.Infeasible(), 1);
  EXPECT_EQ(c.infeasible.at(Infeasibility::kTooFewValid), 1);
  EXPECT_EQ(WarnedAttempts(cells), 2);

  const Table t = BuildHarnessChecks(run);
  const auto rows = ToJson(t)["rows"];
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0]["Attempts with physics warnings"], "2");
  EXPECT_EQ(rows[0]["Warning kinds"], "mjWARN_BADQACC x2, mjWARN_CONTACTFULL x1");
  EXPECT_EQ(rows[0]["Fixation: < 3 valid"], "1");
  EXPECT_EQ(HarnessChecksNote(run, "table3", "paper"),
            "Harness checks (harness_checks table): MuJoCo's physics warned in 2 of 4 attempts "
            "(o4-mini [synthetic] table3 full 2); 1 of 3 played steps were infeasible (o4-mini "
            "[synthetic] table3 full 1).");
  EXPECT_EQ(HarnessChecksNote(run, "table1", ""),
            "Harness checks (harness_checks table): MuJoCo's physics warned in 0 of 0 attempts; 0 "
            "of 0 played steps were infeasible.");
  const auto j = HarnessChecksJson(cells);
  EXPECT_EQ(j[0]["infeasible_by_reason"]["too_few_valid"], 1);
}

}  // namespace
}  // namespace replanbench::report
