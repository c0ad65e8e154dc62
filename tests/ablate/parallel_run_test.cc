// replanbench run --jobs N (RunScenariosParallel): the same database for any N; a model that
// answers 429 after every retry ends the step as an infrastructure error, recorded, not lost.
#include "replanbench/ablate/parallel_run.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "replanbench/env/kinematic_environment.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/loopback_server.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::ablate {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) { return testing::TempDir("prun", name); }

std::string Dump(const fs::path& dir) { return testing::DumpWithoutRuns(dir); }

loop::RunConfig Config() {
  loop::RunConfig c;
  c.seed = 7;
  c.scenario_set = "table3";
  c.loop.corrections = loop::Corrections::kFull;
  return c;
}

ModelFactoryMaker Maker(const vlm::VlmConfig& config, const vlm::ClientOptions& options = {}) {
  return [config, options]() -> std::unique_ptr<loop::ModelFactory> {
    return std::make_unique<loop::VlmModelFactory>(config.name, vlm::MakeClient(config, options),
                                                   vlm::PromptSet::Load());
  };
}

TEST(ParallelRunTest, ResultsAreIdenticalForAnyNumberOfJobs) {
  std::vector<loop::Scenario> scenarios;
  for (const char* f : {"trial_01.json", "trial_02.json", "trial_03.json", "trial_04.json"}) {
    auto s = loop::LoadScenarios(std::string(RB_SOURCE_DIR) + "/scenarios/table3/" + f);
    scenarios.insert(scenarios.end(), s.begin(), s.end());
  }
  env::KinematicEnvironmentFactory env;
  const auto maker = Maker(vlm::ParseVlmSpec("synthetic:o4-mini"));
  const fs::path one = TempDir("j1"), four = TempDir("j4");
  const loop::RunSummary s1 = RunScenariosParallel(scenarios, Config(), env, maker, one, false, 1);
  const loop::RunSummary s4 = RunScenariosParallel(scenarios, Config(), env, maker, four, false, 4);
  ASSERT_EQ(s1.episodes.size(), scenarios.size());
  ASSERT_EQ(s4.episodes.size(), scenarios.size());
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    EXPECT_EQ(s1.episodes[i].scenario_id, scenarios[i].id);  // scenario order kept
    EXPECT_EQ(s4.episodes[i].scenario_id, scenarios[i].id);
    EXPECT_EQ(s1.episodes[i].steps_success, s4.episodes[i].steps_success);
  }
  EXPECT_EQ(Dump(one), Dump(four));
  // resume with more jobs skips everything
  const loop::RunSummary again =
      RunScenariosParallel(scenarios, Config(), env, maker, four, true, 3);
  EXPECT_EQ(again.skipped, static_cast<int>(scenarios.size()));
  EXPECT_THROW(RunScenariosParallel(scenarios, Config(), env, maker, four, false, 2), InputError);
  fs::remove_all(one);
  fs::remove_all(four);
}

// The same in the simulated cell, where the factory also hands out kept candidate sets: a
// second run on the same factory (every set from the cache) with 2 jobs, and a run on a fresh
// factory with 2 jobs, give the database of a fresh run with 1 job.
TEST(ParallelRunTest, MujocoCellResultsAreIdenticalForAnyJobsAndWithKeptCandidateSets) {
  std::vector<loop::Scenario> scenarios;
  for (const char* f : {"trial_01.json", "trial_02.json"}) {
    auto s = loop::LoadScenarios(std::string(RB_SOURCE_DIR) + "/scenarios/table3/" + f);
    for (loop::Scenario& sc : s) sc.steps.resize(2);  // two adjustments each: enough, and fast
    scenarios.insert(scenarios.end(), s.begin(), s.end());
  }
  const auto world = sim::World::LoadCell();
  const env::MujocoEnvironmentFactory first(world), fresh(world);
  const auto maker = Maker(vlm::ParseVlmSpec("synthetic:o4-mini"));
  const fs::path a = TempDir("mj1"), b = TempDir("mj2_kept"), c = TempDir("mj2_fresh");
  RunScenariosParallel(scenarios, Config(), first, maker, a, false, 1);
  RunScenariosParallel(scenarios, Config(), first, maker, b, false, 2);
  RunScenariosParallel(scenarios, Config(), fresh, maker, c, false, 2);
  const std::string dump = Dump(a);
  EXPECT_NE(dump.find("funnel"), std::string::npos);
  EXPECT_EQ(dump, Dump(b));
  EXPECT_EQ(dump, Dump(c));
  fs::remove_all(a);
  fs::remove_all(b);
  fs::remove_all(c);
}

TEST(ParallelRunTest, RateLimitAfterEveryRetryIsTheStepsInfrastructureError) {
  vlm::LoopbackServer server([](const vlm::LoopbackServer::HttpRequest&) {
    vlm::LoopbackServer::HttpReply r;
    r.status = 429;
    r.body = R"({"error": {"message": "Rate limit reached", "type": "requests",
                 "param": null, "code": "rate_limit_exceeded"}})";
    r.headers["retry-after-ms"] = "1";
    return r;
  });
  vlm::VlmConfig config;
  config.name = "limited";
  config.provider = vlm::Provider::kVllm;
  config.base_url = server.base_url();
  config.model = "m";
  config.max_retries = 2;
  vlm::ClientOptions options;
  options.sleep = [](double) {};
  const auto scenarios =
      loop::LoadScenarios(std::string(RB_SOURCE_DIR) + "/scenarios/table3/trial_01.json");
  env::KinematicEnvironmentFactory env;
  const fs::path out = TempDir("429");
  const loop::RunSummary s =
      RunScenariosParallel(scenarios, Config(), env, Maker(config, options), out, false, 2);
  ASSERT_EQ(s.episodes.size(), 1u);
  const loop::EpisodeResult& e = s.episodes[0];
  EXPECT_EQ(e.outcome, store::Outcome::kInfraError);
  EXPECT_NE(e.error.find("http_error"), std::string::npos) << e.error;
  EXPECT_EQ(e.model_calls, 1);              // the first call failed; nothing was invented
  EXPECT_EQ(server.received().size(), 3u);  // 1 + max_retries attempts
  // the step and its call are in the database
  store::Store db = store::Store::OpenReadOnly(out);
  const std::string dump = store::CanonicalDump(db.db(), false).value_or("");
  EXPECT_NE(dump.find("outcome=InfraError"), std::string::npos);
  EXPECT_NE(dump.find("http_error"), std::string::npos);
  EXPECT_NE(dump.find("429"), std::string::npos);
  fs::remove_all(out);
}

}  // namespace
}  // namespace replanbench::ablate
