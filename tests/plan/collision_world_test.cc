#include "replanbench/plan/collision_world.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "../robot/tiny_arm_mjcf.h"

namespace replanbench::plan {
namespace {

// One free body per shape type, far apart; a plane at z = -1.
constexpr const char* kShapesMjcf = R"(
<mujoco>
  <compiler angle="radian"/>
  <asset>
    <mesh name="tet" vertex="0 0 0  0.08 0 0  0 0.08 0  0 0 0.08"/>
  </asset>
  <worldbody>
    <geom name="plane" type="plane" pos="0 0 -1" size="3 3 0.1"/>
    <body name="box" pos="0 0 0"><freejoint/><geom type="box" size="0.03 0.04 0.05"/></body>
    <body name="sphere" pos="1 0 0"><freejoint/><geom type="sphere" size="0.03"/></body>
    <body name="capsule" pos="2 0 0"><freejoint/><geom type="capsule" size="0.02 0.05"/></body>
    <body name="cylinder" pos="3 0 0"><freejoint/><geom type="cylinder" size="0.03 0.04"/></body>
    <body name="ellipsoid" pos="4 0 0">
      <freejoint/><geom type="ellipsoid" size="0.03 0.02 0.04"/>
    </body>
    <body name="mesh" pos="5 0 0"><freejoint/><geom type="mesh" mesh="tet"/></body>
  </worldbody>
</mujoco>
)";

TEST(CollisionWorldTest, EveryShapePairCollidesWhenOverlappingAndNotWhenApart) {
  std::string error;
  auto m = testing::LoadMjcfString(kShapesMjcf, &error);
  ASSERT_NE(m, nullptr) << error;
  CollisionWorld world(m.get());
  const int nbody = m->nbody;  // world + 6 bodies
  for (int g = 0; g < m->ngeom; ++g) ASSERT_TRUE(world.HasShape(g)) << "geom " << g;
  std::vector<double> qpos(m->qpos0, m->qpos0 + m->nq);
  auto place = [&](std::vector<double>& q, int body, const Vec3& p) {
    const int adr = m->jnt_qposadr[m->body_jntadr[body]];
    q[adr] = p.x();
    q[adr + 1] = p.y();
    q[adr + 2] = p.z();
  };
  for (int b1 = 1; b1 < nbody; ++b1) {
    for (int b2 = b1 + 1; b2 < nbody; ++b2) {
      const int g1 = m->body_geomadr[b1];
      const int g2 = m->body_geomadr[b2];
      PairList pairs{{{g1, g2}}};
      std::vector<double> q = qpos;
      place(q, b1, Vec3(10, 10, 0));
      place(q, b2, Vec3(10.01, 10.01, 0.01));
      world.SetQpos(q.data());
      EXPECT_TRUE(world.InCollision(pairs))
          << mj_id2name(m.get(), mjOBJ_BODY, b1) << " vs " << mj_id2name(m.get(), mjOBJ_BODY, b2);
      place(q, b2, Vec3(10.3, 10, 0));
      world.SetQpos(q.data());
      EXPECT_FALSE(world.InCollision(pairs));
    }
    // against the plane (a slab below z = -1)
    PairList pairs{{{0, m->body_geomadr[b1]}}};
    std::vector<double> q = qpos;
    place(q, b1, Vec3(0.5, 0.5, -1.01));
    world.SetQpos(q.data());
    EXPECT_TRUE(world.InCollision(pairs)) << "plane vs " << mj_id2name(m.get(), mjOBJ_BODY, b1);
    place(q, b1, Vec3(0.5, 0.5, -0.8));
    world.SetQpos(q.data());
    EXPECT_FALSE(world.InCollision(pairs));
  }
}

class TinyArmsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    model_ = testing::LoadMjcfString(testing::kTinyArmsMjcf, &error);
    ASSERT_NE(model_, nullptr) << error;
    arm_ = std::make_unique<robot::ArmModel>(
        robot::ArmModel::Create(model_.get(), robot::NextageArmSpec(robot::Arm::kLeft), "tiny"));
  }
  testing::MjModelPtr model_;
  std::unique_ptr<robot::ArmModel> arm_;
};

TEST_F(TinyArmsTest, PairsExcludeAdjacentLinksAndStaticPairs) {
  const PairList pairs = BuildPairs(model_.get(), arm_->subtree_bodies());
  ASSERT_GT(pairs.size(), 0u);
  std::set<int> moving(arm_->subtree_bodies().begin(), arm_->subtree_bodies().end());
  for (const auto& [g1, g2] : pairs.pairs) {
    const int b1 = model_->geom_bodyid[g1], b2 = model_->geom_bodyid[g2];
    EXPECT_TRUE(moving.count(b1) || moving.count(b2));
    EXPECT_NE(model_->body_parentid[b1], b2);
    EXPECT_NE(model_->body_parentid[b2], b1);
  }
}

// FCL and MuJoCo agree on random arm states; a disagreement must be a grazing contact (MuJoCo's
// distance or FCL's depth within 2 mm of zero).
TEST_F(TinyArmsTest, FclAgreesWithMujocoOnRandomArmStates) {
  const mjModel* m = model_.get();
  CollisionWorld world(m);
  const PairList pairs = BuildPairs(m, arm_->subtree_bodies());
  std::set<std::pair<int, int>> listed(pairs.pairs.begin(), pairs.pairs.end());
  robot::MjDataPtr d(mj_makeData(m));
  Rng rng(11);
  int colliding = 0, agree = 0, disagree_explained = 0;
  const int kStates = 300;
  for (int k = 0; k < kStates; ++k) {
    robot::VecX q(arm_->dof());
    for (int i = 0; i < arm_->dof(); ++i) q[i] = rng.Uniform(arm_->lower()[i], arm_->upper()[i]);
    mju_copy(d->qpos, m->qpos0, m->nq);
    arm_->Set(q, d->qpos);
    mj_forward(m, d.get());
    double deepest = 0.0;
    bool mj_hit = false;
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      const auto key = std::minmax(con.geom1, con.geom2);
      if (!listed.count({key.first, key.second}) || con.dist >= 0) continue;
      mj_hit = true;
      deepest = std::min(deepest, con.dist);
    }
    world.SetQpos(d->qpos);
    std::vector<GeomContact> contacts;
    const bool fcl_hit = world.InCollision(pairs, &contacts);
    double fcl_depth = 0.0;
    for (const auto& c : contacts) fcl_depth = std::max(fcl_depth, c.depth);
    colliding += fcl_hit;
    if (mj_hit == fcl_hit) {
      ++agree;
    } else if (std::abs(deepest) < 2e-3 && fcl_depth < 2e-3) {
      ++disagree_explained;
    } else {
      ADD_FAILURE() << "state " << k << ": MuJoCo " << mj_hit << " (depth " << -deepest << "), FCL "
                    << fcl_hit << " (depth " << fcl_depth << ")";
    }
  }
  EXPECT_GT(colliding, 10);  // the sample exercises collisions
  EXPECT_LT(colliding, kStates - 10);
  EXPECT_EQ(agree + disagree_explained, kStates);
}

TEST_F(TinyArmsTest, AttachedBodyMovesWithItsParent) {
  const mjModel* m = model_.get();
  CollisionWorld world(m);
  const int block = mj_name2id(m, mjOBJ_BODY, "block");
  const int g_block = m->body_geomadr[block];
  const Pose before = world.GeomPose(g_block);
  world.Attach(block, arm_->flange_body());
  robot::VecX q = arm_->Get(world.qpos());
  q[0] += 0.5;
  world.SetJoints(arm_->qpos_adr(), q);
  EXPECT_GT((world.GeomPose(g_block).translation() - before.translation()).norm(), 0.05);
  world.DetachAll();
  EXPECT_NEAR((world.GeomPose(g_block).translation() - before.translation()).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace replanbench::plan
