// The grip task's values: a grip setting (the gripper's commanded opening width and grasp force,
// the grip task's Action Target), the gripper's ranges, and what a played grip measures during
// the worker's action. Shared by the vlm layer (the answer's range checks, the prompt), the loop
// (the format check, the judges) and the environments (playing a setting).
//
// Units: millimetres (widths, slip), newtons (forces), newton-metres (torque), seconds. Pure
// value types and functions: thread-safe.
#pragma once

#include <optional>
#include <string>

namespace replanbench {

// A grip setting: the opening the gripper moves to before it closes on the piece, and the force
// limit it closes with (the pads press with at most this force).
struct GripSetting {
  double width_mm = 0;
  double force_n = 0;
  bool operator==(const GripSetting&) const = default;
};

// The gripper's ranges as the grip prompt states them. A setting is valid when width_mm lies in
// [width_min_mm, width_max_mm] and force_n in [force_min_n, force_max_n]; width_min_mm is the
// held piece's width plus the clearance it needs to fit between the pads (piece_width_mm <
// width_min_mm).
struct GripLimits {
  double width_min_mm = 0;
  double width_max_mm = 0;
  double force_min_n = 0;
  double force_max_n = 0;
  double piece_width_mm = 0;
};

// The grip's id as a selection names it, "width=85.0mm,force=40.0N" (0.1 resolution); the grip
// task's Selection holds exactly this one id, and ParseGripId reads it back (stored answers
// replay).
std::string GripId(const GripSetting& setting);
// The strict inverse of GripId (the exact form, numbers with one decimal); nullopt otherwise.
std::optional<GripSetting> ParseGripId(const std::string& id);

// "" when `setting` lies inside `limits`, else a sentence naming the offending value and the
// range ("width 30.0 mm: the piece (40.0 mm wide) does not fit; the opening must be 45.0 to
// 140.0 mm"), the format check's e_logic.
std::string CheckGripSetting(const GripSetting& setting, const GripLimits& limits);

// What a played grip measured while the worker's action was applied to the held piece.
struct GripMeasurement {
  double slip_mm = 0;       // the piece's largest displacement relative to the pads
  double peak_force_n = 0;  // the largest normal force one pad presses the piece with (settled:
                            // the commanded force)
  bool held = false;        // the piece is still between the pads at the end
  double push_n = 0;        // the worker's action: a push along the piece,
  double twist_nm = 0;      // a twist about it,
  double duration_s = 0;    // for this long
};

// The gripper's own measurements as the External checker reads them (an option):
// "Gripper measurements during the worker's action (push 30.0 N along the piece, twist 1.00 N m,
// 1.0 s): slip 1.2 mm, peak pad force 38.0 N, piece held: yes."
std::string GripMeasurementText(const GripMeasurement& m);

}  // namespace replanbench
