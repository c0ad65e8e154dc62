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

FailureKind InjectedFailureKind(std::string_view fault) {
  if (fault == "grasp_slip") return FailureKind::kDrop;
  if (fault == "missed_pick") return FailureKind::kNoHold;
  if (fault == "wrong_candidate") return FailureKind::kWrongCandidate;
  if (fault == "blocked_motion") return FailureKind::kCollision;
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
