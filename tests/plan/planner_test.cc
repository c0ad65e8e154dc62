#include "replanbench/plan/planner.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "../robot/tiny_arm_mjcf.h"

namespace replanbench::plan {
namespace {

class PlannerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    model_ = testing::LoadMjcfString(testing::kTinyArmsMjcf, &error);
    ASSERT_NE(model_, nullptr) << error;
    arm_ = std::make_unique<robot::ArmModel>(
        robot::ArmModel::Create(model_.get(), robot::NextageArmSpec(robot::Arm::kLeft), "tiny"));
    world_ = std::make_unique<CollisionWorld>(model_.get(), kPlanningPadding);
    planner_ = std::make_unique<JointPlanner>(world_.get(), *arm_,
                                              BuildPairs(model_.get(), arm_->subtree_bodies()));
  }
  VecX RandomQ(Rng& rng) const {
    VecX q(arm_->dof());
    for (int i = 0; i < arm_->dof(); ++i) q[i] = rng.Uniform(arm_->lower()[i], arm_->upper()[i]);
    return q;
  }
  // A valid start and goal whose straight segment collides.
  std::pair<VecX, VecX> HardQuery(std::uint64_t seed) {
    Rng rng(seed);
    const double step = planner_->SegmentStep(PlannerOptions{});
    for (int k = 0; k < 10000; ++k) {
      const VecX a = RandomQ(rng), b = RandomQ(rng);
      if (planner_->IsValid(a) && planner_->IsValid(b) && !planner_->SegmentValid(a, b, step)) {
        return {a, b};
      }
    }
    ADD_FAILURE() << "no hard query found";
    return {};
  }
  // Deepest MuJoCo penetration (m, >= 0) among the planner's pairs at arm state q.
  double MujocoPenetration(mjData* d, const VecX& q) {
    std::set<std::pair<int, int>> listed(planner_->pairs().pairs.begin(),
                                         planner_->pairs().pairs.end());
    mju_copy(d->qpos, model_->qpos0, model_->nq);
    arm_->Set(q, d->qpos);
    mj_forward(model_.get(), d);
    double deepest = 0.0;
    for (int c = 0; c < d->ncon; ++c) {
      const auto key = std::minmax(d->contact[c].geom1, d->contact[c].geom2);
      if (listed.count({key.first, key.second})) deepest = std::max(deepest, -d->contact[c].dist);
    }
    return deepest;
  }
  testing::MjModelPtr model_;
  std::unique_ptr<robot::ArmModel> arm_;
  std::unique_ptr<CollisionWorld> world_;
  std::unique_ptr<JointPlanner> planner_;
};

TEST_F(PlannerTest, PlansAreCollisionFreeAtFiveTimesFinerResolutionInMujoco) {
  PlannerOptions opt;
  opt.time_limit = 10.0;
  opt.max_iterations = 20000;
  robot::MjDataPtr d(mj_makeData(model_.get()));
  int solved = 0;
  for (std::uint64_t s = 1; s <= 4; ++s) {
    const auto [start, goal] = HardQuery(100 + s);
    auto path = planner_->Plan(start, goal, opt, s);
    if (!path) continue;
    ++solved;
    EXPECT_FALSE(path->straight_line);
    EXPECT_EQ(path->waypoints.front(), start);
    EXPECT_EQ(path->waypoints.back(), goal);
    const double fine = planner_->SegmentStep(opt) / 5.0;
    for (std::size_t k = 1; k < path->waypoints.size(); ++k) {
      const VecX& a = path->waypoints[k - 1];
      const VecX& b = path->waypoints[k];
      const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / fine)));
      for (int i = 0; i <= n; ++i) {
        const VecX q = a + (b - a) * (double(i) / n);
        ASSERT_LT(MujocoPenetration(d.get(), q), 1e-3) << "query " << s << " segment " << k;
      }
    }
  }
  EXPECT_GE(solved, 3);
}

TEST_F(PlannerTest, SameSeedGivesIdenticalPlans) {
  PlannerOptions opt;
  opt.time_limit = 10.0;
  opt.max_iterations = 20000;
  const auto [start, goal] = HardQuery(7);
  auto p1 = planner_->Plan(start, goal, opt, 3);
  auto p2 = planner_->Plan(start, goal, opt, 3);
  ASSERT_TRUE(p1.has_value()) << p1.error().message;
  ASSERT_TRUE(p2.has_value());
  ASSERT_EQ(p1->waypoints.size(), p2->waypoints.size());
  for (std::size_t k = 0; k < p1->waypoints.size(); ++k) {
    EXPECT_EQ(p1->waypoints[k], p2->waypoints[k]);
  }
}

TEST_F(PlannerTest, InvalidGoalFailsFastWithItsStatus) {
  Rng rng(5);
  VecX start, bad;
  for (int k = 0; k < 10000 && (start.size() == 0 || bad.size() == 0); ++k) {
    const VecX q = RandomQ(rng);
    if (planner_->IsValid(q)) {
      if (start.size() == 0) start = q;
    } else if (bad.size() == 0) {
      bad = q;
    }
  }
  PlanStatus status = PlanStatus::kUnknown;
  auto r = planner_->Plan(start, bad, PlannerOptions{}, 0, &status);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(status, PlanStatus::kInvalidGoal);
  EXPECT_EQ(r.error().code, ErrorCode::kNoSolution);
  r = planner_->Plan(bad, start, PlannerOptions{}, 0, &status);
  EXPECT_EQ(status, PlanStatus::kInvalidStart);
}

TEST(PlanStatusTest, ApproximateIsNotSuccess) {
  EXPECT_EQ(MapOmplStatus(5), PlanStatus::kApproximate);  // APPROXIMATE_SOLUTION
  EXPECT_EQ(MapOmplStatus(6), PlanStatus::kExact);
  EXPECT_EQ(MapOmplStatus(4), PlanStatus::kTimeout);
  EXPECT_STREQ(PlanStatusName(PlanStatus::kApproximate), "approximate_solution");
}

TEST(TimeParameterizeTest, RespectsVelocityAndAccelerationLimits) {
  std::vector<VecX> wps = {VecX::Zero(3), (VecX(3) << 1.0, -0.5, 0.2).finished(),
                           (VecX(3) << 1.1, -0.4, 0.2).finished(),
                           (VecX(3) << -0.5, 0.5, 1.0).finished()};
  const TimedTrajectory tr = TimeParameterize(wps, 1.0, 1.5);
  EXPECT_EQ(tr.Position(0.0), wps.front());
  EXPECT_EQ(tr.Position(tr.Duration()), wps.back());
  for (std::size_t k = 0; k < wps.size(); ++k) {
    EXPECT_NEAR((tr.Position(tr.times[k]) - wps[k]).norm(), 0.0, 1e-9);
  }
  const double dt = 1e-3;
  VecX v_prev = tr.Velocity(0.0);
  for (double t = dt; t <= tr.Duration(); t += dt) {
    const VecX v = tr.Velocity(t);
    const VecX fd = (tr.Position(t) - tr.Position(t - dt)) / dt;
    EXPECT_LE(v.cwiseAbs().maxCoeff(), 1.0 + 1e-9);
    EXPECT_LE(fd.cwiseAbs().maxCoeff(), 1.0 + 1e-6);
    EXPECT_LE(((v - v_prev) / dt).cwiseAbs().maxCoeff(), 1.5 + 1e-6);
    v_prev = v;
  }
}

// up, across, down: the shape of a regrasp (retreat, transfer, approach)
std::vector<VecX> RegraspShape() {
  return {VecX::Zero(3), (VecX(3) << 0.0, 0.42, 0.0).finished(),
          (VecX(3) << 0.6, 0.42, 0.3).finished(), (VecX(3) << 0.6, 0.0, 0.3).finished()};
}

TEST(BlendThroughTest, WithinLimitsFromRestToRest) {
  const std::vector<VecX> wps = RegraspShape();
  const VecX vmax = (VecX(3) << 1.0, 0.8, 1.0).finished();
  const VecX amax = VecX::Constant(3, 1.5);
  const BlendedTrajectory tr = BlendThrough(wps, vmax, amax);
  EXPECT_EQ(tr.Position(0.0), wps.front());
  EXPECT_NEAR((tr.Position(tr.Duration()) - wps.back()).norm(), 0.0, 1e-12);
  EXPECT_EQ(tr.Velocity(0.0).norm(), 0.0);
  EXPECT_EQ(tr.Velocity(tr.Duration()).norm(), 0.0);
  const double dt = 1e-4;
  VecX v_prev = tr.Velocity(0.0);
  for (double t = dt; t <= tr.Duration(); t += dt) {
    const VecX v = tr.Velocity(t);
    const VecX fd = (tr.Position(t) - tr.Position(t - dt)) / dt;
    for (int j = 0; j < 3; ++j) {
      EXPECT_LE(std::abs(v[j]), vmax[j] + 1e-9) << "t " << t;
      EXPECT_LE(std::abs(fd[j]), vmax[j] + 1e-6) << "t " << t;
      EXPECT_LE(std::abs(v[j] - v_prev[j]) / dt, amax[j] + 1e-6) << "t " << t;  // continuous
    }
    EXPECT_NEAR((fd - v).cwiseAbs().maxCoeff(), 0.0, 2e-3) << "t " << t;
    v_prev = v;
  }
}

TEST(BlendThroughTest, FasterThanStoppingAndKeepsTheEndsStraight) {
  const std::vector<VecX> wps = RegraspShape();
  const BlendedTrajectory tr = BlendThrough(wps, VecX::Constant(3, 1.0), VecX::Constant(3, 1.5));
  const TimedTrajectory stop = TimeParameterize(wps, 1.0, 1.5);
  EXPECT_LT(tr.Duration(), 0.85 * stop.Duration());
  // the first and the last half-segment lie on their segment's line
  const VecX up = wps[1] - wps[0], down = wps[3] - wps[2];
  for (double t = 0; t <= tr.Duration(); t += 1e-3) {
    const VecX q = tr.Position(t);
    const double s_up = (q - wps[0]).dot(up) / up.squaredNorm();
    if ((q - wps[0]).norm() < 0.5 * up.norm() && s_up <= 0.5) {
      EXPECT_NEAR((q - wps[0] - s_up * up).norm(), 0.0, 1e-9) << "t " << t;
    }
    const double s_down = (wps[3] - q).dot(-down) / down.squaredNorm();
    if ((wps[3] - q).norm() < 0.5 * down.norm() && s_down <= 0.5) {
      EXPECT_NEAR((wps[3] - q + s_down * down).norm(), 0.0, 1e-9) << "t " << t;
    }
  }
  // and the corners are cut by at most |dv| t_b / 8
  for (std::size_t k = 1; k + 1 < wps.size(); ++k) {
    double nearest = 1e9;
    for (double t = 0; t <= tr.Duration(); t += 1e-4) {
      nearest = std::min(nearest, (tr.Position(t) - wps[k]).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(nearest, tr.CornerCut(k) + 1e-3) << "waypoint " << k;
    EXPECT_GT(tr.blend[k], 0.0);
  }
}

TEST(BlendThroughTest, TwoWaypointsIsARestToRestLine) {
  const std::vector<VecX> wps = {VecX::Zero(2), (VecX(2) << 0.3, -0.1).finished()};
  const BlendedTrajectory tr = BlendThrough(wps, VecX::Constant(2, 1.0), VecX::Constant(2, 1.5));
  for (double t = 0; t <= tr.Duration(); t += 1e-3) {
    const VecX q = tr.Position(t);
    EXPECT_NEAR(q[0] * -0.1 - q[1] * 0.3, 0.0, 1e-12);  // on the line
  }
  EXPECT_NEAR((tr.Position(tr.Duration()) - wps[1]).norm(), 0.0, 1e-12);
  // triangular profile: 2 sqrt(d / a)
  EXPECT_NEAR(tr.Duration(), 2.0 * std::sqrt(0.3 / 1.5), 0.02);
}

}  // namespace
}  // namespace replanbench::plan
