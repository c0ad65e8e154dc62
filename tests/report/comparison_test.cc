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

// A second seed of a cell: the same cell key, another configuration row.
ConfigRow SeedOf(RunData* run, const ConfigRow& c, int seed) {
  ConfigRow s = c;
  s.key = c.key + "#seed" + std::to_string(seed);
  s.seed = seed;
  run->configs[s.key] = s;
  return s;
}

// The recount: three scenarios played under two seeds give three clusters, not six.
TEST(ComparisonTest, ClustersAreScenariosOverSeeds) {
  RunData run;
  const ConfigRow c0 =
      testing::AddCell(&run, "synthetic:o4-mini", store::CorrectionMode::kNone, "table3");
  const ConfigRow c1 = SeedOf(&run, c0, 1);
  for (int trial = 1; trial <= 3; ++trial) {
    testing::AddEpisode(&run, c0, trial, "SSSSS");
    testing::AddEpisode(&run, c1, trial, trial == 3 ? "SE..." : "SSSSS");
    run.episodes.back().key += "#1";
  }
  const auto cells = ComputeCellMetrics(run);
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0].episodes, 6);
  EXPECT_EQ(cells[0].task.n, 30);
  EXPECT_EQ(cells[0].task.successes, 26);
  EXPECT_EQ(cells[0].task.clusters, 3);
}

// One model draw shared by the four correction cells counts once; a modelled latency is an
// input, shown without an interval or a verdict.
TEST(ComparisonTest, ASharedDrawCountsOnceAndAModelledLatencyIsAnInput) {
  RunData run;
  const store::CorrectionMode modes[] = {
      store::CorrectionMode::kNone, store::CorrectionMode::kExternal,
      store::CorrectionMode::kInternal, store::CorrectionMode::kFull};
  for (store::CorrectionMode mode : modes) {
    const ConfigRow c = testing::AddCell(&run, "openai:o4-mini", mode, "table3");
    testing::AddEpisode(&run, c, 1, "SS");
    for (StepRow& s : run.episodes.back().steps) {
      CallRow call;
      call.role = "selection";
      call.model_id = "o4-mini";
      // the step's first selection call: the same request (and draw) in every cell
      call.request_hash = "step" + std::to_string(s.step_index);
      call.latency_s = 10.0 * s.step_index;
      s.attempts[0].calls.push_back(call);
    }
  }
  // one call of its own in the full cell: a retry, a draw of its own
  CallRow retry;
  retry.role = "selection";
  retry.model_id = "o4-mini";
  retry.request_hash = "retry";
  retry.latency_s = 30;
  run.episodes.back().steps[0].attempts[0].calls.push_back(retry);
  const SelectionDraws d = ComputeSelectionDraws(run, "openai:o4-mini", "table3");
  EXPECT_EQ(d.calls, 9);
  EXPECT_EQ(d.draws, 3);
  EXPECT_FALSE(d.modelled);
  EXPECT_DOUBLE_EQ(d.mean_s, 20.0);  // (10 + 20 + 30) / 3, not (4 x 10 + 4 x 20 + 30) / 9
  EXPECT_DOUBLE_EQ(d.sd_s, 10.0);

  RunData synthetic;
  const ConfigRow c =
      testing::AddCell(&synthetic, "synthetic:o4-mini", store::CorrectionMode::kFull, "table3");
  testing::AddEpisode(&synthetic, c, 1, "S");
  CallRow modelled;
  modelled.role = "selection";
  modelled.latency_s = 17.6;
  modelled.latency_modelled = true;
  synthetic.episodes.back().steps[0].attempts[0].calls.push_back(modelled);
  const nlohmann::json j = ToJson(BuildTables(synthetic).comparison);
  int found = 0;
  for (const auto& row : j["rows"]) {
    if (row["Quantity"] != "o4-mini, Full (Internal + External), selection time") continue;
    ++found;
    EXPECT_EQ(row["This run"], "17.6 s (modelled)");
    EXPECT_EQ(row["95% CI"], "input");
    EXPECT_EQ(row["Consistent"], "input");
    EXPECT_EQ(row["Equivalent (TOST +-10 pp)"], "input");
  }
  EXPECT_EQ(found, 1);
}

}  // namespace
}  // namespace replanbench::report
