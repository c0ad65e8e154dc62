// The root cause of every failed step, named from the ground truth the store records: the
// step's outcome, the selection judge and the truth columns of each attempt, the skill's own
// account of the execution (judge_detail_json "execution"), and the candidate funnel.
//
// A failed step is a step that is not a Task Success (metrics.h). RootCause gives each one
// exactly one cause, by the first rule that applies:
//   1. infrastructure: an InfraError step, or a step after one (left out of the denominators).
//   2. not_reached: NotReached, after an earlier failure ended the episode.
//   3. infeasible_step: the candidate set O held fewer than three candidates (funnel_plannable
//      < 3; grasp task only). The validity of the offered candidates is not recorded, so a step
//      whose O held three or more candidates of which fewer than three were valid is not
//      caught here: it falls to the rules below.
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

// The root cause of a failed step of episode `e`; std::nullopt for a Task Success.
std::optional<StepCause> RootCause(const EpisodeRow& e, const StepRow& s);

}  // namespace replanbench::report
