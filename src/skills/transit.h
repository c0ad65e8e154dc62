// kHybrid's kinematic transit of one tracked motion and the freeze of resting bystanders
// (docs/ARCHITECTURE.md, skills: physics modes). Units: m, rad, s. Not thread-safe: one per
// tracked motion, on the Sim it was made for; the model is only read.
#pragma once

#include <vector>

#include "replanbench/robot/arm.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"

namespace replanbench::skills {

// Which part of a tracked motion may play kinematically: all of it, except within
// ExecutorOptions::dynamic_distance (at the TCP) of its start where it leaves a part it released
// and of its end where it meets the part it grasps.
struct Transit {
  bool enabled = false;
  bool part_at_start = false;  // a regrasp's retreat from the released piece
  bool part_at_end = false;    // the approach of a regrasp or a pick
};

// The kinematic transit of one motion of `arm`, ending at q_end, carrying body `attached` (-1:
// none). Enter and Stride set the Sim's qpos and qvel; a stride that ends in a contact is
// rolled back.
class KinematicTransit {
 public:
  // `kin`: scratch kinematics of `arm` (its base qpos is taken from the Sim here and on Enter).
  KinematicTransit(sim::Sim& sim, const robot::ArmModel& arm, robot::Kinematics& kin, int attached,
                   const ExecutorOptions& opt, Transit zones, const robot::VecX& q_end);

  // p_W (the TCP) lies outside the dynamic zones at the motion's ends.
  bool Clear(const Vec3& p_W) const;
  // The same for the TCP at arm configuration q.
  bool ClearAt(const robot::VecX& q);
  bool active() const { return active_; }
  // Whether the transit may go kinematic from the current (dynamic) state, the arm's setpoint
  // `setpoint`: nothing moving touches anything, every other dof rests, the arm tracks within
  // max_kinematic_entry_error. If so, holds every other dof still and records the carried
  // part's grip (active from then on).
  bool Enter(const robot::VecX& setpoint);
  // One kinematic stride of `steps` timesteps to (q, qd): false, the state before it restored
  // and inactive, when a moving body touches anything at its end.
  bool Stride(const robot::VecX& q, const robot::VecX& qd, int steps);
  // Back to dynamics (inactive) until the next Enter.
  void Leave() { active_ = false; }

 private:
  bool MovingContact() const;
  sim::Sim& sim_;
  const mjModel* m_;
  const robot::ArmModel& arm_;
  robot::Kinematics& kin_;
  const int attached_;
  const ExecutorOptions& opt_;
  const Transit zones_;
  Vec3 p_start_, p_end_;  // the TCP where the motion starts and ends, W
  bool active_ = false;
  Pose X_TA_;                   // the carried part in the TCP frame, kept while active
  Vec3 p_prev_ = Vec3::Zero();  // the carried part's last pose, for its velocity
  Quat q_prev_ = Quat::Identity();
  // everything but the arm and the carried part held still: their contacts with each other (the
  // resting parts on their supports, the other arm with the part it holds) are not computed
  const mjModel* still_model_ = nullptr;
  std::vector<mjtNum> saved_qpos_, saved_qvel_;
  std::vector<char> moving_;  // per body: the arm's subtree and the carried part
};

// Freezes (sim::Sim::FreezeGroups), until the Sim wakes them, what a skill of `arm` handling
// `touch_body` and `attached` (-1: none) neither moves nor touches through a chain of contacts:
// groups of movable bodies joined by the kinematic tree and by contacts, each frozen when every
// one of its dofs is slower than rest_speed.
void FreezeBystanders(sim::Sim& sim, const robot::ArmModel& arm, int touch_body, int attached,
                      double rest_speed);

}  // namespace replanbench::skills
