// Joint-space motion planning for one arm: OMPL RRT-Connect against a CollisionWorld, explicit
// PlannerStatus mapping, deterministic simplification. Every Plan() seeds its own sampler,
// planner and simplifier, so the same (seed, start, goal, world) gives the same path while the
// iteration budget ends the search (docs/ARCHITECTURE.md, plan). Trajectories: trajectory.h.
//
// Units: rad. Not thread-safe: one JointPlanner per thread (it uses its CollisionWorld).
// Errors: Plan returns a Result: kNoSolution (invalid start or goal, approximate solution, no
// path within the iteration budget), kTimeout when the wall-clock safety net ended it (callers
// turn that into a SimError).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/plan/collision_world.h"
#include "replanbench/robot/arm.h"

namespace replanbench::plan {

using robot::VecX;

// Recommended CollisionWorld padding for planning, m: with resolution 0.001 (about 0.01 rad per
// check on the NEXTAGE arm, under 6 mm of TCP motion) no geom moves through the padding between
// two checks.
inline constexpr double kPlanningPadding = 0.004;

struct PlannerOptions {
  // The iteration budget ends the search; the wall clock is only a safety net (s per Plan()
  // call): hitting it is kTimeout, an infrastructure error, never a planning outcome, so that
  // results depend on seeds and not on the machine's load.
  double time_limit = 30.0;
  int max_iterations = 4000;    // termination-condition evaluations per call
  double range_fraction = 0.2;  // RRT-Connect range = fraction x the space's extent
  double resolution = 0.001;    // state check resolution, fraction of the extent (<= 0.01)
  bool simplify = true;
  std::uint64_t seed = 1;
};

// OMPL's PlannerStatus, mapped explicitly: only kExact is success.
enum class PlanStatus {
  kExact,
  kApproximate,  // OMPL's APPROXIMATE_SOLUTION: not success
  kTimeout,
  kInvalidStart,
  kInvalidGoal,
  kUnrecognizedGoal,
  kCrash,
  kAbort,
  kUnknown,
};
const char* PlanStatusName(PlanStatus s);
// From ompl::base::PlannerStatus::StatusType's integer value.
PlanStatus MapOmplStatus(int ompl_status_type);

struct JointPath {
  std::vector<VecX> waypoints;  // start first, goal last
  double planning_time = 0.0;   // s
  bool straight_line = false;   // the direct segment was valid; RRT-Connect was not run
  double Length() const;        // sum of joint-space Euclidean segment lengths, rad
};

class JointPlanner {
 public:
  // `pairs` are the geom pairs to check for the arm (BuildPairs of its moving bodies).
  JointPlanner(CollisionWorld* world, const robot::ArmModel& arm, PairList pairs);

  // Validity of one arm configuration: within limits and collision-free.
  bool IsValid(const VecX& q);
  // Removes the pairs that collide at q and satisfy `which` (body ids), e.g. robot-robot pairs
  // a keyframe already violates; returns how many were removed.
  int AllowCollisionsAt(const VecX& q, const BodyPairFilter& which);
  // The colliding geom pairs at q, as "geomA vs geomB" labels (diagnostics).
  std::string DescribeCollisions(const VecX& q);
  // Every state along the straight segment at `step` rad (max joint delta) is valid.
  bool SegmentValid(const VecX& a, const VecX& b, double step);
  // Resolution used for segments, rad: options.resolution x the space's extent.
  double SegmentStep(const PlannerOptions& options) const;

  // Plans start -> goal. Tries the straight segment first (early exit), then RRT-Connect.
  // Errors: kNoSolution (invalid start/goal, approximate solution, no path within the budget),
  // kTimeout when the wall clock ended the search. `call_seed` varies the search per call.
  Result<JointPath> Plan(const VecX& start, const VecX& goal, const PlannerOptions& options,
                         std::uint64_t call_seed = 0, PlanStatus* status = nullptr);

  const robot::ArmModel& arm() const { return arm_; }
  CollisionWorld* world() { return world_; }
  const PairList& pairs() const { return pairs_; }
  void set_pairs(PairList pairs) { pairs_ = std::move(pairs); }
  // Number of validity checks since construction (for benchmarks).
  std::uint64_t checks() const { return checks_; }

 private:
  CollisionWorld* world_;
  robot::ArmModel arm_;
  PairList pairs_;
  std::uint64_t checks_ = 0;
};

// Seeds OMPL's process-wide generator once (before any OMPL object exists in this process) and
// silences its console log. Called by JointPlanner's constructor; safe to call again.
void InitOmpl();
}  // namespace replanbench::plan
