// The root cause of every failed step (one per step, by the first rule that applies: the rules
// are listed in docs/ARCHITECTURE.md, report), from what the store records: the outcome, the
// judge and truth columns of each attempt, its stored failure kind, and the candidate funnel;
// and the infeasible-step rule the harness checks share.
// Pure functions of the recorded rows: thread-safe; no errors.
#pragma once

#include <optional>
#include <string>

#include "replanbench/common/failure_kind.h"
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

struct StepCause {
  FailureCause cause = FailureCause::kUnjudged;
  FailureKind fault = FailureKind::kNone;  // set for kExecutionFailed only
  auto Tie() const { return std::tie(cause, fault); }
  bool operator<(const StepCause& o) const { return Tie() < o.Tie(); }
  bool operator==(const StepCause& o) const { return Tie() == o.Tie(); }
};
// "execution_failed:no_plan" for an execution failure, else the cause's name.
std::string StepCauseName(const StepCause& c);

// The fault of an executed attempt: its stored failure kind (attempts.failure_kind); where none
// is stored, off_target when the motion completed (execution_ok), else other.
FailureKind AttemptFault(const AttemptRow& a);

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
