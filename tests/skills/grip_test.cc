#include "replanbench/skills/grip.h"

#include <gtest/gtest.h>

#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using testing::Cell;

struct Held {
  robot::Arm arm;
  const char* piece;
};

GripReport Play(const Held& h, double force_n, const WorkerAction& action) {
  sim::Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  const robot::ArmModel arm =
      robot::ArmModel::Create(sim.model(), robot::NextageArmSpec(h.arm), "cell");
  return PlayGrip(sim, arm, Cell()->BodyId(h.piece), {0.08, force_n}, action);
}

constexpr Held kLeft{robot::Arm::kLeft, "extrusion_300"};
constexpr Held kRight{robot::Arm::kRight, "extrusion_200"};
constexpr WorkerAction kFirm{30.0, 0.5, 0.5};

TEST(PlayGripTest, PadsPressWithTheCommandedForce) {
  for (const Held& h : {kLeft, kRight}) {
    for (double f : {20.0, 60.0, 90.0}) {
      // a light touch of the worker's: 1 N along the piece for 0.1 s
      const GripReport r = Play(h, f, {1.0, 0.0, 0.1});
      EXPECT_TRUE(r.held_before) << h.piece;
      EXPECT_TRUE(r.held) << h.piece << " at " << f << " N";
      EXPECT_NEAR(r.settled_force_n, f, 0.1 * f) << h.piece;
      EXPECT_NEAR(r.peak_force_n, f, 0.1 * f) << h.piece;
      EXPECT_LT(r.slip_m, 0.001) << h.piece;
      EXPECT_TRUE(r.physics_warnings.empty());
    }
  }
}

TEST(PlayGripTest, SlipFallsAndForceRisesWithTheCommandedForce) {
  for (const Held& h : {kLeft, kRight}) {
    // both held (at 10 N the push pulls the standing piece out of the pads)
    const GripReport loose = Play(h, 20.0, kFirm);
    const GripReport firm = Play(h, 80.0, kFirm);
    EXPECT_TRUE(loose.held && firm.held) << h.piece;
    EXPECT_GT(loose.slip_m, firm.slip_m) << h.piece;
    EXPECT_LT(loose.peak_force_n, firm.peak_force_n) << h.piece;
    EXPECT_LT(firm.slip_m, 0.002) << h.piece;
  }
}

TEST(PlayGripTest, APushBeyondThePadsFrictionPullsThePieceOut) {
  // two pads of rubber (mu 1.2) at 10 N hold about 24 N along the piece
  const GripReport r = Play(kRight, 10.0, {60.0, 0.0, 0.5});
  EXPECT_TRUE(r.held_before);
  EXPECT_FALSE(r.held);
  EXPECT_GT(r.slip_m, 0.02);
}

TEST(PlayGripTest, Deterministic) {
  const GripReport a = Play(kLeft, 30.0, kFirm);
  const GripReport b = Play(kLeft, 30.0, kFirm);
  EXPECT_EQ(a.slip_m, b.slip_m);
  EXPECT_EQ(a.peak_force_n, b.peak_force_n);
  EXPECT_EQ(a.physics_steps, b.physics_steps);
}

TEST(PlayGripTest, NoPieceNoPlay) {
  sim::Sim sim(Cell());
  sim.ResetToKeyframe("home");
  const robot::ArmModel arm =
      robot::ArmModel::Create(sim.model(), robot::NextageArmSpec(robot::Arm::kLeft), "cell");
  const GripReport r = PlayGrip(sim, arm, Cell()->BodyId("extrusion_300"), {0.08, 40.0}, kFirm);
  EXPECT_FALSE(r.held_before);
  EXPECT_FALSE(r.held);
  EXPECT_FALSE(r.failure.empty());
}

}  // namespace
}  // namespace replanbench::skills
