// The paper's tables on a hand-made run: Table 3's rows and cells, and its marked cells.
#include <gtest/gtest.h>

#include "hand_made_run.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

using store::CorrectionMode;

TEST(PaperTablesTest, Table3HasThePapersRowsAndMarksAnIncompleteCell) {
  EXPECT_STREQ(Table3RowLabel(CorrectionMode::kNone), "w/o Both (Baseline)");
  EXPECT_STREQ(Table3RowLabel(CorrectionMode::kFull), "Full (Internal + External)");
  RunData run;
  const ConfigRow full = testing::AddCell(&run, "synthetic:o4-mini", CorrectionMode::kFull);
  const ConfigRow none = testing::AddCell(&run, "synthetic:o4-mini", CorrectionMode::kNone);
  testing::AddEpisode(&run, full, 1, "SSSSS");
  testing::AddEpisode(&run, none, 1, "SSE..");
  testing::AddEpisode(&run, none, 2, "SSSSS");  // full never started trial 2: missing
  const nlohmann::json t3 = ToJson(BuildTables(run).table3);
  ASSERT_EQ(t3["rows"].size(), 5u);  // four correction rows and the latency row
  EXPECT_EQ(t3["rows"][0]["Correction Modules"], "w/o Both (Baseline)");
  const std::string none_task = t3["rows"][0]["o4-mini [synthetic] / Task Succ."];
  EXPECT_EQ(none_task.rfind("70% ", 0), 0u) << none_task;  // 7 of 10 steps
  const std::string full_task = t3["rows"][3]["o4-mini [synthetic] / Task Succ."];
  EXPECT_NE(full_task.find("(incomplete)"), std::string::npos) << full_task;
  EXPECT_EQ(none_task.find("(incomplete)"), std::string::npos) << none_task;
}

}  // namespace
}  // namespace replanbench::report
