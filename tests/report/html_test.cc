// report.html on a hand-made run: the incomplete-run banner and every table of the registry.
#include <gtest/gtest.h>

#include "hand_made_run.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

TEST(HtmlTest, AnIncompleteRunHasItsBannerAndEveryTable) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", store::CorrectionMode::kFull);
  testing::AddEpisode(&run, c, 1, "SSSSS");
  std::string html = RenderHtml(run, BuildTables(run), ReportOptions{});
  EXPECT_EQ(html.find("incomplete-banner"), std::string::npos);
  for (const TableEntry& e : TableRegistry()) {
    EXPECT_NE(html.find(std::string("id=\"tbl-") + e.id + "\""), std::string::npos) << e.id;
  }
  run.statuses.push_back({"k/x#0", c.key, "table3/trial_9", 0, false});
  run.incomplete_episodes = 1;
  html = RenderHtml(run, BuildTables(run), ReportOptions{});
  EXPECT_NE(html.find("id=\"incomplete-banner\""), std::string::npos);
  EXPECT_NE(html.find("1 incomplete and 0 missing"), std::string::npos);
}

}  // namespace
}  // namespace replanbench::report
