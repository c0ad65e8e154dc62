// A fault injected into one execution (a scenario's perturbations.faults, `execute --inject`),
// as a value: the scenario reader parses its name once, the environments and the skills switch
// on it. Pure and thread-safe.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "replanbench/common/enum_names.h"

namespace replanbench {

enum class FaultKind {
  kNone,
  kGraspSlip,       // the grip opens after closing: the piece / tool is no longer held
  kMissedPick,      // the approach stops short: the gripper closes on nothing
  kBlockedMotion,   // the transfer motion stops part way
  kWrongCandidate,  // another candidate (or tool) is executed instead of the selected one
};

inline constexpr auto kFaultKindNames =
    std::to_array<EnumName<FaultKind>>({{FaultKind::kNone, "none"},
                                        {FaultKind::kGraspSlip, "grasp_slip"},
                                        {FaultKind::kMissedPick, "missed_pick"},
                                        {FaultKind::kBlockedMotion, "blocked_motion"},
                                        {FaultKind::kWrongCandidate, "wrong_candidate"}});
static_assert(CoversEnum(kFaultKindNames));

// "none", "grasp_slip", "missed_pick", "blocked_motion", "wrong_candidate".
constexpr const char* FaultKindName(FaultKind k) { return NameOf(kFaultKindNames, k, "none"); }
// nullopt for an unknown name.
constexpr std::optional<FaultKind> ParseFaultKind(std::string_view s) {
  return ParseName(kFaultKindNames, s);
}

}  // namespace replanbench
