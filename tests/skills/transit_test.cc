#include "transit.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "replanbench/grasp/candidates.h"
#include "replanbench/sim/frames.h"
#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using testing::Cell;

struct TransitRig {
  const mjModel* m = Cell()->model();
  sim::Sim sim{Cell()};
  ExecutorOptions opt;
  robot::ArmModel arm = robot::ArmModel::Create(m, robot::NextageArmSpec(Arm::kRight), "model");
  robot::Kinematics kin{m, arm};
  explicit TransitRig(const char* keyframe = "tools") { sim.ResetToKeyframe(keyframe); }
  robot::VecX Q() const { return arm.Get(sim.data()->qpos); }
};

TEST(KinematicTransitTest, StridesSetTheArmAlongThePathAndAdvanceTime) {
  TransitRig r;
  const robot::VecX q0 = r.Q();
  robot::VecX q1 = q0;
  q1[0] += 0.01;
  KinematicTransit t(r.sim, r.arm, r.kin, -1, r.opt, Transit{true, false, false}, q1);
  EXPECT_FALSE(t.active());
  ASSERT_TRUE(t.Enter(q0));
  EXPECT_TRUE(t.active());
  const double time0 = r.sim.data()->time;
  ASSERT_TRUE(t.Stride(q1, robot::VecX::Zero(r.arm.dof()), 5));
  EXPECT_EQ(r.Q(), q1);
  EXPECT_NEAR(r.sim.data()->time - time0, 5 * r.m->opt.timestep, 1e-12);
  t.Leave();
  EXPECT_FALSE(t.active());
}

TEST(KinematicTransitTest, EntryNeedsTheArmOnItsSetpoint) {
  TransitRig r;
  robot::VecX off = r.Q();
  off[1] += 10 * r.opt.max_kinematic_entry_error;
  KinematicTransit t(r.sim, r.arm, r.kin, -1, r.opt, Transit{true, false, false}, r.Q());
  EXPECT_FALSE(t.Enter(off));
  EXPECT_FALSE(t.active());
}

// A stride that ends in a contact is rolled back: the arm, the time and every other body are
// where they were before it.
TEST(KinematicTransitTest, AStrideIntoAContactIsRolledBack) {
  TransitRig r;
  const robot::VecX q0 = r.Q();
  KinematicTransit t(r.sim, r.arm, r.kin, -1, r.opt, Transit{true, false, false}, q0);
  ASSERT_TRUE(t.Enter(q0));
  // a driver put where a link of the arm is
  mjData* d = r.sim.data();
  const int driver = mj_name2id(r.m, mjOBJ_BODY, "driver_3");
  ASSERT_GE(driver, 0);
  const int link = r.arm.subtree_bodies()[r.arm.subtree_bodies().size() / 2];
  double* qa = d->qpos + r.m->jnt_qposadr[r.m->body_jntadr[driver]];
  for (int k = 0; k < 3; ++k) qa[k] = d->xpos[3 * link + k];
  const std::vector<double> qpos(d->qpos, d->qpos + r.m->nq);
  const double time0 = d->time;
  robot::VecX q1 = q0;
  q1[0] += 0.001;
  EXPECT_FALSE(t.Stride(q1, robot::VecX::Zero(r.arm.dof()), 5));
  EXPECT_FALSE(t.active());
  EXPECT_EQ(d->time, time0);
  for (int i = 0; i < r.m->nq; ++i) EXPECT_EQ(d->qpos[i], qpos[i]) << i;
}

TEST(KinematicTransitTest, ZonesNearAPartStayDynamic) {
  TransitRig r;
  const Vec3 p0 = sim::SitePose(r.sim.data(), r.arm.tcp_site()).translation();
  const Vec3 aside = p0 + Vec3(0, 0, 2 * r.opt.dynamic_distance);
  KinematicTransit none(r.sim, r.arm, r.kin, -1, r.opt, Transit{true, false, false}, r.Q());
  EXPECT_TRUE(none.Clear(p0));
  KinematicTransit start(r.sim, r.arm, r.kin, -1, r.opt, Transit{true, true, false}, r.Q());
  EXPECT_FALSE(start.Clear(p0));
  EXPECT_TRUE(start.Clear(aside));
  // the motion ends where it starts: the end zone is the same
  KinematicTransit end(r.sim, r.arm, r.kin, -1, r.opt, Transit{true, false, true}, r.Q());
  EXPECT_FALSE(end.ClearAt(r.Q()));
  EXPECT_TRUE(end.Clear(aside));
}

// A right-arm skill on its piece freezes the rest that can move, by group: the left arm with the
// piece it holds is one group (joined by their contacts), the head and each resting part others;
// the arm, its piece and the torso stay awake. A touched group wakes whole; the others stay
// exactly where they were.
TEST(FreezeBystandersTest, TheRestFreezesByGroupAndWakesByGroup) {
  TransitRig r("fixation");
  const robot::ArmModel left =
      robot::ArmModel::Create(r.m, robot::NextageArmSpec(Arm::kLeft), "model");
  const int mine = grasp::HeldBody(r.m, r.sim.data(), r.arm);
  const int theirs = grasp::HeldBody(r.m, r.sim.data(), left);
  const int head = mj_name2id(r.m, mjOBJ_BODY, "HEAD_JOINT1_Link");
  const int torso = mj_name2id(r.m, mjOBJ_BODY, "CHEST_JOINT0_Link");
  ASSERT_GE(mine, 0);
  ASSERT_GE(theirs, 0);
  ASSERT_GE(head, 0);
  FreezeBystanders(r.sim, r.arm, mine, -1, r.opt.rest_speed);
  auto frozen = [&r](int b) {
    return std::binary_search(r.sim.frozen().begin(), r.sim.frozen().end(), b);
  };
  EXPECT_TRUE(frozen(theirs));
  EXPECT_TRUE(frozen(head));
  for (int b : left.subtree_bodies()) EXPECT_TRUE(frozen(b)) << b;
  EXPECT_FALSE(frozen(mine));
  EXPECT_FALSE(frozen(torso));
  for (int b : r.arm.subtree_bodies()) EXPECT_FALSE(frozen(b)) << b;
  const mjtNum head_q = r.sim.data()->qpos[r.m->jnt_qposadr[r.m->body_jntadr[head]]];
  r.sim.Step(20);
  for (int b : left.subtree_bodies()) EXPECT_EQ(frozen(b), frozen(theirs)) << b;
  EXPECT_TRUE(frozen(head));
  EXPECT_EQ(r.sim.data()->qpos[r.m->jnt_qposadr[r.m->body_jntadr[head]]], head_q);
  r.sim.Wake();
  EXPECT_TRUE(r.sim.frozen().empty());
}

}  // namespace
}  // namespace replanbench::skills
