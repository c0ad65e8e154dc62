#include "replanbench/plan/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/terminationconditions/IterationTerminationCondition.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "replanbench/common/check.h"
#include "replanbench/common/rng.h"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace replanbench::plan {

namespace {

constexpr std::uint_fast32_t kOmplProcessSeed = 20240611;

std::uint_fast32_t Seed32(std::uint64_t seed, std::uint64_t call, const char* stream) {
  // OMPL's local seeds are 32-bit; zero is avoided (some generators treat it specially)
  const auto s = static_cast<std::uint_fast32_t>(DeriveSeed(seed, call, stream) & 0xffffffffu);
  return s == 0 ? 1 : s;
}

// A uniform sampler whose RNG is seeded per planning call.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed)
      : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

class SeededRRTConnect : public og::RRTConnect {
 public:
  SeededRRTConnect(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed)
      : og::RRTConnect(si) {
    rng_.setLocalSeed(seed);
  }
};

class SeededSimplifier : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed)
      : og::PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

}  // namespace

void InitOmpl() {
  static std::once_flag once;
  std::call_once(once, [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(kOmplProcessSeed);
  });
}

const char* PlanStatusName(PlanStatus s) {
  switch (s) {
    case PlanStatus::kExact: return "exact_solution";
    case PlanStatus::kApproximate: return "approximate_solution";
    case PlanStatus::kTimeout: return "timeout";
    case PlanStatus::kInvalidStart: return "invalid_start";
    case PlanStatus::kInvalidGoal: return "invalid_goal";
    case PlanStatus::kUnrecognizedGoal: return "unrecognized_goal_type";
    case PlanStatus::kCrash: return "crash";
    case PlanStatus::kAbort: return "abort";
    case PlanStatus::kUnknown: return "unknown";
  }
  return "unknown";
}

PlanStatus MapOmplStatus(int t) {
  switch (static_cast<ob::PlannerStatus::StatusType>(t)) {
    case ob::PlannerStatus::EXACT_SOLUTION: return PlanStatus::kExact;
    case ob::PlannerStatus::APPROXIMATE_SOLUTION: return PlanStatus::kApproximate;
    case ob::PlannerStatus::TIMEOUT: return PlanStatus::kTimeout;
    case ob::PlannerStatus::INVALID_START: return PlanStatus::kInvalidStart;
    case ob::PlannerStatus::INVALID_GOAL: return PlanStatus::kInvalidGoal;
    case ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE: return PlanStatus::kUnrecognizedGoal;
    case ob::PlannerStatus::CRASH: return PlanStatus::kCrash;
    case ob::PlannerStatus::ABORT: return PlanStatus::kAbort;
    default: return PlanStatus::kUnknown;
  }
}

double JointPath::Length() const {
  double L = 0.0;
  for (std::size_t i = 1; i < waypoints.size(); ++i) L += (waypoints[i] - waypoints[i - 1]).norm();
  return L;
}

JointPlanner::JointPlanner(CollisionWorld* world, const robot::ArmModel& arm, PairList pairs)
    : world_(world), arm_(arm), pairs_(std::move(pairs)) {
  RB_CHECK(world_ != nullptr);
  InitOmpl();
}

bool JointPlanner::IsValid(const VecX& q) {
  ++checks_;
  if (!arm_.WithinLimits(q, 1e-9)) return false;
  world_->SetJoints(arm_.qpos_adr(), q);
  return !world_->InCollision(pairs_);
}

double JointPlanner::SegmentStep(const PlannerOptions& options) const {
  return options.resolution * (arm_.upper() - arm_.lower()).norm();
}

bool JointPlanner::SegmentValid(const VecX& a, const VecX& b, double step) {
  const double d = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(d / step)));
  for (int i = 0; i <= n; ++i) {
    if (!IsValid(a + (b - a) * (static_cast<double>(i) / n))) return false;
  }
  return true;
}

Result<JointPath> JointPlanner::Plan(const VecX& start, const VecX& goal,
                                     const PlannerOptions& options, std::uint64_t call_seed,
                                     PlanStatus* status_out) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto fail = [&](PlanStatus s, ErrorCode code, const std::string& why) -> Result<JointPath> {
    if (status_out) *status_out = s;
    return MakeError(code, std::string("plan: ") + PlanStatusName(s) + ": " + why);
  };
  const int n = arm_.dof();
  RB_CHECK(start.size() == n && goal.size() == n);
  // early exits: invalid ends cost one check each, a free straight segment skips the search
  if (!IsValid(start)) return fail(PlanStatus::kInvalidStart, ErrorCode::kNoSolution, "start");
  if (!IsValid(goal)) return fail(PlanStatus::kInvalidGoal, ErrorCode::kNoSolution, "goal");
  const double step = SegmentStep(options);
  if (SegmentValid(start, goal, step)) {
    if (status_out) *status_out = PlanStatus::kExact;
    return JointPath{{start, goal}, elapsed(), true};
  }

  auto space = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int i = 0; i < n; ++i) {
    bounds.setLow(i, arm_.lower()[i]);
    bounds.setHigh(i, arm_.upper()[i]);
  }
  space->setBounds(bounds);
  const auto sampler_seed = Seed32(options.seed, call_seed, "plan.sampler");
  space->setStateSamplerAllocator([sampler_seed](const ob::StateSpace* s) {
    return std::make_shared<SeededSampler>(s, sampler_seed);
  });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([this, n](const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    VecX q(n);
    for (int i = 0; i < n; ++i) q[i] = v->values[i];
    return IsValid(q);
  });
  si->setStateValidityCheckingResolution(options.resolution);
  si->setup();

  ob::ScopedState<ob::RealVectorStateSpace> s0(space), s1(space);
  for (int i = 0; i < n; ++i) {
    s0[i] = start[i];
    s1[i] = goal[i];
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(s0, s1);

  auto planner =
      std::make_shared<SeededRRTConnect>(si, Seed32(options.seed, call_seed, "plan.rrt"));
  planner->setNearestNeighbors<ompl::NearestNeighborsLinear>();
  planner->setRange(options.range_fraction * space->getMaximumExtent());
  planner->setProblemDefinition(pdef);
  planner->setup();

  ob::IterationTerminationCondition iterations(static_cast<unsigned>(options.max_iterations));
  const auto ptc = ob::plannerOrTerminationCondition(
      ob::timedPlannerTerminationCondition(options.time_limit), iterations);
  const ob::PlannerStatus result = planner->solve(ptc);
  const PlanStatus status = MapOmplStatus(static_cast<int>(result.operator ob::PlannerStatus::StatusType()));
  if (status != PlanStatus::kExact) {
    const bool wall = elapsed() >= options.time_limit;
    return fail(status, wall ? ErrorCode::kTimeout : ErrorCode::kNoSolution,
                wall ? "wall-clock limit reached" : "no exact solution within the budget");
  }
  auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
  if (options.simplify) {
    SeededSimplifier simplifier(si, Seed32(options.seed, call_seed, "plan.simplify"));
    simplifier.simplifyMax(*path);
  }
  JointPath out;
  for (std::size_t k = 0; k < path->getStateCount(); ++k) {
    const auto* v = path->getState(k)->as<ob::RealVectorStateSpace::StateType>();
    VecX q(n);
    for (int i = 0; i < n; ++i) q[i] = v->values[i];
    out.waypoints.push_back(q);
  }
  // the simplifier keeps the ends; pin them exactly
  out.waypoints.front() = start;
  out.waypoints.back() = goal;
  // re-check every segment at the planner's resolution (the simplifier's own checks use it too)
  for (std::size_t k = 1; k < out.waypoints.size(); ++k) {
    if (!SegmentValid(out.waypoints[k - 1], out.waypoints[k], step)) {
      return fail(PlanStatus::kAbort, ErrorCode::kInternal, "simplified path failed re-check");
    }
  }
  out.planning_time = elapsed();
  if (status_out) *status_out = PlanStatus::kExact;
  return out;
}

// trapezoidal profile of one segment: duration for distance D (the largest joint delta)
namespace {

double SegmentDuration(double D, double v, double a) {
  if (D <= 0.0) return 0.0;
  if (D >= v * v / a) return D / v + v / a;
  return 2.0 * std::sqrt(D / a);
}

// normalised progress s in [0, 1] and ds/dt at time t in a segment of duration T, distance D
void Profile(double t, double T, double D, double v, double a, double* s, double* sd) {
  if (D <= 0.0 || T <= 0.0) {
    *s = 1.0;
    *sd = 0.0;
    return;
  }
  double vp = v;  // peak velocity
  double ta = v / a;
  if (D < v * v / a) {
    ta = T / 2.0;
    vp = a * ta;
  }
  double x, xd;
  if (t < ta) {
    x = 0.5 * a * t * t;
    xd = a * t;
  } else if (t < T - ta) {
    x = 0.5 * a * ta * ta + vp * (t - ta);
    xd = vp;
  } else {
    const double r = T - t;
    x = D - 0.5 * a * r * r;
    xd = a * r;
  }
  *s = std::clamp(x / D, 0.0, 1.0);
  *sd = xd / D;
}

}  // namespace

TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, double v, double a) {
  TimedTrajectory traj;
  traj.max_velocity = v;
  traj.max_acceleration = a;
  traj.waypoints = waypoints;
  traj.times.push_back(0.0);
  for (std::size_t k = 1; k < waypoints.size(); ++k) {
    const double D = (waypoints[k] - waypoints[k - 1]).cwiseAbs().maxCoeff();
    traj.times.push_back(traj.times.back() + SegmentDuration(D, v, a));
  }
  return traj;
}

namespace {

std::size_t SegmentAt(const TimedTrajectory& tr, double t) {
  std::size_t k = 1;
  while (k + 1 < tr.times.size() && t > tr.times[k]) ++k;
  return k;
}

}  // namespace

VecX TimedTrajectory::Position(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0) return waypoints.front();
  if (t >= Duration()) return waypoints.back();
  const std::size_t k = SegmentAt(*this, t);
  const VecX& q0 = waypoints[k - 1];
  const VecX& q1 = waypoints[k];
  const double D = (q1 - q0).cwiseAbs().maxCoeff();
  double s, sd;
  Profile(t - times[k - 1], times[k] - times[k - 1], D, max_velocity, max_acceleration, &s, &sd);
  return q0 + s * (q1 - q0);
}

VecX TimedTrajectory::Velocity(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0 || t >= Duration()) {
    return VecX::Zero(waypoints.front().size());
  }
  const std::size_t k = SegmentAt(*this, t);
  const VecX& q0 = waypoints[k - 1];
  const VecX& q1 = waypoints[k];
  const double D = (q1 - q0).cwiseAbs().maxCoeff();
  double s, sd;
  Profile(t - times[k - 1], times[k] - times[k - 1], D, max_velocity, max_acceleration, &s, &sd);
  return sd * (q1 - q0);
}

}  // namespace replanbench::plan
