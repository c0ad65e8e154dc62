#include "replanbench/skills/executor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "replanbench/common/rng.h"
#include "replanbench/grasp/candidates.h"
#include "replanbench/sim/frames.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/judge.h"
#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using grasp::CandidateSet;
using grasp::GraspCandidate;

using testing::Cell;

struct Fixation {
  sim::Sim sim{Cell()};
  sim::Sim before{Cell()};
  CandidateSet set;
  Fixation() {
    sim.ResetToKeyframe("fixation");
    before.ResetToKeyframe("fixation");
    set = grasp::GenerateCandidates(Cell()->model(), sim.data(), Arm::kLeft, 3);
  }
  // The feasible candidate farthest from the current grasp along x_I (left/right).
  const GraspCandidate& Far() const {
    const GraspCandidate* best = set.Feasible().front();
    for (const auto* c : set.Feasible()) {
      if (std::abs(c->p_I.x() - set.p_I_current.x()) >
          std::abs(best->p_I.x() - set.p_I_current.x())) {
        best = c;
      }
    }
    return *best;
  }
  Direction TowardsFar() const {
    return Far().p_I.x() > set.p_I_current.x() ? Direction::kLeft : Direction::kRight;
  }
};

TEST(RegraspTest, EndsAtTheCandidateHoldingThePieceAndTheJudgeAgrees) {
  Fixation f;
  ASSERT_FALSE(f.set.Feasible().empty());
  const GraspCandidate& c = f.Far();
  Executor exec(Cell()->model());
  const ExecutionReport rep = exec.ExecuteRegrasp(f.sim, Arm::kLeft, c);
  ASSERT_TRUE(rep.completed) << rep.failure;
  EXPECT_LE(rep.position_error, 5e-3);
  EXPECT_LE(rep.rotation_error, 5.0 * M_PI / 180.0);
  EXPECT_TRUE(rep.held);
  EXPECT_TRUE(rep.unexpected_contacts.empty()) << rep.unexpected_contacts.front();
  EXPECT_TRUE(rep.knocked.empty());
  // the other arm kept its piece
  const mjModel* m = Cell()->model();
  EXPECT_TRUE(
      PadsHold(m, f.sim.data(), exec.arm(Arm::kRight), mj_name2id(m, mjOBJ_BODY, "extrusion_200")));
  const auto good = judge::MakeFixationExpectation(f.set, f.TowardsFar());
  const auto j = judge::JudgeFixationStep(f.before, f.sim, good, &rep);
  EXPECT_TRUE(j.success) << j.reason;
  const Direction opposite =
      f.TowardsFar() == Direction::kLeft ? Direction::kRight : Direction::kLeft;
  const auto bad = judge::MakeFixationExpectation(f.set, opposite);
  const auto jb = judge::JudgeFixationStep(f.before, f.sim, bad, &rep);
  EXPECT_FALSE(jb.success);
  EXPECT_FALSE(jb.direction_ok);
}

// Retreat, transfer and approach as one blended motion end at the same grasp as stopping at each
// waypoint, in less simulated time, and the blend is not refused.
TEST(RegraspTest, BlendedMotionEndsAtTheSameGraspSooner) {
  Fixation blended_run, stopping_run;
  const GraspCandidate& c = blended_run.Far();
  Executor blended(Cell()->model());
  ExecutorOptions stop_options;
  stop_options.blend_waypoints = false;
  Executor stopping(Cell()->model(), stop_options);
  const ExecutionReport a = blended.ExecuteRegrasp(blended_run.sim, Arm::kLeft, c);
  const ExecutionReport b =
      stopping.ExecuteRegrasp(stopping_run.sim, Arm::kLeft, *stopping_run.set.Find(c.id));
  ASSERT_TRUE(a.completed) << a.failure;
  ASSERT_TRUE(b.completed) << b.failure;
  for (const std::string& note : a.notes) {
    EXPECT_EQ(note.find("would collide"), std::string::npos) << note;
  }
  EXPECT_TRUE(a.held);
  EXPECT_TRUE(b.held);
  EXPECT_TRUE(a.unexpected_contacts.empty()) << a.unexpected_contacts.front();
  EXPECT_LE(a.position_error, 5e-3);
  EXPECT_LT(a.sim_time, b.sim_time * 0.9);
  const int tcp = blended.arm(Arm::kLeft).tcp_site();
  const Vec3 pa(blended_run.sim.data()->site_xpos + 3 * tcp);
  const Vec3 pb(stopping_run.sim.data()->site_xpos + 3 * tcp);
  EXPECT_LE((pa - pb).norm(), 2e-3);
}

TEST(RegraspTest, SameSeedGivesIdenticalFinalState) {
  Fixation a, b;
  Executor exec(Cell()->model());
  const GraspCandidate& c = a.Far();
  exec.ExecuteRegrasp(a.sim, Arm::kLeft, c);
  exec.ExecuteRegrasp(b.sim, Arm::kLeft, *b.set.Find(c.id));
  const mjModel* m = Cell()->model();
  for (int i = 0; i < m->nq; ++i) EXPECT_EQ(a.sim.data()->qpos[i], b.sim.data()->qpos[i]) << i;
}

// A clean skill reports no physics warning; a warning MuJoCo counts during (or before) a skill
// lands in that skill's report once, and not in the next one's.
TEST(RegraspTest, PhysicsWarningsLandInTheReportOnce) {
  Fixation f;
  Executor exec(Cell()->model());
  f.sim.TakeWarnings();
  const ExecutionReport clean = exec.ExecuteRegrasp(f.sim, Arm::kLeft, f.Far());
  ASSERT_TRUE(clean.completed) << clean.failure;
  EXPECT_TRUE(clean.physics_warnings.empty()) << clean.physics_warnings.front();
  f.sim.data()->warning[mjWARN_BADQACC].number += 2;
  const ExecutionReport warned = exec.ExecuteRegrasp(f.sim, Arm::kLeft, *f.set.Feasible().front());
  ASSERT_EQ(warned.physics_warnings.size(), 1u);
  EXPECT_EQ(warned.physics_warnings[0].rfind("mjWARN_BADQACC x2", 0), 0u)
      << warned.physics_warnings[0];
  const ExecutionReport after = exec.ExecuteRegrasp(f.sim, Arm::kLeft, f.Far());
  EXPECT_TRUE(after.physics_warnings.empty());
}

// The two physics modes (ExecutorOptions::physics) play the same candidates to the same judged
// outcome: a few regrasps of either arm and a tool pick, hand-over and return, each pair from
// the same state. Tolerance of the final TCP pose between the modes: 2 mm and 0.5 deg (measured
// over 200 regrasps and 132 tool skills: at most 0.3 mm on a regrasp, 0.7 mm after a hand-over,
// bench/RESULTS.md). Hybrid really ran kinematically, and with fewer dynamics steps.
void ExpectStandFull(const sim::Sim& s, const Executor& exec, int except);

struct ModePair {
  ExecutorOptions full_options, hybrid_options;
  ModePair(std::uint64_t seed = 1) {
    full_options.physics = PhysicsMode::kFull;
    full_options.seed = hybrid_options.seed = seed;
  }
};

void ExpectSameOutcome(const ExecutionReport& full, const sim::Sim& full_sim,
                       const ExecutionReport& hybrid, const sim::Sim& hybrid_sim, int tcp_site,
                       const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(full.completed, hybrid.completed) << full.failure << " | " << hybrid.failure;
  EXPECT_EQ(full.failure, hybrid.failure);
  EXPECT_EQ(full.held, hybrid.held);
  EXPECT_EQ(full.unexpected_contacts, hybrid.unexpected_contacts);
  EXPECT_EQ(full.knocked, hybrid.knocked);
  EXPECT_EQ(full.kinematic_steps, 0);
  EXPECT_GT(hybrid.kinematic_steps, 0);
  EXPECT_LT(hybrid.physics_steps, full.physics_steps);
  const Pose a = sim::SitePose(full_sim.data(), tcp_site);
  const Pose b = sim::SitePose(hybrid_sim.data(), tcp_site);
  EXPECT_LE(robot::PositionError(a, b), 2e-3);
  EXPECT_LE(robot::RotationError(a, b), 0.5 * M_PI / 180.0);
}

TEST(PhysicsModeTest, HybridAndFullRegraspsAgree) {
  const mjModel* m = Cell()->model();
  for (Arm arm : {Arm::kLeft, Arm::kRight}) {
    sim::Sim full_sim(Cell()), hybrid_sim(Cell()), before(Cell());
    full_sim.ResetToKeyframe("fixation");
    const CandidateSet set = grasp::GenerateCandidates(m, full_sim.data(), arm, 5);
    const auto feasible = set.Feasible();
    ASSERT_FALSE(feasible.empty());
    const ModePair modes(5);
    Executor full(m, modes.full_options), hybrid(m, modes.hybrid_options);
    Rng rng(DeriveSeed(5, 0, "test.physics_modes"));
    for (int k = 0; k < 2; ++k) {
      const GraspCandidate& c = *feasible[rng.UniformInt(feasible.size())];
      const sim::State start = full_sim.Save();
      hybrid_sim.Restore(start);
      const ExecutionReport rf = full.ExecuteRegrasp(full_sim, arm, c);
      const ExecutionReport rh = hybrid.ExecuteRegrasp(hybrid_sim, arm, c);
      full_sim.Forward();
      hybrid_sim.Forward();
      const std::string what =
          std::string(robot::ArmName(arm)) + " regrasp to candidate " + std::to_string(c.id);
      ExpectSameOutcome(rf, full_sim, rh, hybrid_sim, full.arm(arm).tcp_site(), what);
      // the judge's verdict for every instruction
      for (Direction dir :
           {Direction::kLeft, Direction::kRight, Direction::kUp, Direction::kDown}) {
        const auto e = judge::MakeFixationExpectation(set, dir);
        before.Restore(start);
        const bool ok_full = judge::JudgeFixationStep(before, full_sim, e, &rf).success;
        before.Restore(start);
        const bool ok_hybrid = judge::JudgeFixationStep(before, hybrid_sim, e, &rh).success;
        EXPECT_EQ(ok_full, ok_hybrid) << what << ", direction " << static_cast<int>(dir);
      }
    }
  }
}

// Hybrid mode freezes the other arm with the extrusion it holds for the whole regrasp (they
// rest and touch nothing the skill moves): their joints are exactly where they were, while the
// regrasping arm moved. (A left-arm regrasp from the keyframe wakes the right arm 6 ms in: the
// lying extrusion, eased by the opening gripper, touches the standing one.)
TEST(PhysicsModeTest, HybridHoldsTheOtherArmAndItsPieceStill) {
  const mjModel* m = Cell()->model();
  const Arm arm = Arm::kRight, other = Arm::kLeft;
  sim::Sim sim(Cell());
  sim.ResetToKeyframe("fixation");
  const CandidateSet set = grasp::GenerateCandidates(m, sim.data(), arm, 5);
  ASSERT_FALSE(set.Feasible().empty());
  Executor hybrid(m, ModePair(5).hybrid_options);
  const int piece = grasp::HeldBody(m, sim.data(), hybrid.arm(other));
  ASSERT_GE(piece, 0);
  std::vector<int> still_adr;  // qpos of the other arm's subtree and of its piece
  std::vector<int> bodies = hybrid.arm(other).subtree_bodies();
  bodies.push_back(piece);
  for (int b : bodies) {
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      const int n = m->jnt_type[j] == mjJNT_FREE ? 7 : 1;
      for (int k = 0; k < n; ++k) still_adr.push_back(m->jnt_qposadr[j] + k);
    }
  }
  std::vector<double> at;
  for (int a : still_adr) at.push_back(sim.data()->qpos[a]);
  const robot::VecX q0 = hybrid.arm(arm).Get(sim.data()->qpos);
  const ExecutionReport r = hybrid.ExecuteRegrasp(sim, arm, *set.Feasible().back());
  ASSERT_TRUE(r.completed) << r.failure;
  EXPECT_GT((hybrid.arm(arm).Get(sim.data()->qpos) - q0).norm(), 1e-3);
  for (std::size_t i = 0; i < still_adr.size(); ++i) {
    EXPECT_EQ(sim.data()->qpos[still_adr[i]], at[i])
        << robot::ArmName(arm) << " regrasp, qpos[" << still_adr[i] << "] moved by "
        << sim.data()->qpos[still_adr[i]] - at[i];
  }
}

TEST(PhysicsModeTest, HybridAndFullToolPickHandOverAndReturnAgree) {
  const mjModel* m = Cell()->model();
  const ModePair modes;
  Executor full(m, modes.full_options), hybrid(m, modes.hybrid_options);
  const int tcp = full.arm(Executor::kToolArm).tcp_site();
  sim::Sim full_sim(Cell()), hybrid_sim(Cell());
  full_sim.ResetToKeyframe("tools");
  const int slot = 4;
  auto both = [&](const std::string& what, auto&& skill) {
    hybrid_sim.Restore(full_sim.Save());
    const ExecutionReport rf = skill(full, full_sim);
    const ExecutionReport rh = skill(hybrid, hybrid_sim);
    full_sim.Forward();
    hybrid_sim.Forward();
    ExpectSameOutcome(rf, full_sim, rh, hybrid_sim, tcp, what);
    EXPECT_EQ(judge::JudgeToolStep(full_sim, slot).success,
              judge::JudgeToolStep(hybrid_sim, slot).success)
        << what;
    return rf;
  };
  ASSERT_TRUE(both("pick", [&](Executor& e, sim::Sim& s) { return e.PickTool(s, slot); }).held);
  ASSERT_TRUE(both("hand over", [](Executor& e, sim::Sim& s) { return e.HandOver(s); }).held);
  ASSERT_TRUE(
      both("return", [&](Executor& e, sim::Sim& s) { return e.ReturnTool(s, slot); }).completed);
  ExpectStandFull(hybrid_sim, hybrid, -1);
}

// A blocked motion or a missed pick is a fault of the motion itself: the hybrid mode plays the
// whole skill in dynamics, no kinematic step at all.
TEST(PhysicsModeTest, MotionFaultsPlayInDynamics) {
  for (FaultKind kind : {FaultKind::kBlockedMotion, FaultKind::kMissedPick}) {
    Fixation f;
    Executor exec(Cell()->model());
    FaultSpec fault;
    fault.kind = kind;
    const ExecutionReport rep = exec.ExecuteRegrasp(f.sim, Arm::kLeft, f.Far(), fault);
    EXPECT_EQ(rep.kinematic_steps, 0) << FaultKindName(kind);
    EXPECT_GT(rep.physics_steps, 0) << FaultKindName(kind);
  }
}

class FaultTest : public ::testing::TestWithParam<FaultKind> {};

TEST_P(FaultTest, EachInjectedFaultProducesItsFailureAndTheJudgeSeesIt) {
  Fixation f;
  const GraspCandidate& c = f.Far();
  FaultSpec fault;
  fault.kind = GetParam();
  if (fault.kind == FaultKind::kWrongCandidate) {
    // a substitute on the other side of the current grasp
    for (const auto* o : f.set.Feasible()) {
      if ((o->p_I.x() - f.set.p_I_current.x()) * (c.p_I.x() - f.set.p_I_current.x()) < 0 &&
          std::abs(o->p_I.x() - f.set.p_I_current.x()) > 0.02) {
        fault.substitute = *o;
        break;
      }
    }
    if (!fault.substitute) GTEST_SKIP() << "no feasible candidate on the other side";
  }
  Executor exec(Cell()->model());
  const ExecutionReport rep = exec.ExecuteRegrasp(f.sim, Arm::kLeft, c, fault);
  EXPECT_EQ(rep.fault_injected, fault.kind);
  const auto e = judge::MakeFixationExpectation(f.set, f.TowardsFar());
  const auto j = judge::JudgeFixationStep(f.before, f.sim, e, &rep);
  EXPECT_FALSE(j.success) << "the judge missed " << FaultKindName(fault.kind);
  switch (fault.kind) {
    case FaultKind::kGraspSlip:
    case FaultKind::kMissedPick:
      EXPECT_FALSE(rep.held);
      EXPECT_FALSE(j.held);
      break;
    case FaultKind::kBlockedMotion:
      EXPECT_FALSE(rep.completed);
      EXPECT_FALSE(j.held);
      break;
    case FaultKind::kWrongCandidate:
      EXPECT_EQ(rep.executed_candidate, fault.substitute->id);
      EXPECT_TRUE(rep.held);
      EXPECT_FALSE(j.direction_ok);
      break;
    case FaultKind::kNone:
      break;
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, FaultTest,
                         ::testing::Values(FaultKind::kGraspSlip, FaultKind::kMissedPick,
                                           FaultKind::kBlockedMotion, FaultKind::kWrongCandidate),
                         [](const auto& info) { return std::string(FaultKindName(info.param)); });

class ToolTest : public ::testing::TestWithParam<int> {};

TEST_P(ToolTest, PickAndHandOverKeepsTheDriverInTheGripper) {
  const int slot = GetParam();
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  Executor exec(Cell()->model());
  const ExecutionReport pick = exec.PickTool(s, slot);
  ASSERT_TRUE(pick.completed) << pick.failure;
  EXPECT_TRUE(pick.held);
  const ExecutionReport hand = exec.HandOver(s);
  ASSERT_TRUE(hand.completed) << hand.failure;
  EXPECT_TRUE(hand.held);
  EXPECT_FALSE(hand.Faulted());
  const auto j = judge::JudgeToolStep(s, slot);
  EXPECT_TRUE(j.success) << j.reason;
  // any other slot is judged wrong
  EXPECT_FALSE(judge::JudgeToolStep(s, (slot + 1) % 6).success);
}

INSTANTIATE_TEST_SUITE_P(Slots, ToolTest, ::testing::Range(0, 6));

TEST(ToolFaultTest, MissedPickLeavesTheGripperEmptyAndReturnToolRestoresTheStand) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  Executor exec(Cell()->model());
  FaultSpec missed;
  missed.kind = FaultKind::kMissedPick;
  const ExecutionReport pick = exec.PickTool(s, 2, missed);
  EXPECT_FALSE(pick.held);
  EXPECT_FALSE(judge::JudgeToolStep(s, 2).in_gripper);

  sim::Sim t(Cell());
  t.ResetToKeyframe("tools");
  ASSERT_TRUE(exec.PickTool(t, 2).held);
  const ExecutionReport back = exec.ReturnTool(t, 2);
  ASSERT_TRUE(back.completed) << back.failure;
  const mjModel* m = Cell()->model();
  const int body = mj_name2id(m, mjOBJ_BODY, "driver_3");
  const int site = mj_name2id(m, mjOBJ_SITE, "slot_2");
  t.Forward();
  EXPECT_LT((Vec3(t.data()->xpos + 3 * body) - Vec3(t.data()->site_xpos + 3 * site)).norm(), 0.01);
}

// Every driver in its slot (within 1 cm of the slot site), `except` aside.
void ExpectStandFull(const sim::Sim& s, const Executor& exec, int except = -1) {
  const mjModel* m = s.model();
  for (const auto& t : exec.tools()) {
    if (t.slot == except) continue;
    const int site = mj_name2id(m, mjOBJ_SITE, t.slot_site.c_str());
    EXPECT_LT((Vec3(s.data()->xpos + 3 * t.body) - Vec3(s.data()->site_xpos + 3 * site)).norm(),
              0.01)
        << t.name;
  }
}

// A corrective tool step: the driver handed over (the hand pitched towards the worker) goes back
// into its slot, from the near and the far end of the stand, and the next one is picked clean.
class ReturnTest : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(ReturnTest, HandedOverDriverGoesBackAndTheNextIsPickedWithoutContact) {
  const auto [held, next] = GetParam();
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  Executor exec(Cell()->model());
  ASSERT_TRUE(exec.PickTool(s, held).held);
  ASSERT_TRUE(exec.HandOver(s).completed);
  const ExecutionReport back = exec.ReturnTool(s, held);
  ASSERT_TRUE(back.completed) << back.failure;
  EXPECT_FALSE(back.held);
  EXPECT_FALSE(back.Faulted()) << (back.unexpected_contacts.empty()
                                       ? back.knocked.front()
                                       : back.unexpected_contacts.front());
  s.Forward();
  ExpectStandFull(s, exec);
  const ExecutionReport pick = exec.PickTool(s, next);
  ASSERT_TRUE(pick.completed) << pick.failure;
  EXPECT_TRUE(pick.held);
  EXPECT_FALSE(pick.Faulted()) << (pick.unexpected_contacts.empty()
                                       ? pick.knocked.front()
                                       : pick.unexpected_contacts.front());
  s.Forward();
  ExpectStandFull(s, exec, next);
}

INSTANTIATE_TEST_SUITE_P(Slots, ReturnTest, ::testing::Values(std::pair{5, 0}, std::pair{0, 4}),
                         [](const auto& info) {
                           return "from" + std::to_string(info.param.first) + "to" +
                                  std::to_string(info.param.second);
                         });

TEST(ToolTest, PickWithADriverInTheGripperStopsBeforeMoving) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  Executor exec(Cell()->model());
  ASSERT_TRUE(exec.PickTool(s, 1).held);
  const ExecutionReport second = exec.PickTool(s, 3);
  EXPECT_FALSE(second.completed);
  EXPECT_EQ(second.failure, "the gripper already holds driver_2_5");
  EXPECT_EQ(second.failure_kind, FailureKind::kOther);
  EXPECT_EQ(second.physics_steps, 0);
}

// Consecutive right-arm regrasps of the standing piece (a trial's steps, random feasible
// candidates) keep a two-finger hold without contact.
TEST(RightArmRegraspTest, ConsecutiveRegraspsOfTheStandingPieceKeepTheHold) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("fixation");
  const mjModel* m = Cell()->model();
  const int piece = mj_name2id(m, mjOBJ_BODY, "extrusion_200");
  const CandidateSet set = grasp::GenerateCandidates(m, s.data(), Arm::kRight, 11);
  const auto feasible = set.Feasible();
  ASSERT_FALSE(feasible.empty());
  ExecutorOptions o;
  o.seed = 11;
  Executor exec(m, o);
  Rng rng(DeriveSeed(11, 0, "test.right_regrasp"));
  for (int k = 0; k < 3; ++k) {
    const GraspCandidate& c = *feasible[rng.UniformInt(feasible.size())];
    const ExecutionReport rep = exec.ExecuteRegrasp(s, Arm::kRight, c);
    ASSERT_TRUE(rep.completed) << "step " << k << ", candidate " << c.id << ": " << rep.failure;
    s.Forward();
    EXPECT_TRUE(PadsHold(m, s.data(), exec.arm(Arm::kRight), piece))
        << "step " << k << ", candidate " << c.id;
    EXPECT_FALSE(rep.Faulted()) << "step " << k << ", candidate " << c.id;
  }
}

}  // namespace
}  // namespace replanbench::skills
