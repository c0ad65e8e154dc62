#include "replanbench/report/causes.h"

#include <algorithm>
#include <array>

#include "replanbench/common/enum_names.h"

namespace replanbench::report {

namespace {

using store::ExternalVerdict;
using store::InternalVerdict;
using store::Outcome;

constexpr auto kCauseNames = std::to_array<EnumName<FailureCause>>({
    {FailureCause::kInfrastructure, "infrastructure"},
    {FailureCause::kNotReached, "not_reached"},
    {FailureCause::kInfeasibleStep, "infeasible_step"},
    {FailureCause::kUnexecutableSelection, "unexecutable_selection"},
    {FailureCause::kSelectionFailureValidRejected, "selection_failure_valid_rejected"},
    {FailureCause::kSelectionFailureInvalidRejected, "selection_failure_invalid_rejected"},
    {FailureCause::kExternalFalseNegative, "external_false_negative"},
    {FailureCause::kExternalFalsePositive, "external_false_positive"},
    {FailureCause::kWrongSelectionExecuted, "wrong_selection_executed"},
    {FailureCause::kExecutionFailed, "execution_failed"},
    {FailureCause::kUnjudged, "unjudged"},
});
static_assert(CoversEnum(kCauseNames));

// The selection size of the grasp task: a step whose candidate set is smaller cannot succeed.
constexpr int kGraspSelectionSize = 3;

bool RejectedByInternal(const AttemptRow& a) {
  return a.internal_verdict == InternalVerdict::kRejectConsistency ||
         a.internal_verdict == InternalVerdict::kRejectFormat;
}

// The last attempt that executed something, or null.
const AttemptRow* LastExecuted(const StepRow& s) {
  for (auto it = s.attempts.rbegin(); it != s.attempts.rend(); ++it) {
    if (it->executed) return &*it;
  }
  return nullptr;
}

// Rule 8: the last executed attempt decides between a wrong selection and a failed execution.
StepCause ByExecution(const StepRow& s) {
  const AttemptRow* a = LastExecuted(s);
  if (!a) {
    // nothing moved: an unexecutable selection under the no_op option (internal correction off)
    if (!s.attempts.empty() && !s.attempts.back().format_valid) {
      return {FailureCause::kUnexecutableSelection};
    }
    return {FailureCause::kUnjudged};
  }
  const std::optional<bool> valid =
      a->judge_selection_valid ? a->judge_selection_valid : a->truth_selection_consistent;
  if (!valid) return {FailureCause::kUnjudged};
  if (!*valid) return {FailureCause::kWrongSelectionExecuted};
  return {FailureCause::kExecutionFailed, AttemptFault(*a)};
}

constexpr auto kInfeasibilityNames = std::to_array<EnumName<Infeasibility>>({
    {Infeasibility::kFeasible, ""},
    {Infeasibility::kTooFewCandidates, "too_few_candidates"},
    {Infeasibility::kTooFewValid, "too_few_valid"},
    {Infeasibility::kNoSuchTool, "no_such_tool"},
    {Infeasibility::kToolHeld, "tool_held"},
});
static_assert(CoversEnum(kInfeasibilityNames));

// A string field of a JSON object text, or "" when the text or the field is missing.
std::string JsonString(const std::string& text, const char* key) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains(key) || !j[key].is_string()) return "";
  return j[key].get<std::string>();
}

// The tool handed over when the step ended: its last execution's judge detail ("handed_over"
// in the MuJoCo cell, "held" in the kinematic stand-in); nullopt when nothing executed.
std::optional<std::string> HandedOverAfter(const StepRow& s) {
  const AttemptRow* a = LastExecuted(s);
  if (!a) return std::nullopt;
  const auto j = nlohmann::json::parse(a->judge_detail_json, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  for (const char* key : {"handed_over", "held"}) {
    if (j.contains(key) && j[key].is_string()) return j[key].get<std::string>();
  }
  return std::nullopt;
}

// The tool held at the start of step `s`: the last hand-over of the steps before it ("" at the
// episode's start, where the scenarios hold no tool).
std::string HeldAtStart(const EpisodeRow& e, const StepRow& s) {
  std::string held;
  for (const StepRow& before : e.steps) {
    if (before.step_index >= s.step_index) break;
    if (auto tool = HandedOverAfter(before)) held = *tool;
  }
  return held;
}

}  // namespace

const char* InfeasibilityName(Infeasibility i) { return NameOf(kInfeasibilityNames, i); }

Infeasibility StepInfeasibility(const EpisodeRow& e, const StepRow& s) {
  if (e.task == "tools") {
    if (!s.recorded || !s.valid_candidates) return Infeasibility::kFeasible;
    if (*s.valid_candidates == 0) return Infeasibility::kNoSuchTool;
    const std::string named = JsonString(s.expectation_json, "tool");
    if (!named.empty() && named == HeldAtStart(e, s)) return Infeasibility::kToolHeld;
    return Infeasibility::kFeasible;
  }
  if (s.funnel.plannable && *s.funnel.plannable < kGraspSelectionSize) {
    return Infeasibility::kTooFewCandidates;
  }
  if (s.recorded && s.valid_candidates && *s.valid_candidates < kGraspSelectionSize) {
    return Infeasibility::kTooFewValid;
  }
  return Infeasibility::kFeasible;
}

const char* FailureCauseName(FailureCause c) { return NameOf(kCauseNames, c); }

std::string StepCauseName(const StepCause& c) {
  std::string name = FailureCauseName(c.cause);
  if (c.cause == FailureCause::kExecutionFailed) {
    name += ':';  // appended in two steps: GCC 12 warns (-Wrestrict) on ":" + std::string
    name += FailureKindName(c.fault);
  }
  return name;
}

FailureKind AttemptFault(const AttemptRow& a) {
  if (a.failure_kind != FailureKind::kNone) return a.failure_kind;
  // the skill named no fault: the motion either completed off target or stopped
  return a.execution_ok.value_or(false) ? FailureKind::kOffTarget : FailureKind::kOther;
}

std::optional<StepCause> RootCause(const EpisodeRow& e, const StepRow& s) {
  if (e.InfraStep(s)) return StepCause{FailureCause::kInfrastructure};
  if (StepTaskSuccess(s)) return std::nullopt;
  if (s.outcome == Outcome::kNotReached) return StepCause{FailureCause::kNotReached};
  if (StepInfeasibility(e, s) != Infeasibility::kFeasible) {
    return StepCause{FailureCause::kInfeasibleStep};
  }
  switch (s.outcome) {
    case Outcome::kUnexecutable:
      return StepCause{FailureCause::kUnexecutableSelection};
    case Outcome::kSelectionFailure: {
      const bool valid_rejected =
          std::any_of(s.attempts.begin(), s.attempts.end(), [](const AttemptRow& a) {
            return RejectedByInternal(a) && a.truth_selection_consistent.value_or(false);
          });
      return StepCause{valid_rejected ? FailureCause::kSelectionFailureValidRejected
                                      : FailureCause::kSelectionFailureInvalidRejected};
    }
    case Outcome::kExecutionFailure: {
      const bool valid_rejected =
          std::any_of(s.attempts.begin(), s.attempts.end(), [](const AttemptRow& a) {
            return a.external_verdict == ExternalVerdict::kNo &&
                   a.truth_execution_succeeded.value_or(false);
          });
      if (valid_rejected) return StepCause{FailureCause::kExternalFalseNegative};
      return ByExecution(s);
    }
    case Outcome::kSuccess: {
      // the loop accepted the step, the judge does not confirm it
      const AttemptRow* a = s.attempts.empty() ? nullptr : &s.attempts.back();
      if (a && a->external_verdict == ExternalVerdict::kYes &&
          !a->truth_execution_succeeded.value_or(true)) {
        return StepCause{FailureCause::kExternalFalsePositive};
      }
      if (!s.judge_task_success) return StepCause{FailureCause::kUnjudged};
      return ByExecution(s);
    }
    default:
      return StepCause{FailureCause::kUnjudged};
  }
}

}  // namespace replanbench::report
