// Executing Action Targets in the simulator: regrasp, pick tool, hand over, return tool, with
// configurable fault injection. Every skill plans (plan::JointPlanner against the current
// state), time-parameterises and tracks its motions with the arm's position actuators, one
// setpoint per physics step, and monitors MuJoCo's contacts on every step; ExecutorOptions
// chooses full dynamics or the hybrid mode (kinematic free-space transits, resting bystanders
// frozen). docs/ARCHITECTURE.md (skills) gives the design.
//
// Units: m, rad, s (ExecutorOptions says each). Not thread-safe: one Executor per thread; the
// model is only read. Errors: a skill that fails (no IK, no plan, a lost hold, a contact)
// returns a report saying why, as text and as a FailureKind, never throws; a MuJoCo error or the
// planner's wall-clock safety net is a SimError (the episode's InfraError).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/common/failure_kind.h"
#include "replanbench/common/fault_kind.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/grasp/tools.h"
#include "replanbench/plan/planner.h"
#include "replanbench/robot/arm.h"
#include "replanbench/sim/world.h"

namespace replanbench::skills {

using robot::Arm;

struct ExecutorScratch;

// The injected fault (common/fault_kind.h): kBlockedMotion stops the transfer at
// FaultSpec::blocked_fraction of its duration, kWrongCandidate executes FaultSpec::substitute.
using replanbench::FaultKind;
using replanbench::FaultKindName;
using replanbench::ParseFaultKind;

enum class PhysicsMode { kFull, kHybrid };
// "full", "hybrid"; nullopt if unknown.
const char* PhysicsModeName(PhysicsMode mode);
std::optional<PhysicsMode> ParsePhysicsMode(std::string_view s);

struct FaultSpec {
  FaultKind kind = FaultKind::kNone;
  double blocked_fraction = 0.5;  // kBlockedMotion: share of the transfer executed
  double missed_offset = 0.06;    // kMissedPick: m the approach stops short
  std::optional<grasp::GraspCandidate> substitute;  // kWrongCandidate (regrasp)
  int substitute_slot = -1;                         // kWrongCandidate (pick tool)
};

// A different feasible candidate than `selected_id`, drawn from `rng` (nullopt when O has no
// other).
std::optional<grasp::GraspCandidate> PickWrongCandidate(const grasp::CandidateSet& set,
                                                        int selected_id, Rng& rng);

struct ExecutorOptions {
  PhysicsMode physics = PhysicsMode::kHybrid;  // docs/ARCHITECTURE.md, skills
  bool freeze_resting = true;                  // kHybrid: freeze resting bystanders, other arm
  // kHybrid: every dof other than the moving arm's (and a carried part's) slower than this
  // (m/s, rad/s) counts as at rest; the arm within this of its setpoint (rad) may go kinematic
  double rest_speed = 0.005;
  double max_kinematic_entry_error = 0.005;
  // kHybrid: dynamics within this distance (m, at the TCP) of where a motion leaves a released
  // part or meets the part it grasps
  double dynamic_distance = 0.01;
  // kHybrid: a kinematic transit evaluates kinematics and contacts every this many s of the
  // trajectory (rounded to timesteps; at max_velocity 0.01 rad per joint, the planner's own
  // state-check resolution), not every timestep; a stride that would end within
  // dynamic_distance is one timestep
  double kinematic_stride_time = 0.01;
  double max_velocity = 1.0;       // rad/s (per joint at most force_margin x force / damping)
  double force_margin = 0.8;       // share of an actuator's force limit a cruise may use
  double max_acceleration = 1.5;   // rad/s^2
  double retreat_distance = 0.10;  // m, back along the approach axis after opening
  double lift_distance = 0.24;     // m, tool lift: the bit clears the neighbouring handles
  double open_time = 0.3;          // s of simulation per gripper opening, at most
  double close_time = 0.5;         // s per gripper closing, at most
  double settle_time = 0.1;        // s after each tracked motion, at most
  // a gripper phase or a settle ends early once the fingers (the arm joints) have moved slower
  // than these speeds for still_time: a controller waiting for "motion done", not a timer
  double finger_still_speed = 0.002;  // m/s per finger joint
  double arm_still_speed = 0.01;      // rad/s per arm joint
  double still_time = 0.03;           // s
  double closed_ctrl = 0.14;          // gripper command closed (m of closure)
  double open_ctrl = 0.0;
  double contact_tolerance = 0.0001;  // m of penetration below which a contact is a touch
  double knock_distance = 0.01;       // m a bystander may move before it counts as knocked
  double carry_padding = 0.01;        // m of planning padding while a tool is carried
  // planned motions pass through their waypoints without stopping (plan::BlendThrough) where
  // the blended curve is collision-free; a blend spans at most this share of a segment
  bool blend_waypoints = true;
  double max_blend_fraction = 0.5;
  double blend_check_step = 0.01;  // s between the collision checks along a corner blend
  // tools: the top-down grasp of a driver handle, tilted about the closing axis by 0, +-step,
  // +-2 step, ... (the hand leans towards the robot for the far slots) until IK solves
  double tool_grasp_height = 0.17;         // m, TCP above the driver's origin when held
  double tool_tilt_step_deg = 15.0;        // deg
  int tool_tilt_steps = 3;                 // tilts on each side of top-down (3: up to 45 deg)
  double tool_approach_distance = 0.10;    // m above the grasp before a pick, after a return
  double tool_open_time = 0.1;             // s, at most, to open before a pick
  double tool_missed_extra_offset = 0.03;  // m, kMissedPick on a driver stops this much higher
  // the lift out of the stand goes straight up lift_distance, else shorter by steps of
  // lift_fraction_step of it down to min_lift_fraction where reach ends
  double min_lift_fraction = 0.75;
  double lift_fraction_step = 0.05;
  // the hand-over pose keeps the hand's orientation, pitched towards the worker by 0, step,
  // 2 step, ... up to the maximum where reach needs it
  double handover_pitch_step_deg = 15.0;  // deg
  double handover_max_pitch_deg = 90.0;   // deg
  double slip_extra_time = 0.3;  // s the hand-over's kGraspSlip holds open beyond open_time
  // the return: the driver is released this far above its seated height (it drops in), after
  // a vertical descent with an IK point every descent_ik_step, blended through them when no
  // corner is cut by more than max_descent_corner_cut
  double slot_release_height = 0.003;    // m
  double descent_ik_step = 0.02;         // m
  double max_descent_corner_cut = 1e-3;  // rad
  plan::PlannerOptions planner = DefaultPlanner();
  robot::IkOptions ik;
  std::uint64_t seed = 1;
  static plan::PlannerOptions DefaultPlanner() {
    plan::PlannerOptions o;
    o.time_limit = 30.0;  // safety net only (see plan::PlannerOptions)
    o.max_iterations = 20000;
    return o;
  }
};

struct ExecutionReport {
  std::string skill;       // "regrasp", "pick_tool", "hand_over", "return_tool"
  bool completed = false;  // every phase ran (says nothing about the outcome)
  std::string failure;     // why it stopped early ("planning failed: ...")
  // the same, as a value: kNone when every phase ran (contacts, knocks and the injected fault
  // are their own fields); kOther for a stop none of the other kinds names
  FailureKind failure_kind = FailureKind::kNone;
  FaultKind fault_injected = FaultKind::kNone;   // the injected fault
  int executed_candidate = -1;                   // regrasp: the id actually executed
  int executed_slot = -1;                        // pick tool: the slot actually picked
  std::vector<std::string> unexpected_contacts;  // "LARM_JOINT4_Link vs bench_top", ...
  std::vector<std::string> knocked;              // bystander bodies moved > knock_distance
  std::vector<std::string> notes;                // relaxations applied, for the record
  // MuJoCo's warnings (sim::Sim::TakeWarnings) since the last skill on this Sim, collected when
  // the skill ends: "mjWARN_BADQACC x3 (info 7)", ... Recorded, never judged.
  std::vector<std::string> physics_warnings;
  bool held = false;           // both pads on the part at the end
  double position_error = -1;  // m, final TCP vs target (regrasp)
  double rotation_error = -1;  // rad
  double sim_time = 0;         // s simulated
  int physics_steps = 0;       // MuJoCo dynamics steps
  int kinematic_steps = 0;     // kHybrid: timesteps of kinematic transit (sim_time counts both)
  int kinematic_checks = 0;    // kHybrid: kinematics + contact evaluations of those (strides)
  int transit_handbacks = 0;   // kHybrid: transits handed back to dynamics by a contact
  double plan_time = 0;        // s planning
  double wall_time = 0;        // s
  bool Faulted() const { return !unexpected_contacts.empty() || !knocked.empty(); }
};

class Executor {
 public:
  explicit Executor(const mjModel* m, ExecutorOptions options = {});
  ~Executor();
  Executor(Executor&&) noexcept;
  Executor& operator=(Executor&&) noexcept;

  // Regrasp: open, retreat, plan to the pre-grasp, approach, close, verify the hold, while the
  // other arm keeps holding its piece (its setpoints are left alone).
  ExecutionReport ExecuteRegrasp(sim::Sim& sim, Arm arm, const grasp::GraspCandidate& candidate,
                                 const FaultSpec& fault = {});
  // Tools (the right arm, next to the stand): pick the driver in `slot`, lift it out.
  ExecutionReport PickTool(sim::Sim& sim, int slot, const FaultSpec& fault = {});
  // Carry the held driver to the handover site in front of the worker.
  ExecutionReport HandOver(sim::Sim& sim, const FaultSpec& fault = {});
  // Put the held driver back into `slot`, open, retreat.
  ExecutionReport ReturnTool(sim::Sim& sim, int slot, const FaultSpec& fault = {});

  const robot::ArmModel& arm(Arm a) const { return a == Arm::kLeft ? left_ : right_; }
  const std::vector<grasp::ToolInfo>& tools() const { return tools_; }
  static constexpr Arm kToolArm = Arm::kRight;

 private:
  struct Run;
  const mjModel* m_;
  ExecutorOptions opt_;
  robot::ArmModel left_, right_;
  std::vector<grasp::ToolInfo> tools_;
  std::unique_ptr<ExecutorScratch> scratch_;  // what every skill reuses (IK, planning)
};

// Both pads of `arm`'s gripper touch `body` (MuJoCo contacts of the current data, within 1 mm).
bool PadsHold(const mjModel* m, const mjData* d, const robot::ArmModel& arm, int body);

}  // namespace replanbench::skills
