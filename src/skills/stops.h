// Every way a skill stops early: the detail text ExecutionReport::failure starts with, and the
// FailureKind it reports beside it. Constants; thread-safe.
#pragma once

#include <array>
#include <string_view>

#include "replanbench/common/failure_kind.h"

namespace replanbench::skills {

struct StopReason {
  FailureKind kind;
  std::string_view text;  // the whole detail, or its start where a detail follows (": ...")
};

namespace stops {
// regrasp
inline constexpr StopReason kNoPieceHeld{FailureKind::kNoHold, "the arm holds no piece"};
inline constexpr StopReason kIkCandidate{FailureKind::kIk, "no IK solution for the candidate"};
inline constexpr StopReason kIkPregrasp{FailureKind::kIk, "no IK solution for the pre-grasp"};
inline constexpr StopReason kIkRetreat{FailureKind::kIk, "no IK solution for the retreat"};
// every planned motion (followed by the planner's error) and an injected blocked motion
inline constexpr StopReason kPlanningFailed{FailureKind::kNoPlan, "planning failed: "};
inline constexpr StopReason kMotionBlocked{FailureKind::kCollision, "motion blocked"};
// pick tool (the first two followed by the driver's name, the slot)
inline constexpr StopReason kAlreadyHolds{FailureKind::kOther, "the gripper already holds "};
inline constexpr StopReason kNoDriverInSlot{FailureKind::kOther, "no driver in slot "};
inline constexpr StopReason kIkPick{FailureKind::kIk, "no IK solution for the pick"};
inline constexpr StopReason kIkAboveDriver{FailureKind::kIk, "no IK solution above the driver"};
inline constexpr StopReason kIkLift{FailureKind::kIk, "no IK solution for the lift"};
// hand over, return tool
inline constexpr StopReason kNoDriverHeld{FailureKind::kNoHold, "no driver in the gripper"};
inline constexpr StopReason kNoHandoverSite{FailureKind::kOther, "the model has no handover site"};
inline constexpr StopReason kIkHandover{FailureKind::kIk, "no IK solution at the handover pose"};
inline constexpr StopReason kNoSuchSlot{FailureKind::kOther, "no such slot"};
inline constexpr StopReason kIkAboveSlot{FailureKind::kIk, "no IK solution above the slot"};
inline constexpr StopReason kIkDescent{FailureKind::kIk,
                                       "no IK solution on the descent into the slot"};

inline constexpr std::array kAll{
    kNoPieceHeld,    kIkCandidate,    kIkPregrasp, kIkRetreat,     kPlanningFailed, kMotionBlocked,
    kAlreadyHolds,   kNoDriverInSlot, kIkPick,     kIkAboveDriver, kIkLift,         kNoDriverHeld,
    kNoHandoverSite, kIkHandover,     kNoSuchSlot, kIkAboveSlot,   kIkDescent};
}  // namespace stops

}  // namespace replanbench::skills
