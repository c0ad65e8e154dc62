#include "replanbench/plan/planner.h"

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

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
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

constexpr auto kPlanStatusNames =
    std::to_array<EnumName<PlanStatus>>({{PlanStatus::kExact, "exact_solution"},
                                         {PlanStatus::kApproximate, "approximate_solution"},
                                         {PlanStatus::kTimeout, "timeout"},
                                         {PlanStatus::kInvalidStart, "invalid_start"},
                                         {PlanStatus::kInvalidGoal, "invalid_goal"},
                                         {PlanStatus::kUnrecognizedGoal, "unrecognized_goal_type"},
                                         {PlanStatus::kCrash, "crash"},
                                         {PlanStatus::kAbort, "abort"},
                                         {PlanStatus::kUnknown, "unknown"}});
static_assert(CoversEnum(kPlanStatusNames));

const char* PlanStatusName(PlanStatus s) { return NameOf(kPlanStatusNames, s, "unknown"); }

PlanStatus MapOmplStatus(int t) {
  switch (static_cast<ob::PlannerStatus::StatusType>(t)) {
    case ob::PlannerStatus::EXACT_SOLUTION:
      return PlanStatus::kExact;
    case ob::PlannerStatus::APPROXIMATE_SOLUTION:
      return PlanStatus::kApproximate;
    case ob::PlannerStatus::TIMEOUT:
      return PlanStatus::kTimeout;
    case ob::PlannerStatus::INVALID_START:
      return PlanStatus::kInvalidStart;
    case ob::PlannerStatus::INVALID_GOAL:
      return PlanStatus::kInvalidGoal;
    case ob::PlannerStatus::UNRECOGNIZED_GOAL_TYPE:
      return PlanStatus::kUnrecognizedGoal;
    case ob::PlannerStatus::CRASH:
      return PlanStatus::kCrash;
    case ob::PlannerStatus::ABORT:
      return PlanStatus::kAbort;
    default:
      return PlanStatus::kUnknown;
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

int JointPlanner::AllowCollisionsAt(const VecX& q, const BodyPairFilter& which) {
  world_->SetJoints(arm_.qpos_adr(), q);
  const mjModel* m = world_->model();
  PairList kept;
  int removed = 0;
  for (const auto& pr : pairs_.pairs) {
    PairList one{{pr}};
    if (which(m->geom_bodyid[pr.first], m->geom_bodyid[pr.second]) && world_->InCollision(one)) {
      ++removed;
      continue;
    }
    kept.pairs.push_back(pr);
  }
  pairs_ = std::move(kept);
  return removed;
}

std::string JointPlanner::DescribeCollisions(const VecX& q) {
  world_->SetJoints(arm_.qpos_adr(), q);
  std::vector<GeomContact> hits;
  world_->InCollision(pairs_, &hits);
  const mjModel* m = world_->model();
  auto label = [m](int g) {
    const char* n = mj_id2name(m, mjOBJ_GEOM, g);
    const char* b = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]);
    return std::string(n ? n : (b ? b : "?"));
  };
  std::string out;
  for (std::size_t i = 0; i < hits.size() && i < 4; ++i) {
    out += (i ? ", " : "") + label(hits[i].geom1) + " vs " + label(hits[i].geom2);
  }
  return out;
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
  if (!IsValid(start)) {
    return fail(PlanStatus::kInvalidStart, ErrorCode::kNoSolution,
                arm_.WithinLimits(start) ? "start collides: " + DescribeCollisions(start)
                                         : "start outside the joint limits");
  }
  if (!IsValid(goal)) {
    return fail(PlanStatus::kInvalidGoal, ErrorCode::kNoSolution,
                arm_.WithinLimits(goal) ? "goal collides: " + DescribeCollisions(goal)
                                        : "goal outside the joint limits");
  }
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
  const PlanStatus status =
      MapOmplStatus(static_cast<int>(result.operator ob::PlannerStatus::StatusType()));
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

}  // namespace replanbench::plan
