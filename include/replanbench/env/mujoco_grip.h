// The grip task in the MuJoCo cell: the gripper's ranges, the worker's action a step's
// requirement states, what a played grip (skills/grip.h) measured in the units of common/grip.h,
// and the typed failure of a measurement against the requirement. MujocoEnvironmentFactory::Make
// makes a grip scenario's environment here.
//
// The environment: the start keyframe (the arms hold the extrusions), the scenario's grip_start
// settled on the acting arm's piece; each execution plays the selected setting and the step's
// worker action (firm: the stated push and twist; light: the piece's weight along it, as if the
// bench did not carry it), and the setting stays. Frames keep the state, the setting and the
// measurement of the execution before them; the state judge is env/grip_rules.h's on those.
// No candidates (the model names values), no forged inputs, no reuse across episodes.
//
// Units: mm, N, N m, s. Threads: one environment per episode and thread. Errors: InputError for
// a scenario the cell cannot play (no grip_start, a start setting out of range, an arm that
// holds nothing, occluders, an adversarial case); SimError for the simulator or the renderer.
#pragma once

#include "replanbench/common/failure_kind.h"
#include "replanbench/common/grip.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/skills/grip.h"

namespace replanbench::env {

// The cell's gripper and held pieces: opening 45..140 mm (the 40 mm extrusion and 5 mm of
// clearance, the model's full opening), force 10..100 N (the real gripper's floor, the model's
// force limit).
GripLimits CellGripLimits();

// The worker's action for `requirement` on a piece of weight `piece_weight_n` (N).
skills::WorkerAction WorkerActionFor(const loop::GripRequirement& requirement,
                                     double piece_weight_n);

// A played grip in common/grip.h's units, with the action it was played under.
GripMeasurement MeasurementOf(const skills::GripReport& report, const skills::WorkerAction& action);

// kNone when `m` meets `requirement`; otherwise kGripDropped (the piece is not held), kGripSlip
// (firm: it slipped more than allowed) or kGripTooFirm (light: the pads pressed over the cap).
FailureKind GripFailureKind(const GripMeasurement& m, const loop::GripRequirement& requirement);

}  // namespace replanbench::env
