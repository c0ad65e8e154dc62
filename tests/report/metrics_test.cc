// Metrics on hand-made steps: Task and Selection Success, and the rescoring of a continued run.
#include "replanbench/report/metrics.h"

#include <gtest/gtest.h>

#include "hand_made_run.h"

namespace replanbench::report {
namespace {

TEST(MetricsTest, TaskSuccessNeedsTheJudgeAndUnreachedStepsFail) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", store::CorrectionMode::kFull);
  testing::AddEpisode(&run, c, 1, "SE...");
  const EpisodeRow& e = run.episodes[0];
  EXPECT_TRUE(StepTaskSuccess(e.steps[0]));
  EXPECT_FALSE(StepTaskSuccess(e.steps[1]));
  EXPECT_FALSE(StepTaskSuccess(e.steps[2]));      // not reached
  EXPECT_TRUE(StepSelectionSuccess(e.steps[1]));  // a valid selection whose execution failed
  const std::vector<CellMetrics> cells = ComputeCellMetrics(run);
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].task.n, 5);
  EXPECT_EQ(cells[0].task.successes, 1);
  EXPECT_EQ(cells[0].selection.n, 2);  // over the reached steps
}

TEST(MetricsTest, RescoringEndsAContinuedEpisodeAtItsFirstFailure) {
  RunData run;
  ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", store::CorrectionMode::kFull);
  run.configs[c.key].continues_after_failure = true;
  testing::AddEpisode(&run, c, 1, "SESSS");
  const RunData ends = Rescore(run, Scoring::kEpisodeEnds);
  ASSERT_EQ(ends.episodes.size(), 1u);
  EXPECT_FALSE(ends.episodes[0].steps[2].recorded);
  EXPECT_EQ(Rescore(run, Scoring::kEpisodeContinues).episodes[0].steps[2].outcome,
            store::Outcome::kSuccess);
}

}  // namespace
}  // namespace replanbench::report
