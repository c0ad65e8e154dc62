// Planned motions of one skill: IK against the current state, RRT-Connect to the first valid
// goal, and the trajectory through the path, blended where the blends are collision-free.
// Units: rad, rad/s, s. Not thread-safe: one per skill. Errors: IK and planning failures are
// Results; the planner's wall-clock safety net is a SimError.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "replanbench/common/rng.h"
#include "replanbench/plan/planner.h"
#include "replanbench/plan/trajectory.h"
#include "replanbench/skills/executor.h"
#include "scratch.h"

namespace replanbench::skills {

// A planned motion: the path, and the trajectory to track for it (and for the straight
// segments joined to it).
struct Motion {
  plan::JointPath path;
  std::unique_ptr<plan::Trajectory> trajectory;
  bool blended = false;  // through the waypoints without stopping (plan::BlendThrough)
};

class MotionPlanner {
 public:
  // vmax, amax: the trajectories' per-joint limits (rad/s, rad/s^2). Planning time and notes go
  // into `rep`.
  MotionPlanner(const mjModel* m, const robot::ArmModel& arm, const ExecutorOptions& opt,
                ExecutorScratch& scratch, const robot::VecX& vmax, const robot::VecX& amax,
                ExecutionReport& rep);

  // IK of the TCP at X_W from `seed`, the rest of the robot as in `d` (one scratch mjData per
  // arm).
  Result<robot::IkSolution> Ik(const mjData* d, const Pose& X_W, const robot::VecX& seed, Rng& rng);

  // Plans, against the state `d` carrying `attached` (-1: none), from the last of `before`
  // (else `setpoint`) to the first valid goal, then makes the trajectory through `before` + the
  // path + `after` (`after` starts where the path ends): a retreat before a transfer, an
  // approach after it. Blended (blend and ExecutorOptions::blend_waypoints) when every
  // blend_check_step sample of each corner blend passes the plan's collision checks, else
  // stopping at each waypoint (a note says so).
  Result<Motion> Plan(const mjData* d, int attached, const robot::VecX& setpoint,
                      const std::vector<robot::VecX>& goals, std::uint64_t call_seed,
                      const std::vector<robot::VecX>& before, const std::vector<robot::VecX>& after,
                      bool blend);

 private:
  Result<plan::JointPath> PlanToFirstValid(const mjData* d, int attached,
                                           const std::vector<robot::VecX>& goals,
                                           std::uint64_t call_seed, const robot::VecX& start);
  const mjModel* m_;
  const robot::ArmModel& arm_;
  const ExecutorOptions& opt_;
  ExecutorScratch& scratch_;
  const robot::VecX& vmax_;
  const robot::VecX& amax_;
  ExecutionReport& rep_;
  // the last plan's planner (it points into one of the scratch worlds), kept until the next
  std::unique_ptr<plan::JointPlanner> planner_;
};

}  // namespace replanbench::skills
