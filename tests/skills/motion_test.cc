#include "motion.h"

#include <gtest/gtest.h>

#include "replanbench/grasp/candidates.h"
#include "replanbench/sim/frames.h"
#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using testing::Cell;

struct MotionRig {
  const mjModel* m = Cell()->model();
  sim::Sim sim{Cell()};
  ExecutorOptions opt;
  robot::ArmModel arm = robot::ArmModel::Create(m, robot::NextageArmSpec(Arm::kLeft), "model");
  ExecutorScratch scratch;
  ExecutionReport rep;
  robot::VecX vmax = robot::VecX::Constant(arm.dof(), 1.0);
  robot::VecX amax = robot::VecX::Constant(arm.dof(), 1.5);
  grasp::CandidateSet set;
  MotionRig() {
    sim.ResetToKeyframe("fixation");
    set = grasp::GenerateCandidates(m, sim.data(), Arm::kLeft, 3);
  }
  robot::VecX Outside() const { return arm.upper() + robot::VecX::Constant(arm.dof(), 0.5); }
};

TEST(MotionPlannerTest, IkReachesTheTcpPoseOfAKnownConfiguration) {
  MotionRig r;
  MotionPlanner p(r.m, r.arm, r.opt, r.scratch, r.vmax, r.amax, r.rep);
  const grasp::GraspCandidate& c = *r.set.Feasible().front();
  Rng rng(3);
  const auto s = p.Ik(r.sim.data(), c.X_WT, r.arm.Get(r.sim.data()->qpos), rng);
  ASSERT_TRUE(s) << s.error().message;
  robot::Kinematics kin(r.m, r.arm);
  kin.SetBaseQpos(r.sim.data()->qpos);
  EXPECT_LE(robot::PositionError(kin.Fk(s->q), c.X_WT), 1e-3);
}

// A regrasp's motion: retreat, the planned transfer to the first valid goal, approach, blended
// through its corners; the same without blending stops at each waypoint.
TEST(MotionPlannerTest, PlansToTheFirstValidGoalThroughTheJoinedSegments) {
  MotionRig r;
  const grasp::GraspCandidate& c = *r.set.Feasible().front();
  const robot::VecX q_now = r.arm.Get(r.sim.data()->qpos);
  for (bool blend : {true, false}) {
    MotionPlanner p(r.m, r.arm, r.opt, r.scratch, r.vmax, r.amax, r.rep);
    const auto motion = p.Plan(r.sim.data(), -1, q_now, {r.Outside(), c.q_pregrasp}, c.id,
                               {q_now, r.set.q_retreat}, {c.q_grasp}, blend);
    ASSERT_TRUE(motion) << motion.error().message;
    EXPECT_EQ(motion->path.waypoints.front(), r.set.q_retreat);
    EXPECT_EQ(motion->path.waypoints.back(), c.q_pregrasp);
    EXPECT_EQ(motion->blended, blend);
    const plan::Trajectory& tr = *motion->trajectory;
    EXPECT_LT((tr.Position(0) - q_now).norm(), 1e-9);
    EXPECT_LT((tr.Position(tr.Duration()) - c.q_grasp).norm(), 1e-9);
    EXPECT_LE(tr.Velocity(0.5 * tr.Duration()).cwiseAbs().maxCoeff(), 1.0 + 1e-9);
  }
  EXPECT_GT(r.rep.plan_time, 0.0);
}

TEST(MotionPlannerTest, NoValidGoalIsANoSolutionNamingIt) {
  MotionRig r;
  MotionPlanner p(r.m, r.arm, r.opt, r.scratch, r.vmax, r.amax, r.rep);
  const auto motion = p.Plan(r.sim.data(), -1, r.set.q_retreat, {r.Outside()}, 0, {}, {}, true);
  ASSERT_FALSE(motion);
  EXPECT_EQ(motion.error().code, ErrorCode::kNoSolution);
  EXPECT_NE(motion.error().message.find("invalid_goal"), std::string::npos)
      << motion.error().message;
}

}  // namespace
}  // namespace replanbench::skills
