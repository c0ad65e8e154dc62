// The typed failure of an attempt: injected faults map to their kinds, the priority order of
// the failure-causes table picks one kind, and the judge decides off_target / other / none.
#include "replanbench/loop/failure.h"

#include <gtest/gtest.h>

namespace replanbench::loop {
namespace {

using K = FailureKind;

TEST(FailureTest, InjectedFaultsHaveTheirKinds) {
  EXPECT_EQ(InjectedFailureKind(FaultKind::kGraspSlip), K::kDrop);
  EXPECT_EQ(InjectedFailureKind(FaultKind::kMissedPick), K::kNoHold);
  EXPECT_EQ(InjectedFailureKind(FaultKind::kWrongCandidate), K::kWrongCandidate);
  EXPECT_EQ(InjectedFailureKind(FaultKind::kBlockedMotion), K::kCollision);
  EXPECT_EQ(InjectedFailureKind(FaultKind::kNone), K::kNone);
}

TEST(FailureTest, TheFirstKindInPriorityOrderWins) {
  // the skill's stop before the injected fault before the contacts
  EXPECT_EQ(FirstFailureKind({K::kCollision, K::kDrop, K::kIk}), K::kIk);
  EXPECT_EQ(FirstFailureKind({K::kCollision, K::kNoPlan}), K::kNoPlan);
  EXPECT_EQ(FirstFailureKind({K::kCollision, K::kNoHold, K::kDrop}), K::kDrop);
  EXPECT_EQ(FirstFailureKind({K::kCollision, K::kWrongCandidate, K::kNoHold}), K::kNoHold);
  EXPECT_EQ(FirstFailureKind({K::kCollision, K::kWrongCandidate}), K::kWrongCandidate);
  EXPECT_EQ(FirstFailureKind({K::kNone, K::kCollision}), K::kCollision);
  // a played grip's kinds after the skills': lost before slipped before pressed too hard
  EXPECT_EQ(FirstFailureKind({K::kGripSlip, K::kCollision}), K::kCollision);
  EXPECT_EQ(FirstFailureKind({K::kGripTooFirm, K::kGripSlip, K::kGripDropped}), K::kGripDropped);
  EXPECT_EQ(FirstFailureKind({K::kGripTooFirm, K::kGripSlip}), K::kGripSlip);
  EXPECT_EQ(FirstFailureKind({K::kGripTooFirm}), K::kGripTooFirm);
  // the judge's kinds and "other" are not execution kinds
  EXPECT_EQ(FirstFailureKind({K::kOther, K::kOffTarget, K::kNone}), K::kNone);
  EXPECT_EQ(FirstFailureKind({}), K::kNone);
}

TEST(FailureTest, TheJudgeDecidesWhenTheExecutionNamesNoKind) {
  // an execution kind stands whatever the judge says
  EXPECT_EQ(AttemptFailureKind(true, K::kDrop, true, true), K::kDrop);
  EXPECT_EQ(AttemptFailureKind(true, K::kNoPlan, false, false), K::kNoPlan);
  EXPECT_EQ(AttemptFailureKind(true, K::kGripSlip, true, false), K::kGripSlip);
  // no kind: the judge's verdict
  EXPECT_EQ(AttemptFailureKind(true, K::kNone, true, false), K::kOffTarget);
  EXPECT_EQ(AttemptFailureKind(true, K::kNone, false, false), K::kOther);
  EXPECT_EQ(AttemptFailureKind(true, K::kNone, true, true), K::kNone);
  EXPECT_EQ(AttemptFailureKind(true, K::kNone, false, std::nullopt), K::kNone);
  // "other" from a skill is not an execution kind: the judge decides
  EXPECT_EQ(AttemptFailureKind(true, K::kOther, false, true), K::kNone);
  // nothing executed: none
  EXPECT_EQ(AttemptFailureKind(false, K::kDrop, false, false), K::kNone);
}

}  // namespace
}  // namespace replanbench::loop
