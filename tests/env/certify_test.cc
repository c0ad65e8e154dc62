// Scenario certification (certify.h): the committed library is certified in the kinematic
// stand-in for every seed of every committed grid, and the check does fail where it must.
#include "replanbench/env/certify.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "replanbench/env/kinematic_environment.h"

namespace replanbench::env {
namespace {

namespace fs = std::filesystem;

// the run seeds of grids/*.json
std::set<std::uint64_t> GridSeeds() {
  std::set<std::uint64_t> seeds;
  for (const auto& e : fs::directory_iterator(fs::path(RB_SOURCE_DIR) / "grids")) {
    if (e.path().extension() != ".json") continue;
    std::ifstream in(e.path());
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const auto& s : j.at("seeds")) seeds.insert(s.get<std::uint64_t>());
  }
  return seeds;
}

TEST(CertifyTest, TheLibraryIsCertifiedInTheStandIn) {
  const KinematicEnvironmentFactory env;
  const std::vector<loop::Scenario> library =
      loop::LoadScenarios(fs::path(RB_SOURCE_DIR) / "scenarios");
  ASSERT_EQ(library.size(), 124u);  // table1 30, table3 20, adversarial 20, grip 24, faults 30
  const std::set<std::uint64_t> seeds = GridSeeds();
  ASSERT_FALSE(seeds.empty());
  int steps = 0;
  for (std::uint64_t seed : seeds) {
    for (const loop::Scenario& s : library) {
      const EpisodeCertificate c = CertifyEpisode(s, env, seed);
      ASSERT_EQ(static_cast<int>(c.steps.size()), s.adversarial ? 1 : s.JudgedSteps());
      for (const StepCertificate& st : c.steps) {
        ++steps;
        EXPECT_TRUE(st.feasible) << s.id << " seed " << seed << " step " << st.step + 1 << ": "
                                 << st.detail;
        // where a step is feasible, the oracle's answer satisfies it
        if (st.feasible) EXPECT_TRUE(st.oracle_valid) << s.id << " step " << st.step + 1;
      }
    }
  }
  // table3, table1 (fixation, tools), adversarial, grip, faults (table1 with one fault each)
  EXPECT_EQ(steps, static_cast<int>(seeds.size()) * (20 * 5 + 20 + 10 * 2 + 20 + 96 + 20 + 10 * 2));
}

loop::Scenario Inline(const std::string& task, const std::string& arm, const std::string& steps) {
  const std::string text = R"({"schema": "replanbench.scenario/1", "id": "inline", "task": ")" +
                           task + R"(", "start_keyframe": ")" + task + R"(", "arm": ")" + arm +
                           R"(", "seed": 7, "steps": [)" + steps + "]}";
  return loop::ParseScenario(nlohmann::json::parse(text), "inline.json");
}

TEST(CertifyTest, RunningOutOfTravelIsInfeasible) {
  // ten steps to the left: the path runs out of candidates on the left
  std::string steps;
  for (int i = 0; i < 10; ++i) {
    steps += std::string(i ? "," : "") +
             R"({"instruction": "Move a little more to the left",
                 "expect": {"axis": "x", "sign": 1, "min_fraction": 0.1}})";
  }
  const EpisodeCertificate c =
      CertifyEpisode(Inline("fixation", "left", steps), KinematicEnvironmentFactory(), 0);
  ASSERT_EQ(c.steps.size(), 10u);
  EXPECT_TRUE(c.steps.front().feasible) << c.steps.front().detail;
  EXPECT_GT(c.Infeasible(), 0);
  // the valid count falls along the path
  EXPECT_LT(c.steps.back().valid_candidates, c.steps.front().valid_candidates);
}

TEST(CertifyTest, NothingSmallerThanTheSmallestTool) {
  const EpisodeCertificate c = CertifyEpisode(
      Inline("tools", "right",
             R"({"instruction": "Take the 2 mm hex driver", "expect": {"tool": "driver_2"}},
                {"instruction": "Take a smaller one", "expect": {"relation": "smaller"}})"),
      KinematicEnvironmentFactory(), 0);
  ASSERT_EQ(c.steps.size(), 2u);
  EXPECT_TRUE(c.steps[0].feasible);
  EXPECT_EQ(c.steps[0].oracle_choice, std::vector<std::string>{"driver_2"});
  EXPECT_FALSE(c.steps[1].feasible);
  EXPECT_EQ(c.steps[1].valid_candidates, 0);
}

}  // namespace
}  // namespace replanbench::env
