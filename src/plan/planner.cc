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
#include <limits>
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

namespace {

// trapezoid in s from 0 to 1: duration for peak rate v and acceleration a
double ProfileDuration(double v, double a) {
  if (v * v / a <= 1.0) return 1.0 / v + v / a;
  return 2.0 * std::sqrt(1.0 / a);
}

// s and ds/dt at time t of a trapezoid of duration T
void Profile(double t, double T, double v, double a, double* s, double* sd) {
  double vp = v, ta = v / a;
  if (v * v / a > 1.0) {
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
    x = 1.0 - 0.5 * a * r * r;
    xd = a * r;
  }
  *s = std::clamp(x, 0.0, 1.0);
  *sd = xd;
}

std::size_t SegmentAt(const TimedTrajectory& tr, double t) {
  std::size_t k = 1;
  while (k + 1 < tr.times.size() && t > tr.times[k]) ++k;
  return k;
}

}  // namespace

TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, double v, double a) {
  RB_CHECK(!waypoints.empty());
  const int n = static_cast<int>(waypoints.front().size());
  return TimeParameterize(waypoints, VecX::Constant(n, v), VecX::Constant(n, a));
}

TimedTrajectory TimeParameterize(const std::vector<VecX>& waypoints, const VecX& vmax,
                                 const VecX& amax) {
  TimedTrajectory traj;
  traj.waypoints = waypoints;
  traj.times.push_back(0.0);
  for (std::size_t k = 1; k < waypoints.size(); ++k) {
    const VecX d = (waypoints[k] - waypoints[k - 1]).cwiseAbs();
    double v = std::numeric_limits<double>::infinity(), a = v;
    for (int j = 0; j < d.size(); ++j) {
      if (d[j] <= 1e-12) continue;
      v = std::min(v, vmax[j] / d[j]);
      a = std::min(a, amax[j] / d[j]);
    }
    double T = 0.0;
    if (std::isinf(v)) {
      v = a = 1.0;
    } else {
      T = ProfileDuration(v, a);
    }
    traj.sd_max.push_back(v);
    traj.sdd_max.push_back(a);
    traj.times.push_back(traj.times.back() + T);
  }
  return traj;
}

VecX TimedTrajectory::Position(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0) return waypoints.front();
  if (t >= Duration()) return waypoints.back();
  const std::size_t k = SegmentAt(*this, t);
  const double T = times[k] - times[k - 1];
  if (T <= 0.0) return waypoints[k];
  double s, sd;
  Profile(t - times[k - 1], T, sd_max[k - 1], sdd_max[k - 1], &s, &sd);
  return waypoints[k - 1] + s * (waypoints[k] - waypoints[k - 1]);
}

VecX TimedTrajectory::Velocity(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0 || t >= Duration()) {
    return VecX::Zero(waypoints.front().size());
  }
  const std::size_t k = SegmentAt(*this, t);
  const double T = times[k] - times[k - 1];
  if (T <= 0.0) return VecX::Zero(waypoints.front().size());
  double s, sd;
  Profile(t - times[k - 1], T, sd_max[k - 1], sdd_max[k - 1], &s, &sd);
  return sd * (waypoints[k] - waypoints[k - 1]);
}

BlendedTrajectory BlendThrough(const std::vector<VecX>& waypoints, const VecX& vmax,
                               const VecX& amax, double max_blend_fraction) {
  RB_CHECK(!waypoints.empty());
  RB_CHECK(max_blend_fraction > 0.0 && max_blend_fraction <= 1.0);
  BlendedTrajectory tr;
  // drop repeated waypoints (a zero-length segment has no direction)
  for (const VecX& q : waypoints) {
    if (tr.waypoints.empty() || (q - tr.waypoints.back()).cwiseAbs().maxCoeff() > 1e-12) {
      tr.waypoints.push_back(q);
    }
  }
  const std::size_t n = tr.waypoints.size() - 1;  // segments
  const int dof = static_cast<int>(tr.waypoints.front().size());
  const VecX rest = VecX::Zero(dof);
  if (n == 0) {
    tr.tau = {0.0};
    tr.velocity = {rest, rest};
    tr.blend = {0.0};
    return tr;
  }
  // segment durations: the slowest joint at its velocity limit, slowed until the blends fit
  std::vector<double> T(n);
  for (std::size_t i = 0; i < n; ++i) {
    const VecX d = (tr.waypoints[i + 1] - tr.waypoints[i]).cwiseAbs();
    T[i] = 1e-9;
    for (int j = 0; j < dof; ++j) T[i] = std::max(T[i], d[j] / vmax[j]);
  }
  auto blend_time = [&](const VecX& dv) {
    double tb = 0.0;
    for (int j = 0; j < dof; ++j) tb = std::max(tb, std::abs(dv[j]) / amax[j]);
    return tb;
  };
  const double f = max_blend_fraction;
  for (int iteration = 0;; ++iteration) {
    tr.velocity.assign(1, rest);
    for (std::size_t i = 0; i < n; ++i) {
      tr.velocity.push_back((tr.waypoints[i + 1] - tr.waypoints[i]) / T[i]);
    }
    tr.velocity.push_back(rest);
    tr.blend.resize(n + 1);
    for (std::size_t k = 0; k <= n; ++k) {
      tr.blend[k] = blend_time(tr.velocity[k + 1] - tr.velocity[k]);
    }
    bool fits = true;
    for (std::size_t i = 0; i < n; ++i) {
      const double b0 = 0.5 * tr.blend[i], b1 = 0.5 * tr.blend[i + 1];
      const bool overlap = b0 + b1 > T[i] * (1 + 1e-9);
      const bool long_in = i > 0 && b0 > f * T[i] * (1 + 1e-9);       // interior blend i
      const bool long_out = i + 1 < n && b1 > f * T[i] * (1 + 1e-9);  // interior blend i+1
      if (overlap || long_in || long_out) {
        T[i] *= 1.01;
        fits = false;
      }
    }
    if (fits) break;
    RB_CHECK_MSG(iteration < 100000, "BlendThrough: the blends do not converge");
  }
  tr.tau.assign(1, 0.5 * tr.blend[0]);
  for (std::size_t i = 0; i < n; ++i) tr.tau.push_back(tr.tau.back() + T[i]);
  return tr;
}

namespace {

// The phase of a blended trajectory at t: inside the blend of waypoint k (blend = true), or on
// the line of segment k (from waypoint k).
struct BlendPhase {
  bool blend = false;
  std::size_t k = 0;
};

BlendPhase PhaseAt(const BlendedTrajectory& tr, double t) {
  const std::size_t n = tr.waypoints.size() - 1;
  for (std::size_t k = 0; k <= n; ++k) {
    if (tr.blend[k] > 0 && std::abs(t - tr.tau[k]) <= 0.5 * tr.blend[k]) return {true, k};
    if (k < n && t < tr.tau[k + 1] - 0.5 * tr.blend[k + 1]) return {false, k};
  }
  return {true, n};
}

}  // namespace

VecX BlendedTrajectory::Position(double t) const {
  RB_CHECK(!waypoints.empty());
  t = std::clamp(t, 0.0, Duration());
  if (waypoints.size() == 1) return waypoints.front();
  const BlendPhase ph = PhaseAt(*this, t);
  const VecX& q = waypoints[ph.k];
  if (!ph.blend) return q + velocity[ph.k + 1] * (t - tau[ph.k]);
  const VecX& v_in = velocity[ph.k];
  const VecX& v_out = velocity[ph.k + 1];
  const double tb = blend[ph.k];
  const double r = t - tau[ph.k] + 0.5 * tb;  // time into the blend
  return q + v_in * (t - tau[ph.k]) + 0.5 * (v_out - v_in) / tb * r * r;
}

VecX BlendedTrajectory::Velocity(double t) const {
  RB_CHECK(!waypoints.empty());
  if (waypoints.size() == 1 || t <= 0.0 || t >= Duration()) {
    return VecX::Zero(waypoints.front().size());
  }
  const BlendPhase ph = PhaseAt(*this, t);
  if (!ph.blend) return velocity[ph.k + 1];
  const VecX& v_in = velocity[ph.k];
  const VecX& v_out = velocity[ph.k + 1];
  const double tb = blend[ph.k];
  return v_in + (v_out - v_in) / tb * (t - tau[ph.k] + 0.5 * tb);
}

}  // namespace replanbench::plan
