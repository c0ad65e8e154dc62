#include "replanbench/ablate/driver.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "replanbench/common/error.h"
#include "replanbench/store/store.h"
#include "test_util.h"

namespace replanbench::ablate {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) { return testing::TempDir("ablate", name); }

// The canonical dump without the runs row (its provenance names the thread count).
std::string Dump(const fs::path& dir) { return testing::DumpWithoutRuns(dir); }

// The first differing line of two dumps ("" when equal), so a failure stays readable.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  if (i == a.size() && i == b.size()) return "";
  const std::size_t line = a.rfind('\n', i) == std::string::npos ? 0 : a.rfind('\n', i) + 1;
  return "first difference at byte " + std::to_string(i) + ":\n  " +
         a.substr(line, a.find('\n', i) - line).substr(0, 300) + "\nvs\n  " +
         b.substr(line, b.find('\n', i) - line).substr(0, 300);
}

class DriverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grid_ = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
    lib_ = LoadScenarioLibrary(grid_);
  }
  Grid grid_;
  ScenarioLibrary lib_;
};

TEST_F(DriverTest, ResultsAreIdenticalForAnyNumberOfJobs) {
  AblateOptions one;
  one.out = TempDir("j1");
  const AblateSummary s1 = RunAblation(grid_, lib_, one);
  AblateOptions three = one;
  three.out = TempDir("j3");
  three.jobs = 3;
  const AblateSummary s3 = RunAblation(grid_, lib_, three);
  EXPECT_EQ(s1.played, s1.grid_units);
  EXPECT_EQ(s3.played, s3.grid_units);
  EXPECT_EQ(s1.steps_success, s3.steps_success);
  EXPECT_EQ(FirstDifference(Dump(one.out), Dump(three.out)), "");
  fs::remove_all(one.out);
  fs::remove_all(three.out);
}

// a second grid that shares trials with small_grid.json under other loop options
Grid SecondGrid() {
  return ParseGrid(nlohmann::json::parse(R"({
    "name": "second", "vlms": ["synthetic:5.4-mini-none"], "env": "kinematic", "seeds": [1, 2],
    "variant": "keep_initial",
    "experiments": [{"scenarios": "scenarios/table3/trial_01.json", "corrections": ["none", "full"]}],
    "loop": {"before_image": "keep_initial", "after_failure": "continue"}})"),
                   "second.json");
}

TEST_F(DriverTest, GridsInOneProcessGiveTheRowsOfEachAlone) {
  const Grid second = SecondGrid();
  const ScenarioLibrary second_lib = LoadScenarioLibrary(second);
  AblateOptions o;
  o.jobs = 2;
  o.out = TempDir("alone_first");
  RunAblation(grid_, lib_, o);
  AblateOptions o2 = o;
  o2.out = TempDir("alone_second");
  RunAblation(second, second_lib, o2);
  const fs::path a = TempDir("together_first"), b = TempDir("together_second");
  const auto summaries = RunAblations({{&grid_, &lib_, a}, {&second, &second_lib, b}}, o);
  ASSERT_EQ(summaries.size(), 2u);
  EXPECT_EQ(summaries[0].played, summaries[0].grid_units);
  EXPECT_EQ(summaries[1].played, summaries[1].grid_units);
  EXPECT_EQ(summaries[0].run_id, "small");
  EXPECT_EQ(summaries[1].run_id, "second");
  EXPECT_EQ(FirstDifference(Dump(o.out), Dump(a)), "");
  EXPECT_EQ(FirstDifference(Dump(o2.out), Dump(b)), "");
  for (const fs::path& d : {o.out, o2.out, a, b}) fs::remove_all(d);
}

TEST_F(DriverTest, GridsInOneProcessNeedTheirOwnRunDirectories) {
  const Grid second = SecondGrid();
  const ScenarioLibrary second_lib = LoadScenarioLibrary(second);
  const fs::path dir = TempDir("shared_out");
  try {
    RunAblations({{&grid_, &lib_, dir}, {&second, &second_lib, dir}}, AblateOptions{});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("its own run directory"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / store::kDatabaseFile));
  fs::remove_all(dir);
}

TEST_F(DriverTest, InterruptedRunResumesToTheSameDatabase) {
  AblateOptions full;
  full.out = TempDir("full");
  RunAblation(grid_, lib_, full);

  // stop after a few episodes, then resume
  AblateOptions part;
  part.out = TempDir("part");
  std::atomic<bool> stop{false};
  part.stop = &stop;
  int seen = 0;
  const AblateSummary first = RunAblation(grid_, lib_, part, [&](const Progress&) {
    if (++seen == 5) stop = true;
  });
  EXPECT_TRUE(first.interrupted);
  EXPECT_EQ(first.played, 5);

  // without --resume an existing run is refused
  EXPECT_THROW(RunAblation(grid_, lib_, part), InputError);
  part.resume = true;
  part.stop = nullptr;
  const AblateSummary second = RunAblation(grid_, lib_, part);
  EXPECT_FALSE(second.interrupted);
  EXPECT_EQ(second.skipped, 5);
  EXPECT_EQ(second.played + second.skipped, second.grid_units);
  EXPECT_EQ(FirstDifference(Dump(full.out), Dump(part.out)), "");

  // resuming with another grid is refused
  Grid other = grid_;
  other.source["name"] = "other";
  EXPECT_THROW(RunAblation(other, lib_, part), InputError);
  fs::remove_all(full.out);
  fs::remove_all(part.out);
}

TEST_F(DriverTest, ShardsCoverTheGridOnce) {
  int total = 0;
  for (int k = 0; k < 2; ++k) {
    AblateOptions o;
    o.out = TempDir("shard" + std::to_string(k));
    o.shard = ParseShard(std::to_string(k) + "/2");
    const AblateSummary s = RunAblation(grid_, lib_, o);
    total += s.played;
    fs::remove_all(o.out);
  }
  EXPECT_EQ(total, static_cast<int>(ExpandGrid(grid_, lib_).size()));
}

}  // namespace
}  // namespace replanbench::ablate
