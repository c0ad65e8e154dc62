// Ground-truth judges: the simulator's own verdict on a step, from simulator state only (never
// a model); the benchmark scores the models' verdicts against these. The fixation rule (the
// paper's): the TCP of the regrasping arm moves along the instruction's axis with its sign by at
// least 10 % of the travel range (floored at kMinTravelRange), without an unexpected contact,
// the piece still held (docs/ARCHITECTURE.md, skills).
//
// Units: m, instruction frame (common/pose.h). The judges read the simulators passed in (which
// belong to the caller's thread) and keep no state. Errors: none thrown for a failed step (the
// verdict says why); a simulator failure while computing kinematics is a SimError.
#pragma once

#include <string>
#include <vector>

#include "replanbench/common/pose.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/robot/arm.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"

namespace replanbench::judge {

inline constexpr double kMinTravelRange = 0.05;  // m
inline constexpr double kMinFraction = 0.10;     // of the travel range

struct FixationExpectation {
  robot::Arm arm = robot::Arm::kLeft;
  std::string piece;  // body the arm must hold
  int axis = 0;       // instruction-frame axis: 0 = x (left/right), 1 = y (up/down)
  int sign = +1;
  double travel_range = kMinTravelRange;  // m
  double min_fraction = kMinFraction;
  double MinDisplacement() const { return min_fraction * travel_range; }
};

// The expectation for "move the grasp towards `direction`" on the set's piece.
FixationExpectation MakeFixationExpectation(const grasp::CandidateSet& set, Direction direction);
// The travel range of a set along an instruction axis: the extent of the grasp points of the
// feasible set O and the current grasp, floored at kMinTravelRange.
double TravelRange(const grasp::CandidateSet& set, int axis,
                   const InstructionFrame& frame = InstructionFrame());

struct JudgeResult {
  bool success = false;
  bool direction_ok = false;
  bool distance_ok = false;
  bool held = false;
  bool no_unexpected_contact = true;
  double displacement = 0;  // m along the axis, signed, instruction frame
  std::string reason;       // one line: what failed, or "ok"
};

// Grasp point (TCP of `arm`) in the instruction frame for a simulator state.
Vec3 GraspPointI(const sim::Sim& sim, robot::Arm arm, const InstructionFrame& frame = {});

// Judges a fixation step from the states before and after it. `report` supplies the unexpected
// contacts the executor observed in MuJoCo during the motion (nullptr: none known).
JudgeResult JudgeFixationStep(sim::Sim& before, sim::Sim& after,
                              const FixationExpectation& expectation,
                              const skills::ExecutionReport* report = nullptr,
                              const InstructionFrame& frame = {});

struct SelectionVerdict {
  int id = -1;
  bool exists = false;      // in the feasible set O
  bool valid = false;       // exists and satisfies the direction-and-distance rule
  double displacement = 0;  // m, candidate grasp point minus current grasp point, on the axis
};
struct SelectionResult {
  std::vector<SelectionVerdict> verdicts;
  bool all_valid = false;  // the paper's Selection Success: all selected ids valid
};
SelectionResult SelectionValidity(const grasp::CandidateSet& set,
                                  const std::vector<int>& selected_ids,
                                  const FixationExpectation& expectation);

struct ToolJudgeResult {
  bool success = false;
  bool in_gripper = false;       // the expected driver is held by both pads
  bool at_handover = false;      // the tool arm's TCP within 3 cm of the handover site
  bool others_in_stand = false;  // every other driver within 1 cm of its slot
  std::string reason;
};
// Tool step: the driver of `expected_slot` is in the tool arm's gripper at the handover pose,
// the other drivers in the stand.
ToolJudgeResult JudgeToolStep(const sim::Sim& after, int expected_slot);

}  // namespace replanbench::judge
