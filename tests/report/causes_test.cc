// RootCause on hand-made steps: one case per rule of causes.h.
#include "replanbench/report/causes.h"

#include <gtest/gtest.h>

namespace replanbench::report {
namespace {

using store::ExternalVerdict;
using store::InternalVerdict;
using store::Outcome;

AttemptRow Executed(bool selection_valid, bool execution_succeeded, ExternalVerdict external,
                    FailureKind kind = FailureKind::kNone, bool completed = true) {
  AttemptRow a;
  a.format_valid = true;
  a.executed = true;
  a.execution_ok = completed;
  a.failure_kind = kind;
  a.judge_selection_valid = a.truth_selection_consistent = selection_valid;
  a.truth_execution_succeeded = execution_succeeded;
  a.judge_task_success = execution_succeeded && selection_valid;
  a.external_verdict = external;
  return a;
}

AttemptRow Rejected(bool selection_valid) {
  AttemptRow a;
  a.format_valid = true;
  a.internal_verdict = InternalVerdict::kRejectConsistency;
  a.truth_selection_consistent = selection_valid;
  return a;
}

StepRow Step(Outcome outcome, std::vector<AttemptRow> attempts, std::optional<bool> task) {
  store::StepRecord r;
  r.outcome = outcome;
  r.attempts = std::move(attempts);
  r.judge_task_success = task;
  r.funnel.plannable = 12;
  return StepRow(std::move(r));
}

std::string CauseOf(const StepRow& s, Outcome episode = Outcome::kSelectionFailure) {
  EpisodeRow e;
  e.outcome = episode;
  const auto c = RootCause(e, s);
  return c ? StepCauseName(*c) : "success";
}

TEST(CausesTest, SuccessHasNoCause) {
  EXPECT_EQ(CauseOf(Step(Outcome::kSuccess, {Executed(true, true, ExternalVerdict::kYes)}, true)),
            "success");
}

TEST(CausesTest, InfrastructureAndUnreachedSteps) {
  EXPECT_EQ(CauseOf(Step(Outcome::kInfraError, {}, std::nullopt)), "infrastructure");
  EXPECT_EQ(CauseOf(StepRow(), Outcome::kInfraError), "infrastructure");
  EXPECT_EQ(CauseOf(StepRow(), Outcome::kExecutionFailure), "not_reached");
}

TEST(CausesTest, TooFewCandidatesIsInfeasible) {
  StepRow s = Step(Outcome::kSelectionFailure, {Rejected(false)}, false);
  s.funnel.plannable = 2;
  EXPECT_EQ(CauseOf(s), "infeasible_step");
}

TEST(CausesTest, TooFewValidCandidatesOrNoToolIsInfeasible) {
  // three or more in O, fewer than three satisfy the instruction: the strict metric is out of
  // reach, whatever the model does
  StepRow s = Step(Outcome::kSelectionFailure, {Rejected(true)}, false);
  s.valid_candidates = 2;
  EXPECT_EQ(CauseOf(s), "infeasible_step");
  s.valid_candidates = 3;
  EXPECT_EQ(CauseOf(s), "selection_failure_valid_rejected");
  // a tool step that no tool satisfies
  EpisodeRow tools;
  tools.task = "tools";
  tools.outcome = Outcome::kSelectionFailure;
  s.valid_candidates = 0;
  tools.steps = {s};
  EXPECT_EQ(StepCauseName(*RootCause(tools, tools.steps[0])), "infeasible_step");
}

TEST(CausesTest, SelectionFailures) {
  EXPECT_EQ(CauseOf(Step(Outcome::kSelectionFailure,
                         {Rejected(false), Rejected(true), Rejected(false)}, false)),
            "selection_failure_valid_rejected");
  EXPECT_EQ(CauseOf(Step(Outcome::kSelectionFailure,
                         {Rejected(false), Rejected(false), Rejected(false)}, false)),
            "selection_failure_invalid_rejected");
  EXPECT_EQ(CauseOf(Step(Outcome::kUnexecutable, {}, false)), "unexecutable_selection");
  // the no_op option: an id outside O is stored, nothing moves, the step "succeeds"
  AttemptRow outside;
  outside.format_valid = false;
  outside.judge_selection_valid = false;
  EXPECT_EQ(CauseOf(Step(Outcome::kSuccess, {outside}, false)), "unexecutable_selection");
}

TEST(CausesTest, ExecutionFailures) {
  // one successful execution rejected is enough: accepting it would have passed the step
  EXPECT_EQ(
      CauseOf(Step(
          Outcome::kExecutionFailure,
          {Executed(true, false, ExternalVerdict::kNo, FailureKind::kCollision, false),
           Executed(true, true, ExternalVerdict::kNo), Executed(true, false, ExternalVerdict::kNo)},
          false)),
      "external_false_negative");
  // every rejection was right: the last execution decides
  EXPECT_EQ(
      CauseOf(Step(Outcome::kExecutionFailure,
                   {Executed(true, false, ExternalVerdict::kNo, FailureKind::kIk, false)}, false)),
      "execution_failed:ik");
  EXPECT_EQ(CauseOf(Step(Outcome::kExecutionFailure, {Executed(false, false, ExternalVerdict::kNo)},
                         false)),
            "wrong_selection_executed");
}

TEST(CausesTest, AcceptedButWrong) {
  EXPECT_EQ(CauseOf(Step(Outcome::kSuccess, {Executed(true, false, ExternalVerdict::kYes)}, false)),
            "external_false_positive");
  // without the external check: the selection or the execution
  EXPECT_EQ(
      CauseOf(Step(Outcome::kSuccess, {Executed(false, false, ExternalVerdict::kNotRun)}, false)),
      "wrong_selection_executed");
  EXPECT_EQ(
      CauseOf(Step(Outcome::kSuccess,
                   {Executed(true, false, ExternalVerdict::kNotRun, FailureKind::kDrop)}, false)),
      "execution_failed:drop");
  EXPECT_EQ(
      CauseOf(Step(Outcome::kSuccess, {Executed(true, true, ExternalVerdict::kYes)}, std::nullopt)),
      "unjudged");
}

TEST(CausesTest, TheFaultIsTheStoredFailureKind) {
  // every stored kind is the fault as it is, whatever the skill's text says
  for (const auto& [kind, name] : kFailureKindNames) {
    if (kind == FailureKind::kNone) continue;
    AttemptRow a = Executed(true, false, ExternalVerdict::kNotRun, kind);
    a.judge_detail_json = nlohmann::json{{"execution", "regrasp stopped: no IK solution"}}.dump();
    EXPECT_EQ(AttemptFault(a), kind) << name;
  }
  // no kind stored: a completed motion is off target, a stopped one other
  EXPECT_EQ(AttemptFault(Executed(true, false, ExternalVerdict::kNotRun)), FailureKind::kOffTarget);
  EXPECT_EQ(
      AttemptFault(Executed(true, false, ExternalVerdict::kNotRun, FailureKind::kNone, false)),
      FailureKind::kOther);
  EXPECT_EQ(CauseOf(Step(Outcome::kExecutionFailure,
                         {Executed(true, false, ExternalVerdict::kNo, FailureKind::kNoPlan, false)},
                         false)),
            "execution_failed:no_plan");
}

}  // namespace
}  // namespace replanbench::report
