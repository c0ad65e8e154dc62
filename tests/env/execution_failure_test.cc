// A skill's report as a failure kind, from hand-built reports: the skill's stop first, then the
// injected fault, then contacts and knocked bodies.
#include "replanbench/env/execution_failure.h"

#include <gtest/gtest.h>

namespace replanbench::env {
namespace {

skills::ExecutionReport Report(FailureKind stop, const std::string& fault, bool contact,
                               bool knocked) {
  skills::ExecutionReport r;
  r.skill = "regrasp";
  r.completed = stop == FailureKind::kNone;
  r.failure_kind = stop;
  r.fault_injected = fault.empty() ? FaultKind::kNone : ParseFaultKind(fault).value();
  if (contact) r.unexpected_contacts = {"LARM_JOINT4_Link vs bench_top"};
  if (knocked) r.knocked = {"driver_3"};
  return r;
}

TEST(ExecutionFailureTest, TheSkillsStopComesFirst) {
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kIk, "grasp_slip", true, true)),
            FailureKind::kIk);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNoPlan, "missed_pick", false, false)),
            FailureKind::kNoPlan);
}

TEST(ExecutionFailureTest, ThenTheInjectedFaultThenContacts) {
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "grasp_slip", true, false)),
            FailureKind::kDrop);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "missed_pick", false, false)),
            FailureKind::kNoHold);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "wrong_candidate", true, false)),
            FailureKind::kWrongCandidate);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "blocked_motion", false, false)),
            FailureKind::kCollision);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "none", true, false)),
            FailureKind::kCollision);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "none", false, true)),
            FailureKind::kCollision);
}

TEST(ExecutionFailureTest, ACleanReportHasNone) {
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "none", false, false)),
            FailureKind::kNone);
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kNone, "", false, false)), FailureKind::kNone);
  // a stop no other kind names is left to the judge (loop::AttemptFailureKind)
  EXPECT_EQ(ReportFailureKind(Report(FailureKind::kOther, "none", false, false)),
            FailureKind::kNone);
}

TEST(ExecutionFailureTest, TheAccountNamesTheStopTheFaultAndContacts) {
  EXPECT_EQ(DescribeReport(Report(FailureKind::kNone, "none", false, false)), "regrasp completed");
  skills::ExecutionReport r = Report(FailureKind::kNoPlan, "missed_pick", true, false);
  r.failure = "planning failed: timeout";
  EXPECT_EQ(DescribeReport(r),
            "regrasp stopped: planning failed: timeout (fault missed_pick) (unexpected contact)");
}

}  // namespace
}  // namespace replanbench::env
