#include "replanbench/loop/failure.h"

#include <array>

namespace replanbench::loop {
namespace {

// the priority order of the failure-causes table: why the skill stopped, then the fault it
// reports, then contacts, then what a played grip measured against its requirement
constexpr std::array<FailureKind, 9> kPriority = {
    FailureKind::kIk,          FailureKind::kNoPlan,         FailureKind::kDrop,
    FailureKind::kNoHold,      FailureKind::kWrongCandidate, FailureKind::kCollision,
    FailureKind::kGripDropped, FailureKind::kGripSlip,       FailureKind::kGripTooFirm};

}  // namespace

FailureKind InjectedFailureKind(FaultKind fault) {
  switch (fault) {
    case FaultKind::kGraspSlip:
      return FailureKind::kDrop;
    case FaultKind::kMissedPick:
      return FailureKind::kNoHold;
    case FaultKind::kWrongCandidate:
      return FailureKind::kWrongCandidate;
    case FaultKind::kBlockedMotion:
      return FailureKind::kCollision;
    case FaultKind::kNone:
      break;
  }
  return FailureKind::kNone;
}

FailureKind FirstFailureKind(std::initializer_list<FailureKind> kinds) {
  for (FailureKind p : kPriority) {
    for (FailureKind k : kinds) {
      if (k == p) return p;
    }
  }
  return FailureKind::kNone;
}

FailureKind AttemptFailureKind(bool executed, FailureKind execution_kind, bool motion_completed,
                               std::optional<bool> judge_ok) {
  if (!executed) return FailureKind::kNone;
  if (const FailureKind k = FirstFailureKind({execution_kind}); k != FailureKind::kNone) return k;
  if (judge_ok.has_value() && !*judge_ok) {
    return motion_completed ? FailureKind::kOffTarget : FailureKind::kOther;
  }
  return FailureKind::kNone;
}

}  // namespace replanbench::loop
