// Joint-space motion planning for one arm: OMPL RRT-Connect against a CollisionWorld, with
// MoveIt-like defaults, explicit PlannerStatus mapping, deterministic simplification, and
// feasibility checks over candidate goals best-first with early exits.
//
// Determinism: OMPL 1.5.2 seeds every RNG it creates from one process-wide generator, so the
// plans of a process would depend on how many planners ran before. Every Plan() call therefore
// builds a fresh state space, planner and simplifier and seeds each RNG they use with
// setLocalSeed(DeriveSeed(options.seed, call_seed, ...)): the state sampler (a RealVector
// sampler whose RNG is re-seeded), RRT-Connect's own RNG and the path simplifier's RNG; the
// nearest-neighbour structure is the deterministic linear one (trees stay small). The same
// (seed, start, goal, world) gives the same path, as long as the iteration budget and not the
// wall-clock limit ends the search (the default budgets are set so).
//
// Not thread-safe: one JointPlanner per thread (it uses its CollisionWorld).
//
// Units: rad, rad/s, rad/s^2, s. Errors: Plan returns a Result: kNoSolution (invalid start or
// goal, approximate solution, no path within the iteration budget), kTimeout when the wall-clock
// safety net ended it (callers turn that into a SimError); trajectory helpers RB_CHECK their
// inputs (at least one waypoint, a blend fraction in (0, 1]).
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

// A joint trajectory over [0, Duration()]: position and velocity at time t (clamped).
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double Duration() const = 0;
  virtual VecX Position(double t) const = 0;
  virtual VecX Velocity(double t) const = 0;
};

// A time-parameterised joint trajectory. Each path segment gets a synchronised trapezoidal
// profile in its path parameter that starts and ends at rest, within every joint's velocity and
// acceleration limit (a simple, conservative parameterisation: the arm stops at each waypoint).
struct TimedTrajectory : Trajectory {
  std::vector<VecX> waypoints;
  std::vector<double> times;    // arrival time of each waypoint, s; times[0] = 0
  std::vector<double> sd_max;   // per segment: peak ds/dt of the path parameter s in [0, 1]
  std::vector<double> sdd_max;  // per segment: ds/dt^2 limit
  double Duration() const override { return times.empty() ? 0.0 : times.back(); }
  VecX Position(double t) const override;
  VecX Velocity(double t) const override;
};

// Linear segments with parabolic blends through the interior waypoints (LSPB): each segment is
// crossed at constant velocity within every joint's limit, and at each interior waypoint the
// velocity changes over a blend at the acceleration limit, so the arm does not stop there; it
// starts and ends at rest on the first and last waypoint. A blend cuts its waypoint's corner
// (the curve stays within the triangle of the two half-segments, at most |dv| t_b / 8 from the
// waypoint) and spans at most `max_blend_fraction` of each adjacent segment, so the end segments'
// first and last parts are followed exactly (a grasp's retreat and approach stay straight there).
// Segments are slowed where blends would overlap. The caller checks the curve for collisions.
struct BlendedTrajectory : Trajectory {
  std::vector<VecX> waypoints;  // q_0 .. q_n
  std::vector<double> tau;      // when the segment lines meet at each waypoint, s
  std::vector<VecX> velocity;   // n + 2: rest, each segment's velocity, rest
  std::vector<double> blend;    // n + 1: blend duration at each waypoint, s
  double Duration() const override { return tau.empty() ? 0.0 : tau.back() + 0.5 * blend.back(); }
  VecX Position(double t) const override;
  VecX Velocity(double t) const override;
  // Bound on how far the curve passes from interior waypoint k (per joint, rad): |dv| t_b / 8.
  double CornerCut(std::size_t k) const {
    return (velocity[k + 1] - velocity[k]).cwiseAbs().maxCoeff() * blend[k] / 8.0;
  }
};

BlendedTrajectory BlendThrough(const std::vector<VecX>& waypoints, const VecX& max_velocity,
                               const VecX& max_acceleration, double max_blend_fraction = 0.5);

// Scalar limits for every joint (rad/s, rad/s^2).
TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, double max_velocity = 1.0,
                                 double max_acceleration = 1.5);
// Per-joint limits.
TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, const VecX& max_velocity,
                                 const VecX& max_acceleration);

}  // namespace replanbench::plan
