#include "replanbench/ablate/grid.h"

#include <gtest/gtest.h>

#include "replanbench/common/json_strict.h"

namespace replanbench::ablate {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseGrid(ParseJson(text, "g.json"), "g.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(GridTest, PaperGridExpandsToThePaperEvaluation) {
  const Grid g = LoadGrid(std::string(RB_SOURCE_DIR) + "/grids/paper.json");
  EXPECT_EQ(g.vlms.size(), 4u);  // the three synthetic profiles and the oracle (the ceiling)
  EXPECT_EQ(g.vlms.back(), "oracle");
  const ScenarioLibrary lib = LoadScenarioLibrary(g);
  ASSERT_EQ(lib.size(), 3u);
  EXPECT_EQ(lib[0].size(), 20u);  // table3: 20 trials of 5 adjustments
  const auto units = ExpandGrid(g, lib);
  // 4 VLMs x (4 x table3 + table1 + adversarial)
  EXPECT_EQ(units.size(), 4 * (4 * lib[0].size() + lib[1].size() + lib[2].size()));
  int table3_steps = 0;
  for (const auto& u : units) {
    if (u.experiment->scenario_set == "table3" && u.vlm == "synthetic:o4-mini" &&
        u.corrections == loop::Corrections::kFull) {
      table3_steps += u.scenario->JudgedSteps();
    }
  }
  EXPECT_EQ(table3_steps, 100);  // the paper's 100 action steps per cell
}

TEST(GridTest, ShardsPartitionTheGrid) {
  const Grid g = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
  const ScenarioLibrary lib = LoadScenarioLibrary(g);
  const auto units = ExpandGrid(g, lib);
  std::vector<int> seen(units.size(), 0);
  for (int k = 0; k < 3; ++k) {
    for (const auto& u : SelectShard(units, ParseShard(std::to_string(k) + "/3"))) ++seen[u.index];
  }
  for (int s : seen) EXPECT_EQ(s, 1);
}

TEST(GridTest, BadShardAndBadGridsAreClearErrors) {
  EXPECT_THROW(ParseShard("3/3"), InputError);
  EXPECT_THROW(ParseShard("a/b"), InputError);
  EXPECT_THROW(ParseShard("1"), InputError);
  const std::string base =
      R"({"name": "x", "vlms": ["synthetic:o4-mini"], "seeds": [0], "experiments": [)";
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "scenarios/table3", "corrections": ["both"]}]})")
                .find("$.experiments[0].corrections"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "nowhere", "corrections": ["full"]}]})")
                .find("existing scenario"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "scenarios/table3", "corrections": ["full"]}],
                    "jobs": 3})")
                .find("unknown key \"jobs\""),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "scenarios/table3", "corrections": ["full"]}],
                    "loop": {"after_failure": "retry"}})")
                .find("$.loop.after_failure"),
            std::string::npos);
}

}  // namespace
}  // namespace replanbench::ablate
