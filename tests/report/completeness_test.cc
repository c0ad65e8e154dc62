// CheckCompleteness on hand-made runs: incomplete and missing episodes per configuration.
#include "replanbench/report/completeness.h"

#include <gtest/gtest.h>

namespace replanbench::report {
namespace {

using store::CorrectionMode;

RunData TwoCells() {
  RunData run;
  for (CorrectionMode mode : {CorrectionMode::kNone, CorrectionMode::kFull}) {
    ConfigRow c;
    c.key = std::string("cfg-") + store::CorrectionModeName(mode);
    c.vlm_config = "synthetic:o4-mini";
    c.scenario_set = "table3";
    c.variant = "paper";
    c.corrections = mode;
    run.configs[c.key] = c;
  }
  return run;
}

store::EpisodeStatus Episode(const std::string& config, const std::string& scenario,
                             bool complete) {
  return {config + "/" + scenario, config, scenario, 0, complete};
}

TEST(CompletenessTest, AWholeRunIsComplete) {
  RunData run = TwoCells();
  for (const char* config : {"cfg-none", "cfg-full"}) {
    run.statuses.push_back(Episode(config, "a", true));
    run.statuses.push_back(Episode(config, "b", true));
  }
  EXPECT_TRUE(CheckCompleteness(run).Complete());
  EXPECT_EQ(CompletenessMarkdown(run), "");
}

TEST(CompletenessTest, IncompleteAndMissingEpisodesAreCountedPerConfiguration) {
  RunData run = TwoCells();
  run.statuses = {Episode("cfg-none", "a", true), Episode("cfg-none", "b", false),
                  Episode("cfg-full", "a", true)};
  const Completeness c = CheckCompleteness(run);
  EXPECT_FALSE(c.Complete());
  EXPECT_EQ(c.incomplete, 1);
  EXPECT_EQ(c.missing, 1);  // cfg-full never started b
  ASSERT_EQ(c.cells.size(), 2u);
  EXPECT_EQ(c.cells[0].config_key, "cfg-full");
  EXPECT_EQ(c.cells[0].missing, 1);
  EXPECT_EQ(c.cells[1].incomplete, 1);
  EXPECT_EQ(AffectedCells(run, c).size(), 2u);
  const std::string md = CompletenessMarkdown(run);
  EXPECT_EQ(md.rfind("**INCOMPLETE RUN**: 1 incomplete and 1 missing", 0), 0u) << md;
  EXPECT_NE(md.find("| cfg-none | 1 | 1 | 0 |"), std::string::npos) << md;
}

}  // namespace
}  // namespace replanbench::report
