// The grip task's ground-truth rules, for every Environment that plays a grip (the kinematic
// stand-in and the MuJoCo cell alike): the direction and size verdicts of a new grip setting
// against a step's expectation (from the numbers, never from strings), the physical requirement
// on what the played grip measured, and the stand-in's own grip model.
//
// Size rule: a parameter with a direction must move that way by a fraction of its range (width:
// width_max_mm - width_min_mm, force: force_max_n - force_min_n) in [kGripSlightMin,
// kGripSlightMax] for a slight change and at least kGripLargeMin for a large one; a parameter
// whose direction is kAny is not judged. Requirement: firm, the piece is held and slipped at most
// max_slip_mm; light, the piece is held and the peak pad force is at most force_cap_n.
//
// Units: mm, N, N m, s (common/grip.h). Pure functions: thread-safe, no errors.
#pragma once

#include <optional>
#include <string>

#include "replanbench/common/grip.h"
#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"

namespace replanbench::env {

inline constexpr double kGripSlightMin = 0.03;
inline constexpr double kGripSlightMax = 0.25;
inline constexpr double kGripLargeMin = 0.25;

// The verdicts on the change from `from` to `to`, and each parameter's signed change as a
// fraction of its range.
struct GripChange {
  bool direction_ok = false;  // every judged parameter moved the instructed way
  bool size_ok = false;       // and by the instructed size
  double width_fraction = 0;
  double force_fraction = 0;
  bool ok() const { return direction_ok && size_ok; }
};
GripChange JudgeGripChange(const GripSetting& from, const GripSetting& to,
                           const loop::GripExpectation& expectation, const GripLimits& limits);

// The grip selection judge: one id that is a grip setting inside `limits` whose change from
// `current` passes JudgeGripChange. detail: JSON {"width_mm", "force_n", "direction_ok",
// "size_ok", "width_fraction", "force_fraction"} (or {"error": ...} for a bad answer); measure 1
// when ok.
loop::JudgeResult JudgeGripSelection(const loop::Selection& selection, const GripSetting& current,
                                     const loop::GripExpectation& expectation,
                                     const GripLimits& limits);

// Whether `m` meets `requirement`; `why` (optional) gets the failed condition.
bool MeetsGripRequirement(const GripMeasurement& m, const loop::GripRequirement& requirement,
                          std::string* why = nullptr);

// The grip state judge between two frames: the change of the setting from `from` to `to`
// (JudgeGripChange) and the requirement on `measured`, the measurement made at `to` (none: the
// grip was not played, which fails). measure: the slip (firm) or the peak pad force (light);
// detail_json: the setting, the measurements and the three verdicts.
loop::TransitionJudgement JudgeGripTransition(const GripSetting& from, const GripSetting& to,
                                              const std::optional<GripMeasurement>& measured,
                                              const loop::GripExpectation& expectation,
                                              const GripLimits& limits);

// The kinematic stand-in's grip (no physics engine): the pads press with the commanded force F;
// the friction they can hold along the piece is 2 mu F (mu = kStandInPadFriction); the worker's
// load is the push plus the twist over the pads' lever kStandInTwistLever. A load above that
// slips at kStandInSlipRate mm per newton-second of excess; the piece is held while it slipped
// less than kStandInPadLength and the pads hold its weight (2 mu F >= m g, m = kStandInPieceMass).
inline constexpr double kStandInPadFriction = 0.8;
inline constexpr double kStandInTwistLever = 0.02;  // m
inline constexpr double kStandInSlipRate = 0.5;     // mm / (N s)
inline constexpr double kStandInPadLength = 20.0;   // mm
inline constexpr double kStandInPieceMass = 0.6;    // kg
// The stand-in's gripper (a Robotiq 2F-140 within its force model) and held piece (40 mm).
GripLimits StandInGripLimits();
GripMeasurement StandInGrip(const GripSetting& setting, const loop::GripRequirement& requirement);

}  // namespace replanbench::env
