// One skill's report (skills::ExecutionReport) as the loop records it: its failure kind (the
// skill's own stop kind, the injected fault's kind and a collision for unexpected contacts or a
// knocked body, the first of them in the priority order of loop/failure.h) and its account in
// words. Pure, thread-safe, no errors.
#pragma once

#include <string>

#include "replanbench/common/failure_kind.h"
#include "replanbench/skills/executor.h"

namespace replanbench::env {

FailureKind ReportFailureKind(const skills::ExecutionReport& report);

// "regrasp completed", "pick_tool stopped: <why> (fault missed_pick)", "... (unexpected
// contact)" (ExecutionResult::detail, which the judge detail's "execution" keeps).
std::string DescribeReport(const skills::ExecutionReport& report);

}  // namespace replanbench::env
