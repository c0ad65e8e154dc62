// The report's own tables on a hand-made run: failure causes read the stored failure kind.
#include <gtest/gtest.h>

#include "hand_made_run.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

using store::CorrectionMode;

TEST(DiagnosticsTest, FailureCausesCountTheStoredKinds) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", CorrectionMode::kNone);
  testing::AddEpisode(&run, c, 1, "SE...", FailureKind::kDrop);
  testing::AddEpisode(&run, c, 2, "E....", FailureKind::kIk);
  const nlohmann::json causes = ToJson(BuildTables(run).failure_causes);
  std::map<std::string, std::string> counts;
  for (const auto& row : causes["rows"]) {
    counts[row["cause"].get<std::string>()] = row["steps"].get<std::string>();
  }
  EXPECT_EQ(counts["execution_failed:drop"], "1") << causes.dump();
  EXPECT_EQ(counts["execution_failed:ik"], "1") << causes.dump();
  EXPECT_EQ(counts["not_reached"], "7") << causes.dump();
}

TEST(DiagnosticsTest, MetricsCountEveryStepOfACell) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", CorrectionMode::kFull);
  testing::AddEpisode(&run, c, 1, "SSSSS");
  testing::AddEpisode(&run, c, 2, "SSSE.");
  const nlohmann::json metrics = ToJson(BuildTables(run).metrics);
  ASSERT_EQ(metrics["rows"].size(), 1u);
  EXPECT_EQ(metrics["rows"][0]["Steps"], "10") << metrics.dump();
}

}  // namespace
}  // namespace replanbench::report
