// The grip of a held piece: a gripper setting (opening width, grasp force) applied to the piece
// an arm holds, the worker's action on it, and what the gripper measures meanwhile.
//
// Force mapping: the model's gripper (models/robotiq_2f140.xml) is a position actuator on the
// closure tendon, kp 1500 N/m, ctrl 0..0.14 m, forcerange +-100 N, which alone squeezes a 40 mm
// piece with at most kp x 40 mm = 60 N. A grip drives the closure as the real gripper's force
// setting does (the stalled fingers press with the set force): ctrl at its closed end plus, on
// each finger body, a force along its joint axis (xfrc_applied) of force_n - kp x (0.14 m -
// closure), recomputed every step, so the tendon force (each pad's push) is force_n, at most the
// model's 100 N. The opening width is where the gripper opens before it closes on a piece; a grip
// change does not release the piece, so the width only has to fit it (the caller checks that).
//
// The play: the setting for settle_time, then the worker's action for its duration (xfrc_applied
// on the piece: a push along its long axis, a twist about it), then the action stops and the
// setting stays on the Sim. Slip (m): the largest tangential displacement, during the action, of
// the piece's material points under the two pad centres relative to those pads. Peak force (N):
// the largest normal force one pad exerts on the piece (mj_contactForce summed over that pad's
// contacts) during the action. Held: both pads touch the piece at the end, slip <=
// drop_slip. Units: m, N, N m, s. Deterministic (state and arguments only); one Sim per thread;
// a MuJoCo error is a SimError, a piece that is not held is a report (failure set).
#pragma once

#include <string>
#include <vector>

#include "replanbench/robot/arm.h"
#include "replanbench/sim/world.h"

namespace replanbench::skills {

struct GripCommand {
  double width_m = 0.14;  // the opening, m
  double force_n = 60.0;  // the grasp force, N (the model's ctrl 0.14 on a 40 mm piece)
};

// The worker's action on the held piece: a push along its long axis (+ = the axis of the
// piece's longest box side as the model has it) and a twist about that axis, for duration_s.
struct WorkerAction {
  double push_n = 0;
  double twist_nm = 0;
  double duration_s = 0;
};

struct GripOptions {
  double settle_time = 0.3;  // s with the new setting before the action
  double ramp_time = 0.1;    // s of it over which the force moves to the setting
  double drop_slip = 0.02;   // m of slip beyond which the piece counts as lost
  double max_force = 100.0;  // N, the model's forcerange
};

struct GripReport {
  bool held_before = false;    // both pads on the piece once the setting settled
  double slip_m = 0;           // during the action
  double peak_force_n = 0;     // largest per-pad normal force during the action
  double settled_force_n = 0;  // the two pads' mean normal force at the end of the settle
  bool held = false;
  std::string failure;  // why nothing was played ("" when it was)
  double sim_time = 0;  // s simulated
  int physics_steps = 0;
  double wall_time = 0;                       // s
  std::vector<std::string> physics_warnings;  // Sim::TakeWarnings after the play
};

// Plays `command` and `action` on the piece `piece` (a body id) held by `arm`'s gripper.
GripReport PlayGrip(sim::Sim& sim, const robot::ArmModel& arm, int piece,
                    const GripCommand& command, const WorkerAction& action,
                    const GripOptions& options = {});

}  // namespace replanbench::skills
