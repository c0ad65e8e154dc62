// The root cause of every failed step, named from the ground truth the store records: the
// step's outcome, the selection judge and the truth columns of each attempt, the skill's own
// account of the execution (judge_detail_json "execution"), and the candidate funnel.
//
// A failed step is a step that is not a Task Success (metrics.h). RootCause gives each one
// exactly one cause, by the first rule that applies:
//   1. infrastructure: an InfraError step, or a step after one (left out of the denominators).
//   2. not_reached: NotReached, after an earlier failure ended the episode.
//   3. infeasible_step: no model could pass the step (StepInfeasibility below: fewer than three
//      candidates satisfying the instruction, or the asked-for tool missing or held).
//   4. unexecutable_selection: the step ended Unexecutable (fail_step option), or, in rule 8,
//      nothing was executed because the last selection's format was invalid (no_op option).
//   5. SelectionFailure: selection_failure_valid_rejected when at least one rejected selection
//      was valid (truth_selection_consistent: an internal false negative), else
//      selection_failure_invalid_rejected (every rejected selection was invalid).
//   6. ExecutionFailure: external_false_negative when at least one execution the External
//      Correction Model rejected had succeeded (truth_execution_succeeded); else by the last
//      executed attempt, as in rule 8.
//   7. Success that the judge does not confirm, with the External Correction Model's YES on a
//      failed execution: external_false_positive.
//   8. Otherwise, by the last executed attempt: wrong_selection_executed when its selection was
//      invalid (judge_selection_valid false), else execution_failed with the skill's fault
//      (ExecutionFault). A step with no verdict to go by is unjudged.
//
// Pure functions of the recorded rows: thread-safe; no errors.
#pragma once

#include <optional>
#include <string>

#include "replanbench/report/metrics.h"

namespace replanbench::report {

enum class FailureCause {
  kInfrastructure,
  kNotReached,
  kInfeasibleStep,
  kUnexecutableSelection,
  kSelectionFailureValidRejected,
  kSelectionFailureInvalidRejected,
  kExternalFalseNegative,
  kExternalFalsePositive,
  kWrongSelectionExecuted,
  kExecutionFailed,
  kUnjudged,
};
// "infrastructure", "not_reached", "infeasible_step", ..., "unjudged".
const char* FailureCauseName(FailureCause c);

// What went wrong in an execution of a valid selection, from the skill's report text.
enum class ExecutionFault {
  kNone,            // not an execution failure
  kNoHold,          // nothing held: missed pick, no piece / driver in the gripper
  kDrop,            // the grip slipped: the piece or tool was dropped
  kCollision,       // unexpected contact, a knocked body, a blocked motion
  kIk,              // no IK solution
  kNoPlan,          // the motion planner failed
  kWrongCandidate,  // another candidate than the selected one was executed
  kOffTarget,       // the motion completed, yet the judge says the instruction is not met
  kOther,           // none of the above could be read from the report
};
// "", "no_hold", "drop", "collision", "ik", "no_plan", "wrong_candidate", "off_target", "other".
const char* ExecutionFaultName(ExecutionFault f);

struct StepCause {
  FailureCause cause = FailureCause::kUnjudged;
  ExecutionFault fault = ExecutionFault::kNone;  // set for kExecutionFailed only
  auto Tie() const { return std::tie(cause, fault); }
  bool operator<(const StepCause& o) const { return Tie() < o.Tie(); }
  bool operator==(const StepCause& o) const { return Tie() == o.Tie(); }
};
// "execution_failed:no_plan" for an execution failure, else the cause's name.
std::string StepCauseName(const StepCause& c);

// The fault of an executed attempt, read from its judge_detail_json "execution" text and
// execution_ok.
ExecutionFault AttemptFault(const AttemptRow& a);

// Why no model could pass a step, from what the store records (the one rule for rule 3 above
// and for the report's infeasible-step counts, checks.h):
//  - fixation: the candidate set O held fewer than three candidates (funnel_plannable < 3), or
//    fewer than three of them satisfy the instruction from the step's start
//    (steps.valid_candidates < 3; the paper's strict Selection Success needs three);
//  - tools: no tool satisfies the instruction (valid_candidates 0: the asked-for tool does not
//    exist, or no tool is bigger / smaller than the held one), or the asked-for tool is the one
//    held at the step's start (the tool the previous step's last execution handed over, read
//    from its judge_detail_json "handed_over" / "held").
// A step that was not played (no row, or valid_candidates NULL: a database written before the
// column) is judged by the funnel alone. kFeasible for steps of other tasks.
enum class Infeasibility {
  kFeasible,
  kTooFewCandidates,  // fixation: O held fewer than three candidates
  kTooFewValid,       // fixation: fewer than three candidates of O satisfy the instruction
  kNoSuchTool,        // tools: no tool satisfies the instruction
  kToolHeld,          // tools: the asked-for tool is already handed over
};
// "", "too_few_candidates", "too_few_valid", "no_such_tool", "tool_held".
const char* InfeasibilityName(Infeasibility i);
// The infeasibility of step `s` of episode `e` (s is one of e.steps).
Infeasibility StepInfeasibility(const EpisodeRow& e, const StepRow& s);

// The root cause of a failed step of episode `e`; std::nullopt for a Task Success.
std::optional<StepCause> RootCause(const EpisodeRow& e, const StepRow& s);

}  // namespace replanbench::report
