#include "motion.h"

#include <chrono>
#include <string>

#include "bodies.h"
#include "replanbench/common/check.h"
#include "replanbench/plan/collision_world.h"

namespace replanbench::skills {

using robot::VecX;

MotionPlanner::MotionPlanner(const mjModel* m, const robot::ArmModel& arm,
                             const ExecutorOptions& opt, ExecutorScratch& scratch, const VecX& vmax,
                             const VecX& amax, ExecutionReport& rep)
    : m_(m), arm_(arm), opt_(opt), scratch_(scratch), vmax_(vmax), amax_(amax), rep_(rep) {}

Result<robot::IkSolution> MotionPlanner::Ik(const mjData* d, const Pose& X, const VecX& seed,
                                            Rng& rng) {
  robot::Kinematics& kin = scratch_.Kin(scratch_.ik, m_, arm_);
  kin.SetBaseQpos(d->qpos);
  return robot::SolveIk(kin, X, seed, rng, opt_.ik);
}

Result<Motion> MotionPlanner::Plan(const mjData* d, int attached, const VecX& setpoint,
                                   const std::vector<VecX>& goals, std::uint64_t call_seed,
                                   const std::vector<VecX>& before, const std::vector<VecX>& after,
                                   bool blend) {
  const VecX start = before.empty() ? setpoint : before.back();
  auto path = PlanToFirstValid(d, attached, goals, call_seed, start);
  if (!path) return tl::unexpected(path.error());
  Motion motion;
  motion.path = *path;
  std::vector<VecX> chain(before.begin(), before.end());
  if (!chain.empty()) chain.pop_back();  // == the path's first waypoint
  for (const VecX& q : path->waypoints) chain.push_back(q);
  for (const VecX& q : after) chain.push_back(q);
  if (blend && opt_.blend_waypoints && chain.size() > 2) {
    auto blended = std::make_unique<plan::BlendedTrajectory>(
        plan::BlendThrough(chain, vmax_, amax_, opt_.max_blend_fraction));
    // only the corner blends leave the polyline (elsewhere the curve is the straight segments
    // the arm would follow when stopping at each waypoint): check those at 10 ms
    bool valid = true;
    for (std::size_t k = 1; valid && k + 1 < blended->blend.size(); ++k) {
      const double half = 0.5 * blended->blend[k];
      for (double t = blended->tau[k] - half; valid && t <= blended->tau[k] + half;
           t += opt_.blend_check_step) {
        valid = planner_->IsValid(blended->Position(t));
      }
    }
    if (valid) {
      motion.trajectory = std::move(blended);
      motion.blended = true;
    } else {
      rep_.notes.push_back("the blended motion would collide: it stops at each waypoint");
    }
  }
  if (!motion.trajectory) {
    motion.trajectory =
        std::make_unique<plan::TimedTrajectory>(plan::TimeParameterize(chain, vmax_, amax_));
  }
  return motion;
}

// Plans from `start` to the first collision-free configuration of `goals` against the state
// `d`. The planner and its world stay (planner_) until the next plan.
Result<plan::JointPath> MotionPlanner::PlanToFirstValid(const mjData* d, int attached,
                                                        const std::vector<VecX>& goals,
                                                        std::uint64_t call_seed,
                                                        const VecX& start) {
  RB_CHECK(!goals.empty());
  const auto t0 = std::chrono::steady_clock::now();
  // a carried tool swings with the tracking lag (about 0.05 rad at 1 rad/s): more clearance
  planner_.reset();
  plan::CollisionWorld& world =
      scratch_.World(m_, attached >= 0 ? opt_.carry_padding : plan::kPlanningPadding);
  std::vector<double> q(d->qpos, d->qpos + m_->nq);
  arm_.Set(start, q.data());
  world.SetQpos(q.data());
  std::vector<int> extra;
  if (attached >= 0) {
    world.Attach(attached, GripperBase(m_, arm_));
    extra.push_back(attached);
  }
  // the carried part may touch its own gripper; the part about to be grasped may not: only
  // the approach and the closing touch it (a released standing piece tips over when a
  // transfer brushes it)
  const int tb = attached;
  const std::vector<int> grip = arm_.gripper_bodies();
  auto allowed = [tb, grip](int b1, int b2) {
    return tb >= 0 && ((b1 == tb && Contains(grip, b2)) || (b2 == tb && Contains(grip, b1)));
  };
  planner_ = std::make_unique<plan::JointPlanner>(
      &world, arm_, plan::ArmPlanningPairs(&world, arm_, extra, allowed, plan::HomeQpos(m_)));
  plan::JointPlanner& planner = *planner_;
  // a start state that already violates robot-robot clearance (MuJoCo does not collide the
  // robot with itself, so a keyframe can) may keep those contacts for this motion
  const plan::BodyPairFilter robot_pair = plan::RobotBodyPairs(m_, arm_);
  if (!planner.IsValid(start)) {
    const int n = planner.AllowCollisionsAt(start, robot_pair);
    if (n > 0)
      rep_.notes.push_back("start-state robot self-contacts allowed: " + std::to_string(n) +
                           " pairs");
  }
  VecX goal = goals.front();
  for (const VecX& g : goals) {
    if (planner.IsValid(g)) {
      goal = g;
      break;
    }
  }
  auto path = planner.Plan(start, goal, opt_.planner, call_seed);
  rep_.plan_time += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!path && path.error().code == ErrorCode::kTimeout) {
    // the wall-clock safety net: an infrastructure error, never an execution outcome
    throw SimError(rep_.skill + ": the planner hit its wall-clock safety net (" +
                   std::to_string(opt_.planner.time_limit) + " s) before its iteration budget");
  }
  return path;
}

}  // namespace replanbench::skills
