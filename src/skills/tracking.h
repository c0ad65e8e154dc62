// The tracking controller of one skill: the arm's position servo (one setpoint per physics step,
// with a velocity feed-forward), gripper phases and settles that end once still, and the contact
// monitor of every step. With transit scratch, kHybrid's transits play kinematically
// (transit.h). Units: rad, rad/s, s. Not thread-safe: one per skill, on one Sim.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "replanbench/plan/planner.h"
#include "replanbench/plan/trajectory.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"
#include "scratch.h"
#include "transit.h"

namespace replanbench::skills {

// The parts a skill handles (body ids, -1: none).
struct HandledParts {
  int touch_body = -1;  // the part the gripper may touch
  int attached = -1;    // the part carried (moves with the gripper in planning and transit)
};

class Tracker {
 public:
  // Reads the arm's actuators and its setpoint from the Sim; counts steps and time into `rep`.
  // `transit`: the scratch whose transit kinematics kHybrid uses, null for kFull.
  Tracker(sim::Sim& sim, const robot::ArmModel& arm, const ExecutorOptions& opt,
          const HandledParts& parts, ExecutionReport& rep, ExecutorScratch* transit);

  robot::VecX Q() const { return arm_.Get(sim_.data()->qpos); }
  Pose Tcp() const;
  // The last arm setpoint (rad).
  const robot::VecX& commanded() const { return commanded_; }
  // Per-joint limits (rad/s, rad/s^2): the options', the velocity capped where the actuator's
  // force limit cannot overcome the joint damping (v <= force_margin x forcerange / damping).
  const robot::VecX& vmax() const { return vmax_; }
  const robot::VecX& amax() const { return amax_; }

  // One physics step, monitored.
  void StepOnce();
  // Steps for `seconds` (rounded up to timesteps).
  void Hold(double seconds);
  // Steps for at most `seconds`, ending once every dof in `dofs` has been slower than `speed`
  // for opt.still_time.
  void HoldUntilStill(double seconds, const std::vector<int>& dofs, double speed);
  // Tracks the trajectory; stop_time < 0 runs it to the end. Then settles. Within `transit`
  // kHybrid follows it kinematically.
  void Track(const plan::Trajectory& tr, double stop_time = -1, Transit transit = {});
  // A straight joint-space move from the setpoint to `goal`, stopping at both ends.
  void MoveStraight(const robot::VecX& goal);
  // Commands the gripper for at most `seconds`; until_still ends the phase once the fingers
  // stop (open against the stop, or closed on the part). A fault that must let a part fall
  // holds the whole time.
  void Gripper(double ctrl, double seconds, bool until_still = true);

  // The unexpected contacts seen so far, "geomA vs geomB", sorted: a contact of the arm
  // (penetration over contact_tolerance) with anything but the handled parts at its gripper.
  std::vector<std::string> Contacts() const { return {contacts_.begin(), contacts_.end()}; }

 private:
  void CheckContacts();
  sim::Sim& sim_;
  const mjModel* m_;
  const robot::ArmModel& arm_;
  const ExecutorOptions& opt_;
  const HandledParts& parts_;
  ExecutionReport& rep_;
  ExecutorScratch* transit_scratch_;
  std::vector<int> act_;  // arm actuators, by joint order
  int grip_act_ = -1;
  std::vector<int> finger_dofs_;
  robot::VecX commanded_;
  robot::VecX vmax_, amax_, feedforward_;  // rad/s, rad/s^2, s (velocity feed-forward gain)
  std::set<std::string> contacts_;
};

}  // namespace replanbench::skills
