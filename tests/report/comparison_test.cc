// The paper comparison: the published values load, and each gets a row.
#include <gtest/gtest.h>

#include "hand_made_run.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

TEST(ComparisonTest, EveryPublishedValueHasARowAndAFindingsTableIsBuilt) {
  EXPECT_EQ(PaperValues().size(), 29u);
  RunData run;
  const ConfigRow c =
      testing::AddCell(&run, "synthetic:o4-mini", store::CorrectionMode::kNone, "table3");
  testing::AddEpisode(&run, c, 1, "SSSSS");
  const ReportTables tables = BuildTables(run);
  const nlohmann::json j = ToJson(tables.comparison);
  ASSERT_EQ(j["rows"].size(), PaperValues().size());
  int found = 0;
  for (const auto& row : j["rows"]) {
    if (row["Quantity"] != "o4-mini, w/o Both (Baseline), Task Succ.") continue;
    ++found;
    EXPECT_EQ(row["This run"], "5/5 (100%)");
  }
  EXPECT_EQ(found, 1);
  EXPECT_EQ(tables.findings.id, "paper_findings");
}

}  // namespace
}  // namespace replanbench::report
