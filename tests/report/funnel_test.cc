// The funnel table: per arm and stage, the mean, sample SD and range over played fixation steps,
// the paper's count beside each plannable row, and a note when an arm lies outside its range.
#include "replanbench/report/funnel.h"

#include <gtest/gtest.h>

#include "hand_made_run.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

// one fixation episode of `arm` whose steps hold these plannable counts (sampled 100,
// collision-free plannable + 2, reachable plannable + 1)
void AddArmEpisode(RunData* run, const ConfigRow& c, int trial, const std::string& arm,
                   const std::vector<int>& plannable) {
  testing::AddEpisode(run, c, trial, std::string(plannable.size(), 'S'));
  EpisodeRow& e = run->episodes.back();
  e.arm = arm;
  for (std::size_t i = 0; i < plannable.size(); ++i) {
    store::FunnelCounts& f = e.steps[i].funnel;
    f.sampled = 100;
    f.collision_free = plannable[i] + 2;
    f.reachable = plannable[i] + 1;
    f.plannable = plannable[i];
  }
}

TEST(FunnelTest, MeanSdAndRangePerArmAndStage) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "oracle", store::CorrectionMode::kFull);
  AddArmEpisode(&run, c, 1, "left", {10, 14});
  AddArmEpisode(&run, c, 2, "left", {18});
  AddArmEpisode(&run, c, 3, "right", {30, 34});
  const std::vector<ArmFunnel> arms = ComputeFunnel(run);
  ASSERT_EQ(arms.size(), 2u);
  EXPECT_EQ(arms[0].arm, "left");
  EXPECT_EQ(arms[0].plannable.n, 3);
  EXPECT_DOUBLE_EQ(arms[0].plannable.mean, 14.0);
  EXPECT_DOUBLE_EQ(arms[0].plannable.sd, 4.0);  // sample SD of 10, 14, 18
  EXPECT_EQ(arms[0].plannable.min, 10);
  EXPECT_EQ(arms[0].plannable.max, 18);
  EXPECT_DOUBLE_EQ(arms[0].collision_free.mean, 16.0);
  EXPECT_DOUBLE_EQ(arms[0].reachable.mean, 15.0);
  EXPECT_DOUBLE_EQ(arms[0].sampled.sd, 0.0);
  EXPECT_EQ(arms[1].arm, "right");
  EXPECT_DOUBLE_EQ(arms[1].plannable.mean, 32.0);

  const PaperFunnel paper{100, 15.1, 3.3, 10, 20};
  const Table t = BuildFunnelTable(run, paper);
  EXPECT_EQ(t.id, "funnel");
  ASSERT_EQ(t.rows.size(), 8u);  // two arms x four stages
  const auto rows = t.FlatRows();
  EXPECT_EQ(rows[3][0], "left");
  EXPECT_EQ(rows[3][1], "plannable");
  EXPECT_EQ(rows[3][3], "14.0");
  EXPECT_EQ(rows[3][7], "15.1 +- 3.3 (10-20) of 100");
  EXPECT_EQ(rows[0][7], "");
  // the right arm lies outside the paper's range, the left does not
  int outside = 0;
  for (const std::string& n : t.notes) {
    if (n.find("outside the paper's range") == std::string::npos) continue;
    ++outside;
    EXPECT_NE(n.find("right arm"), std::string::npos) << n;
  }
  EXPECT_EQ(outside, 1);
}

TEST(FunnelTest, StepsWithoutAFunnelAreLeftOut) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "oracle", store::CorrectionMode::kFull, "table1");
  testing::AddEpisode(&run, c, 1, "SS.");  // plannable only, and one unreached step
  EXPECT_TRUE(ComputeFunnel(run).empty());
  const Table t = BuildFunnelTable(run, PaperFunnel{100, 15.1, 3.3, 10, 20});
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_NE(t.notes.front().find("No played fixation step"), std::string::npos);
}

TEST(FunnelTest, ThePapersFunnelComesFromThePaperValuesFile) {
  const PaperFunnel& p = PaperFunnelValue();
  EXPECT_EQ(p.samples, 100);
  EXPECT_DOUBLE_EQ(p.mean, 15.1);
  EXPECT_DOUBLE_EQ(p.sd, 3.3);
  EXPECT_EQ(p.min, 10);
  EXPECT_EQ(p.max, 20);
}

}  // namespace
}  // namespace replanbench::report
