#include "replanbench/grasp/candidates.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "replanbench/grasp/tools.h"
#include "replanbench/sim/world.h"

namespace replanbench::grasp {
namespace {

std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::LoadCell();
  return world;
}

// One funnel run shared by the tests (the funnel is the expensive part).
const CandidateSet& FixationSet() {
  static const CandidateSet set = [] {
    sim::Sim s(Cell());
    s.ResetToKeyframe("fixation");
    return GenerateCandidates(Cell()->model(), s.data(), robot::Arm::kLeft, 3);
  }();
  return set;
}

TEST(CandidatesTest, FunnelCountsAreMonotoneAndIdsStable) {
  const CandidateSet& set = FixationSet();
  const auto& f = set.funnel;
  EXPECT_EQ(set.piece, "extrusion_300");
  EXPECT_EQ(f.sampled, 100);
  EXPECT_LE(f.collision_free, f.sampled);
  EXPECT_LE(f.reachable, f.collision_free);
  EXPECT_LE(f.plannable, f.reachable);
  EXPECT_GT(f.plannable, 0);
  EXPECT_EQ(static_cast<int>(set.Feasible().size()), f.plannable);
  for (int i = 0; i < static_cast<int>(set.all.size()); ++i) EXPECT_EQ(set.all[i].id, i);
}

// Independent checks of every feasible candidate: MuJoCo's own collision detection with the arm
// at the grasp (gripper open) finds no contact of the arm, and IK -> FK lands within 2 mm / 2 deg.
TEST(CandidatesTest, EveryFeasibleCandidatePassesMujocoAndFkChecks) {
  const CandidateSet& set = FixationSet();
  const mjModel* m = Cell()->model();
  const auto arm = robot::ArmModel::Create(m, robot::NextageArmSpec(robot::Arm::kLeft), "cell");
  sim::Sim s(Cell());
  s.ResetToKeyframe("fixation");
  std::vector<double> base(s.data()->qpos, s.data()->qpos + m->nq);
  for (int b : arm.gripper_bodies()) {
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      base[m->jnt_qposadr[j]] = 0.0;  // open
    }
  }
  robot::Kinematics kin(m, arm);
  kin.SetBaseQpos(base.data());
  std::set<int> sub(arm.subtree_bodies().begin(), arm.subtree_bodies().end());
  robot::MjDataPtr d(mj_makeData(m));
  for (const GraspCandidate* c : set.Feasible()) {
    const Pose X = kin.Fk(c->q_grasp);
    EXPECT_LE(robot::PositionError(X, c->X_WT), 2e-3) << "candidate " << c->id;
    EXPECT_LE(robot::RotationError(X, c->X_WT), 2.0 * M_PI / 180.0) << "candidate " << c->id;
    EXPECT_LE(robot::PositionError(kin.Fk(c->q_pregrasp), c->X_WT_pre), 2e-3);
    EXPECT_TRUE(arm.WithinLimits(c->q_grasp));
    mju_copy(d->qpos, base.data(), m->nq);
    arm.Set(c->q_grasp, d->qpos);
    mj_forward(m, d.get());
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& con = d->contact[i];
      const int b1 = m->geom_bodyid[con.geom1], b2 = m->geom_bodyid[con.geom2];
      if (!sub.count(b1) && !sub.count(b2)) continue;
      EXPECT_GT(con.dist, 0.0) << "candidate " << c->id << ": " << mj_id2name(m, mjOBJ_BODY, b1)
                               << " vs " << mj_id2name(m, mjOBJ_BODY, b2);
    }
  }
}

TEST(CandidatesTest, SameSeedGivesIdenticalCandidates) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("fixation");
  const CandidateSet again = GenerateCandidates(Cell()->model(), s.data(), robot::Arm::kLeft, 3);
  const CandidateSet& set = FixationSet();
  ASSERT_EQ(again.all.size(), set.all.size());
  for (std::size_t i = 0; i < set.all.size(); ++i) {
    EXPECT_EQ(again.all[i].stage, set.all[i].stage) << i;
    EXPECT_EQ(again.all[i].X_WT.matrix(), set.all[i].X_WT.matrix()) << i;
    EXPECT_EQ(again.all[i].q_grasp, set.all[i].q_grasp) << i;
  }
  const CandidateSet other = GenerateCandidates(Cell()->model(), s.data(), robot::Arm::kLeft, 4);
  EXPECT_NE(other.all[0].s, set.all[0].s);
}

// The instruction-frame mapping is pinned: moving the grasp to the robot's left/right/up/down
// comes out with the sign of the paper's convention (Left = +x, Up = +y).
TEST(CandidatesTest, InstructionFramePins) {
  const InstructionFrame frame;
  EXPECT_GT(frame.ToInstruction(Vec3(0, +0.1, 0)).x(), 0);  // robot's left -> +x_I
  EXPECT_LT(frame.ToInstruction(Vec3(0, -0.1, 0)).x(), 0);  // right -> -x_I
  EXPECT_GT(frame.ToInstruction(Vec3(0, 0, +0.1)).y(), 0);  // up -> +y_I
  EXPECT_LT(frame.ToInstruction(Vec3(0, 0, -0.1)).y(), 0);  // down -> -y_I
  // on the lying piece, candidates farther along +y_W have a larger x_I
  const CandidateSet& set = FixationSet();
  for (const auto& c : set.all) {
    EXPECT_NEAR(c.p_I.x(), c.X_WT.translation().y(), 1e-12);
    EXPECT_NEAR(c.p_I.y(), c.X_WT.translation().z(), 1e-12);
  }
}

}  // namespace
}  // namespace replanbench::grasp
