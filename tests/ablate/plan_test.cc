// ablate --plan: the estimates are consistent (calls do not depend on jobs, wall time shrinks
// with concurrency, expected calls >= the minimum, cost from the pricing table); built-in
// models take no API time, and the wall time is the harness's CPU time where they play.
#include "replanbench/ablate/plan.h"

#include <gtest/gtest.h>

namespace replanbench::ablate {
namespace {

PlanOptions At(int jobs, int max_in_flight, int cores = 4) {
  PlanOptions o;
  o.jobs = jobs;
  o.max_in_flight = max_in_flight;
  o.cores = cores;
  return o;
}

// the paper grid with the real configurations of configs/vlm.json in place of the built-in ones
Grid PaperGridWithRealModels() {
  Grid grid = LoadGrid(std::string(RB_SOURCE_DIR) + "/grids/paper.json");
  grid.vlms = {"o4-mini", "5.4-mini-medium", "5.4-mini-none"};
  grid.vlm_config = std::string(RB_SOURCE_DIR) + "/configs/vlm.json";
  return grid;
}

TEST(PlanTest, CallsAreJobsIndependentAndWallTimeShrinksWithConcurrency) {
  Grid grid = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
  grid.pricing["synthetic/o4-mini"] = Price{1.10, 4.40};
  const ScenarioLibrary lib = LoadScenarioLibrary(grid);
  const Plan p1 = MakePlan(grid, lib, At(1, 0));
  const Plan p4 = MakePlan(grid, lib, At(4, 0));
  const Plan p4_limited = MakePlan(grid, lib, At(4, 2));
  ASSERT_EQ(p1.vlms.size(), 2u);
  int episodes = 0;
  for (std::size_t i = 0; i < p1.vlms.size(); ++i) {
    const VlmPlan& a = p1.vlms[i];
    const VlmPlan& b = p4.vlms[i];
    episodes += a.episodes;
    EXPECT_EQ(a.calls_min, b.calls_min);
    EXPECT_EQ(a.calls_expected, b.calls_expected);
    EXPECT_GE(a.calls_expected, a.calls_min);
    EXPECT_GT(a.calls_min, 0);
    EXPECT_GT(a.prompt_tokens, 0);
    EXPECT_GE(a.completion_tokens, a.reasoning_tokens);
    EXPECT_TRUE(a.built_in);  // synthetic: no API time, the latency only modelled
    EXPECT_EQ(a.api_time_s, 0);
    EXPECT_GT(a.modelled_latency_s, 0);
    EXPECT_EQ(a.wall_s, 0);
  }
  EXPECT_EQ(episodes, static_cast<int>(ExpandGrid(grid, lib).size()));
  EXPECT_TRUE(p1.vlms[0].priced);  // by model id
  EXPECT_NEAR(p1.vlms[0].cost_usd,
              (p1.vlms[0].prompt_tokens * 1.10 + p1.vlms[0].completion_tokens * 4.40) / 1e6, 1e-9);
  EXPECT_FALSE(p1.vlms[1].priced);
  grid.pricing["5.4-mini-none"] = Price{0.25, 2.0};  // a synthetic profile priced as its model
  EXPECT_EQ(MakePlan(grid, lib, At(1, 0)).vlms[1].price_key, "5.4-mini-none");
  // the harness's CPU time, at min(jobs, cores) in parallel
  EXPECT_GT(p1.cpu_s, 0);
  EXPECT_DOUBLE_EQ(p1.wall_s, p1.cpu_s);
  EXPECT_DOUBLE_EQ(p4.wall_s * 4, p1.wall_s);
  EXPECT_DOUBLE_EQ(MakePlan(grid, lib, At(4, 0, 2)).wall_s * 2, p1.wall_s);
  EXPECT_NE(FormatPlan(p1).find("ESTIMATES"), std::string::npos);
}

TEST(PlanTest, MinimumCallsCountOneAttemptPerStepAndCheck) {
  Grid grid = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
  grid.vlms = {"synthetic:o4-mini"};
  grid.seeds = {0};
  grid.experiments.resize(1);  // trial_01 under none, internal, external, full
  const ScenarioLibrary lib = LoadScenarioLibrary(grid);
  const Plan p = MakePlan(grid, lib, At(1, 0));
  const int steps = lib[0][0].JudgedSteps();
  // none: 1 call per step; internal, external: 2; full: 3
  EXPECT_EQ(p.vlms[0].calls_min, steps * (1 + 2 + 2 + 3));
  EXPECT_EQ(p.vlms[0].steps, 4 * steps);
}

TEST(PlanTest, WarnsAboveTheCostAndTimeLimits) {
  Plan p;
  p.cost_usd = 150;
  p.wall_s = 10 * 3600;
  const auto both = PlanWarnings(p, PlanLimits{100, 5});
  ASSERT_EQ(both.size(), 2u);
  EXPECT_NE(both[0].find("$150.00 is above --warn-cost-usd 100.00"), std::string::npos);
  EXPECT_NE(both[1].find("10.0 h is above --warn-hours 5.0"), std::string::npos);
  EXPECT_TRUE(PlanWarnings(p, PlanLimits{150, 10}).empty());  // at the limit: no warning
  // the paper's single pass (--seeds 0: about $9 and 9 h at one job with paid models) is within
  // the defaults, not within 5/5; the shipped five seeds are five times that: over 24 h
  Grid grid = PaperGridWithRealModels();
  const ScenarioLibrary library = LoadScenarioLibrary(grid);
  const Plan five = MakePlan(grid, library, At(1, 0));
  grid.seeds = {0};
  const Plan paper = MakePlan(grid, library, At(1, 0));
  EXPECT_TRUE(PlanWarnings(paper, PlanLimits{}).empty());
  EXPECT_EQ(PlanWarnings(paper, PlanLimits{5, 5}).size(), 2u);
  const auto hours = PlanWarnings(five, PlanLimits{});
  ASSERT_EQ(hours.size(), 1u);
  EXPECT_NE(hours[0].find("above --warn-hours 24.0"), std::string::npos);
}

TEST(PlanTest, RealModelsTakeApiTimeThatShrinksWithConcurrency) {
  Grid grid = PaperGridWithRealModels();
  grid.seeds = {0};
  const ScenarioLibrary lib = LoadScenarioLibrary(grid);
  const Plan p1 = MakePlan(grid, lib, At(1, 0));
  const Plan p4 = MakePlan(grid, lib, At(4, 0));
  const Plan p4_limited = MakePlan(grid, lib, At(4, 2));
  for (std::size_t i = 0; i < p1.vlms.size(); ++i) {
    const VlmPlan& a = p1.vlms[i];
    EXPECT_FALSE(a.built_in);
    EXPECT_EQ(a.modelled_latency_s, 0);
    EXPECT_GT(a.api_time_s, 0);
    EXPECT_DOUBLE_EQ(p4.vlms[i].wall_s * 4, a.wall_s);
    EXPECT_DOUBLE_EQ(p4_limited.vlms[i].wall_s * 2, a.wall_s);
  }
  EXPECT_LT(p4.wall_s, p1.wall_s);
}

TEST(PlanTest, TheShippedPaperGridTakesTheHarnessCpuTimeOnly) {
  Grid grid = LoadGrid(std::string(RB_SOURCE_DIR) + "/grids/paper.json");
  const ScenarioLibrary lib = LoadScenarioLibrary(grid);
  const Plan p = MakePlan(grid, lib, At(2, 0, 2));
  double api = 0;
  for (const VlmPlan& v : p.vlms) {
    EXPECT_TRUE(v.built_in) << v.vlm;
    api += v.api_time_s;
    if (v.vlm == "oracle") {
      EXPECT_EQ(v.modelled_latency_s, 0);
    }
  }
  EXPECT_EQ(api, 0);
  // the synthetic and oracle grid plays in minutes at two jobs, not hours
  EXPECT_DOUBLE_EQ(p.wall_s, p.cpu_s / 2);
  EXPECT_LT(p.wall_s, 3600);
  EXPECT_EQ(p.cpu_s, p.steps * p.cpu_step_s);
  PlanOptions full = At(2, 0, 2);
  full.physics = skills::PhysicsMode::kFull;
  EXPECT_GT(MakePlan(grid, lib, full).cpu_s, p.cpu_s);
  PlanOptions kinematic = At(2, 0, 2);
  kinematic.env = env::EnvKind::kKinematic;
  EXPECT_LT(MakePlan(grid, lib, kinematic).cpu_s, p.cpu_s);
  const std::string text = FormatPlan(p);
  EXPECT_NE(text.find("API time: none (built in)"), std::string::npos) << text;
  EXPECT_NE(text.find("bench/RESULTS.md"), std::string::npos) << text;
}

}  // namespace
}  // namespace replanbench::ablate
