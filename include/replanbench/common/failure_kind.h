// Why an execution did not do what was asked, as a value: the skills set it, the store keeps it
// per attempt (attempts.failure_kind), the failure-causes table switches on it. Pure and
// thread-safe.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "replanbench/common/enum_names.h"

namespace replanbench {

enum class FailureKind {
  kNone,            // no failure: the execution did what it set out to do
  kNoHold,          // nothing held: missed pick, no piece or driver in the gripper
  kDrop,            // the grip slipped: the piece or tool was dropped
  kCollision,       // unexpected contact, a knocked body, a blocked motion
  kIk,              // no IK solution
  kNoPlan,          // the motion planner failed
  kWrongCandidate,  // another candidate than the selected one was executed
  kOffTarget,       // the motion completed, yet the judge says the instruction is not met
  kOther,           // stopped for a reason none of the above names
  // grip: the played setting against the step's physical requirement (env/mujoco_grip.h)
  kGripDropped,  // the piece left the pads under the worker's action
  kGripSlip,     // firm: it slipped further than the requirement allows
  kGripTooFirm,  // light: the pads pressed harder than the requirement's cap
};

inline constexpr auto kFailureKindNames = std::to_array<EnumName<FailureKind>>({
    {FailureKind::kNone, ""},
    {FailureKind::kNoHold, "no_hold"},
    {FailureKind::kDrop, "drop"},
    {FailureKind::kCollision, "collision"},
    {FailureKind::kIk, "ik"},
    {FailureKind::kNoPlan, "no_plan"},
    {FailureKind::kWrongCandidate, "wrong_candidate"},
    {FailureKind::kOffTarget, "off_target"},
    {FailureKind::kOther, "other"},
    {FailureKind::kGripDropped, "grip_dropped"},
    {FailureKind::kGripSlip, "grip_slip"},
    {FailureKind::kGripTooFirm, "grip_too_firm"},
});
static_assert(CoversEnum(kFailureKindNames));

// "" for kNone, else "no_hold", "drop", ..., "grip_too_firm"
constexpr const char* FailureKindName(FailureKind k) { return NameOf(kFailureKindNames, k); }
constexpr std::optional<FailureKind> ParseFailureKind(std::string_view s) {
  return ParseName(kFailureKindNames, s);
}

}  // namespace replanbench
