#include "replanbench/skills/judge.h"

#include <gtest/gtest.h>

#include "skills_fixture.h"

namespace replanbench::skills {
namespace {

using grasp::CandidateSet;
using grasp::GraspCandidate;
using testing::Cell;

TEST(SelectionValidityTest, DirectionAndDistanceRule) {
  CandidateSet set;
  set.arm = std::string("left");
  set.piece = std::string("p");
  set.p_I_current = Vec3(0, 0, 0);
  auto add = [&](int id, double x_I) {
    GraspCandidate c;
    c.id = id;
    c.stage = grasp::Stage::kPlannable;
    c.X_WT = Pose::Identity();
    c.X_WT.translation() = Vec3(0, x_I, 0);  // y_W = x_I (robot's left)
    set.all.push_back(c);
  };
  add(0, 0.10);
  add(1, 0.005);
  add(2, -0.10);
  add(3, 0.08);
  const auto e = judge::MakeFixationExpectation(set, Direction::kLeft);
  EXPECT_NEAR(e.travel_range, 0.20, 1e-12);
  auto r = judge::SelectionValidity(set, {0, 3, 1}, e);
  EXPECT_TRUE(r.verdicts[0].valid);
  EXPECT_TRUE(r.verdicts[1].valid);
  EXPECT_FALSE(r.verdicts[2].valid);  // 5 mm < 10 % of 200 mm
  EXPECT_FALSE(r.all_valid);
  r = judge::SelectionValidity(set, {0, 3, 99}, e);
  EXPECT_FALSE(r.verdicts[2].exists);
  EXPECT_FALSE(r.all_valid);
  const auto right = judge::MakeFixationExpectation(set, Direction::kRight);
  EXPECT_TRUE(judge::SelectionValidity(set, {2}, right).all_valid);
  EXPECT_FALSE(judge::SelectionValidity(set, {0}, right).all_valid);
}

// With no feasible travel along an axis, the range is the floor.
TEST(TravelRangeTest, IsFlooredAtTheMinimum) {
  CandidateSet set;
  set.p_I_current = Vec3::Zero();
  EXPECT_EQ(judge::TravelRange(set, 1), judge::kMinTravelRange);
}

TEST(JudgeFixationStepTest, NoMotionIsNotASuccessAndAReportedContactFailsIt) {
  sim::Sim before(Cell()), after(Cell());
  before.ResetToKeyframe("fixation");
  after.ResetToKeyframe("fixation");
  const CandidateSet set = grasp::GenerateCandidates(Cell()->model(), before.data(), Arm::kLeft, 3);
  const auto e = judge::MakeFixationExpectation(set, Direction::kLeft);
  const auto still = judge::JudgeFixationStep(before, after, e);
  EXPECT_FALSE(still.success);
  EXPECT_FALSE(still.distance_ok);
  EXPECT_NEAR(still.displacement, 0.0, 1e-9);
  ExecutionReport touched;
  touched.unexpected_contacts.push_back("LARM_JOINT4_Link vs bench_top");
  EXPECT_FALSE(judge::JudgeFixationStep(before, after, e, &touched).no_unexpected_contact);
}

TEST(JudgeToolStepTest, TheUntouchedStandHandsNothingOver) {
  sim::Sim s(Cell());
  s.ResetToKeyframe("tools");
  for (int slot = 0; slot < 6; ++slot) {
    const auto j = judge::JudgeToolStep(s, slot);
    EXPECT_FALSE(j.success) << slot;
    EXPECT_FALSE(j.in_gripper) << slot;
    EXPECT_TRUE(j.others_in_stand) << slot;
  }
}

}  // namespace
}  // namespace replanbench::skills
