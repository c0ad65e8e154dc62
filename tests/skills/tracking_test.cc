#include "tracking.h"

#include <gtest/gtest.h>

#include <cmath>

#include "replanbench/grasp/candidates.h"
#include "replanbench/plan/trajectory.h"
#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using testing::Cell;

struct TrackerRig {
  sim::Sim sim{Cell()};
  ExecutorOptions opt;
  robot::ArmModel arm =
      robot::ArmModel::Create(Cell()->model(), robot::NextageArmSpec(Arm::kLeft), "model");
  HandledParts parts;
  ExecutionReport rep;
  explicit TrackerRig(bool declare_piece = true) {
    sim.ResetToKeyframe("fixation");
    if (declare_piece) parts.touch_body = grasp::HeldBody(Cell()->model(), sim.data(), arm);
  }
};

TEST(TrackerTest, LimitsAreTheOptionsCappedByTheActuators) {
  TrackerRig r;
  Tracker t(r.sim, r.arm, r.opt, r.parts, r.rep, nullptr);
  ASSERT_EQ(t.vmax().size(), r.arm.dof());
  for (int i = 0; i < r.arm.dof(); ++i) {
    EXPECT_GT(t.vmax()[i], 0.0);
    EXPECT_LE(t.vmax()[i], r.opt.max_velocity);
    EXPECT_EQ(t.amax()[i], r.opt.max_acceleration);
  }
  // the setpoint starts at the actuators' controls
  EXPECT_LT((t.commanded() - t.Q()).cwiseAbs().maxCoeff(), 0.01);
}

TEST(TrackerTest, TracksAMoveToItsEndAndCountsEveryStep) {
  TrackerRig r;
  Tracker t(r.sim, r.arm, r.opt, r.parts, r.rep, nullptr);
  robot::VecX goal = t.commanded();
  goal[0] += 0.05;  // rad, the shoulder's yaw
  const plan::TimedTrajectory tr =
      plan::TimeParameterize({t.commanded(), goal}, t.vmax(), t.amax());
  const robot::VecX q0 = t.Q();
  t.Track(tr);
  EXPECT_EQ(t.commanded(), goal);
  // the servo follows within its tracking lag
  EXPECT_GT(t.Q()[0] - q0[0], 0.03);
  EXPECT_LT((t.Q() - goal).cwiseAbs().maxCoeff(), 0.02);
  const double dt = Cell()->model()->opt.timestep;
  EXPECT_GE(r.rep.physics_steps, static_cast<int>(std::floor(tr.Duration() / dt)));
  EXPECT_NEAR(r.rep.sim_time, r.rep.physics_steps * dt, 1e-9);
  EXPECT_EQ(r.rep.kinematic_steps, 0);  // no transit scratch: dynamics only
  EXPECT_TRUE(t.Contacts().empty()) << t.Contacts().front();
}

TEST(TrackerTest, AStopTimeEndsTheTrackEarly) {
  TrackerRig r;
  Tracker t(r.sim, r.arm, r.opt, r.parts, r.rep, nullptr);
  robot::VecX goal = t.commanded();
  goal[0] += 0.2;
  const plan::TimedTrajectory tr =
      plan::TimeParameterize({t.commanded(), goal}, t.vmax(), t.amax());
  t.Track(tr, 0.5 * tr.Duration());
  EXPECT_LT(std::abs(t.commanded()[0] - goal[0]), 0.19);
  EXPECT_GT(std::abs(t.commanded()[0] - goal[0]), 0.01);
}

TEST(TrackerTest, GripperPhasesEndOnceStillOrHoldTheirWholeTime) {
  const double dt = Cell()->model()->opt.timestep;
  {
    TrackerRig r;
    Tracker t(r.sim, r.arm, r.opt, r.parts, r.rep, nullptr);
    t.Gripper(r.opt.closed_ctrl, 1.0);  // already closed on the piece: still at once
    EXPECT_LT(r.rep.physics_steps, static_cast<int>(std::ceil(1.0 / dt)));
    EXPECT_GE(r.rep.physics_steps, static_cast<int>(std::ceil(r.opt.still_time / dt)));
  }
  {
    TrackerRig r;
    Tracker t(r.sim, r.arm, r.opt, r.parts, r.rep, nullptr);
    t.Gripper(r.opt.closed_ctrl, 0.1, /*until_still=*/false);
    EXPECT_EQ(r.rep.physics_steps, static_cast<int>(std::ceil(0.1 / dt)));
  }
}

// The contact monitor: the pads on the held piece are expected only when the piece is the part
// the skill handles.
TEST(TrackerTest, ContactsWithAnUndeclaredPartAreUnexpected) {
  TrackerRig declared(true), undeclared(false);
  Tracker a(declared.sim, declared.arm, declared.opt, declared.parts, declared.rep, nullptr);
  Tracker b(undeclared.sim, undeclared.arm, undeclared.opt, undeclared.parts, undeclared.rep,
            nullptr);
  a.Hold(0.02);
  b.Hold(0.02);
  EXPECT_TRUE(a.Contacts().empty()) << a.Contacts().front();
  ASSERT_FALSE(b.Contacts().empty());
  for (const std::string& c : b.Contacts()) EXPECT_NE(c.find(" vs "), std::string::npos) << c;
}

}  // namespace
}  // namespace replanbench::skills
