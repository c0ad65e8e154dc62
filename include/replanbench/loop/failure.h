// The typed failure of an executed attempt (common/failure_kind.h), combined from what the
// environment reports and what the judge says. Pure functions, thread-safe, no errors.
#pragma once

#include <initializer_list>
#include <optional>
#include <string_view>

#include "replanbench/common/failure_kind.h"
#include "replanbench/common/fault_kind.h"

namespace replanbench::loop {

// The kind an injected fault causes: grasp_slip -> drop, missed_pick -> no_hold,
// wrong_candidate -> wrong_candidate, blocked_motion -> collision, none -> kNone.
FailureKind InjectedFailureKind(FaultKind fault);

// The first of `kinds` in the priority order ik, no_plan, drop, no_hold, wrong_candidate,
// collision (the skill's stop comes before the fault it reports, which comes before contacts);
// kNone when none of them is one of those six.
FailureKind FirstFailureKind(std::initializer_list<FailureKind> kinds);

// The value stored per attempt: the execution's own kind (ExecutionResult::failure_kind, already
// combined by FirstFailureKind) when it has one; else, when the judge says the instruction is not
// met, off_target if the motion completed and other if it did not; else kNone. An attempt that
// executed nothing has kNone.
FailureKind AttemptFailureKind(bool executed, FailureKind execution_kind, bool motion_completed,
                               std::optional<bool> judge_ok);

}  // namespace replanbench::loop
