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
}  // namespace
}  // namespace replanbench::plan
