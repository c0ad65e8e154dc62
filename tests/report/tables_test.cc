// The table registry: every table once, each builder naming its table as the registry does.
#include <gtest/gtest.h>

#include <set>

#include "hand_made_run.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

TEST(TablesTest, TheRegistryListsEveryTableOnceAndAllFollowsIt) {
  std::set<std::string> ids;
  for (const TableEntry& e : TableRegistry()) EXPECT_TRUE(ids.insert(e.id).second) << e.id;
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", store::CorrectionMode::kFull);
  testing::AddEpisode(&run, c, 1, "SSESS");
  const ReportTables tables = BuildTables(run);
  const std::vector<const Table*> all = tables.All();
  ASSERT_EQ(all.size(), TableRegistry().size());
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i]->id, TableRegistry()[i].id);
}

}  // namespace
}  // namespace replanbench::report
