// Every way a skill stops early reports its FailureKind beside its text, and the kind agrees with
// the words of the text (a reader of either sees the same cause).
#include "stops.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <string>

#include "replanbench/grasp/candidates.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"
#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using grasp::GraspCandidate;

using testing::Cell;

// The cause the words of a stopped skill's text name, first match wins: the reading the
// failure-causes table gives a text with no kind beside it.
FailureKind KindByWords(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto has = [&text](const char* w) { return text.find(w) != std::string::npos; };
  if (has("no ik")) return FailureKind::kIk;
  if (has("planning failed")) return FailureKind::kNoPlan;
  if (has("grasp_slip") || has("dropped")) return FailureKind::kDrop;
  if (has("missed_pick") || has("holds no") || has("no driver in the gripper") ||
      has("nothing picked")) {
    return FailureKind::kNoHold;
  }
  if (has("wrong_candidate")) return FailureKind::kWrongCandidate;
  if (has("unexpected contact") || has("blocked") || has("knocked") || has("collision")) {
    return FailureKind::kCollision;
  }
  return FailureKind::kOther;  // a stopped skill did not complete its motion
}

TEST(StopsTest, EveryStopsKindIsTheOneItsWordsName) {
  for (const StopReason& s : stops::kAll) {
    EXPECT_NE(s.kind, FailureKind::kNone) << s.text;
    EXPECT_EQ(KindByWords(std::string(s.text)), s.kind) << s.text;
    // the detail a stop may carry (a driver's name, a slot, the planner's error) changes nothing
    EXPECT_EQ(KindByWords(std::string(s.text) + "driver_2_5"), s.kind) << s.text;
    EXPECT_EQ(KindByWords(std::string(s.text) + "plan: invalid_goal: goal collides: a vs b"),
              s.kind)
        << s.text;
  }
  const auto texts = [] {
    std::vector<std::string_view> t;
    for (const StopReason& s : stops::kAll) t.push_back(s.text);
    std::sort(t.begin(), t.end());
    return t;
  }();
  EXPECT_EQ(std::adjacent_find(texts.begin(), texts.end()), texts.end()) << "two stops, one text";
}

void ExpectStop(const ExecutionReport& rep, const StopReason& why, const std::string& detail = "") {
  EXPECT_FALSE(rep.completed);
  EXPECT_EQ(rep.failure_kind, why.kind) << rep.failure;
  if (detail == "*") {
    EXPECT_EQ(rep.failure.rfind(why.text, 0), 0u) << rep.failure;
  } else {
    EXPECT_EQ(rep.failure, std::string(why.text) + detail);
  }
  EXPECT_EQ(KindByWords(rep.failure), rep.failure_kind) << rep.failure;
}

struct FixationCell {
  sim::Sim sim{Cell()};
  grasp::CandidateSet set;
  FixationCell() {
    sim.ResetToKeyframe("fixation");
    set = grasp::GenerateCandidates(Cell()->model(), sim.data(), Arm::kLeft, 3);
  }
};

TEST(StopsTest, ACompletedRegraspReportsNoStop) {
  FixationCell f;
  ASSERT_FALSE(f.set.Feasible().empty());
  Executor exec(Cell()->model());
  const ExecutionReport rep = exec.ExecuteRegrasp(f.sim, Arm::kLeft, *f.set.Feasible().front());
  ASSERT_TRUE(rep.completed) << rep.failure;
  EXPECT_EQ(rep.failure, "");
  EXPECT_EQ(rep.failure_kind, FailureKind::kNone);
}

TEST(StopsTest, ARegraspWithNothingInTheGripperIsNoHold) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  Executor exec(Cell()->model());
  FixationCell f;
  ExpectStop(exec.ExecuteRegrasp(s, Arm::kLeft, *f.set.Feasible().front()), stops::kNoPieceHeld);
}

TEST(StopsTest, ARegraspToAnUnreachableTargetIsIk) {
  FixationCell f;
  GraspCandidate c = *f.set.Feasible().front();
  c.q_grasp = c.q_pregrasp = robot::VecX();  // solve IK for the target, 3 m above the piece
  c.X_WT.translation() += Vec3(0, 0, 3.0);
  c.X_WT_pre.translation() += Vec3(0, 0, 3.0);
  Executor exec(Cell()->model());
  ExpectStop(exec.ExecuteRegrasp(f.sim, Arm::kLeft, c), stops::kIkCandidate);
}

TEST(StopsTest, ARegraspToAnUnreachablePregraspIsIk) {
  FixationCell f;
  GraspCandidate c = *f.set.Feasible().front();
  c.q_grasp = c.q_pregrasp = robot::VecX();
  c.X_WT_pre.translation() += Vec3(0, 0, 3.0);
  Executor exec(Cell()->model());
  ExpectStop(exec.ExecuteRegrasp(f.sim, Arm::kLeft, c), stops::kIkPregrasp);
}

TEST(StopsTest, ARegraspWhosePlanIsRefusedIsNoPlan) {
  FixationCell f;
  GraspCandidate c = *f.set.Feasible().front();
  Executor exec(Cell()->model());
  // a pre-grasp beyond the joint limits: the planner refuses the goal
  c.q_pregrasp = exec.arm(Arm::kLeft).upper() + robot::VecX::Constant(c.q_grasp.size(), 0.5);
  const ExecutionReport rep = exec.ExecuteRegrasp(f.sim, Arm::kLeft, c);
  ExpectStop(rep, stops::kPlanningFailed, "*");
  EXPECT_NE(rep.failure.find("invalid_goal"), std::string::npos) << rep.failure;
}

TEST(StopsTest, AnInjectedBlockedMotionIsCollision) {
  FixationCell f;
  FaultSpec fault;
  fault.kind = FaultKind::kBlockedMotion;
  Executor exec(Cell()->model());
  const ExecutionReport rep =
      exec.ExecuteRegrasp(f.sim, Arm::kLeft, *f.set.Feasible().front(), fault);
  ExpectStop(rep, stops::kMotionBlocked);
  EXPECT_EQ(rep.fault_injected, FaultKind::kBlockedMotion);
}

TEST(StopsTest, ToolSkillsWithoutADriverAreNoHoldOrOther) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  Executor exec(Cell()->model());
  ExpectStop(exec.HandOver(s), stops::kNoDriverHeld);
  ExpectStop(exec.ReturnTool(s, 2), stops::kNoDriverHeld);
  ExpectStop(exec.PickTool(s, 99), stops::kNoDriverInSlot, "99");
}

TEST(StopsTest, APickOutOfReachIsIk) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  ExecutorOptions o;
  o.tool_grasp_height = 3.0;  // m above the driver
  Executor exec(Cell()->model(), o);
  const ExecutionReport rep = exec.PickTool(s, 2);
  ExpectStop(rep, stops::kIkPick);
  EXPECT_EQ(rep.physics_steps, 0);
}

TEST(StopsTest, APickWhoseApproachIsOutOfReachIsIk) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  ExecutorOptions o;
  o.tool_approach_distance = 3.0;  // m above the grasp
  Executor exec(Cell()->model(), o);
  ExpectStop(exec.PickTool(s, 2), stops::kIkAboveDriver);
}

}  // namespace
}  // namespace replanbench::skills
