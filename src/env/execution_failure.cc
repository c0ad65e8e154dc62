#include "replanbench/env/execution_failure.h"

#include "replanbench/loop/failure.h"

namespace replanbench::env {

FailureKind ReportFailureKind(const skills::ExecutionReport& report) {
  return loop::FirstFailureKind({report.failure_kind,
                                 loop::InjectedFailureKind(report.fault_injected),
                                 report.Faulted() ? FailureKind::kCollision : FailureKind::kNone});
}

std::string DescribeReport(const skills::ExecutionReport& r) {
  std::string s = r.skill + (r.completed ? " completed" : " stopped: " + r.failure);
  if (r.fault_injected != FaultKind::kNone) {
    s += std::string(" (fault ") + FaultKindName(r.fault_injected) + ")";
  }
  if (r.Faulted()) s += " (unexpected contact)";
  return s;
}

}  // namespace replanbench::env
