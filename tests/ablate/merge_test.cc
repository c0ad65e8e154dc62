// Shards of one grid merged with store::MergeRuns (replanbench merge) hold the rows of the
// unsharded run; shards of different grids are refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <set>

#include "replanbench/ablate/driver.h"
#include "replanbench/common/error.h"
#include "replanbench/store/store.h"
#include "test_util.h"

namespace replanbench::ablate {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) { return testing::TempDir("merge", name); }

// The canonical dump without the runs table (one row per shard after a merge).
std::string Dump(const fs::path& dir) {
  const std::string text = testing::DumpWithoutRuns(dir);
  // the episodes name their shard's run
  return std::regex_replace(text, std::regex("run_id=[^|\n]*"), "run_id=*");
}

class MergeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grid_ = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
    lib_ = LoadScenarioLibrary(grid_);
  }
  void TearDown() override {
    for (const auto& d : dirs_) fs::remove_all(d);
  }
  fs::path Run(const Grid& grid, const ScenarioLibrary& lib, const std::string& name,
               const std::string& shard) {
    AblateOptions o;
    o.out = TempDir(name);
    o.shard = ParseShard(shard);
    dirs_.push_back(o.out);
    RunAblation(grid, lib, o);
    return o.out;
  }
  Grid grid_;
  ScenarioLibrary lib_;
  std::vector<fs::path> dirs_;
};

TEST_F(MergeTest, TwoShardsMergedEqualTheUnshardedRun) {
  const fs::path whole = Run(grid_, lib_, "whole", "0/1");
  const fs::path a = Run(grid_, lib_, "a", "0/2");
  const fs::path b = Run(grid_, lib_, "b", "1/2");
  const fs::path merged = TempDir("merged");
  dirs_.push_back(merged);
  Result<int> n = store::MergeRuns({a, b}, merged);
  ASSERT_TRUE(n.has_value()) << n.error().ToString();
  EXPECT_EQ(*n, static_cast<int>(ExpandGrid(grid_, lib_).size()));
  EXPECT_EQ(Dump(merged), Dump(whole));
  // the runs table keeps each shard's row (next to the merged run's own)
  store::Store s = store::Store::OpenReadOnly(merged);
  std::set<std::string> ids;
  for (const auto& r : s.Runs()) ids.insert(r.run_id);
  EXPECT_EQ(ids.count("small-shard0of2"), 1u);
  EXPECT_EQ(ids.count("small-shard1of2"), 1u);
}

TEST_F(MergeTest, ShardsOfDifferentGridsAreRefused) {
  Grid other = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
  other.source["name"] = "other";  // another grid hash
  const ScenarioLibrary other_lib = LoadScenarioLibrary(other);
  const fs::path a = Run(grid_, lib_, "ga", "0/2");
  const fs::path b = Run(other, other_lib, "gb", "1/2");
  const fs::path merged = TempDir("refused");
  dirs_.push_back(merged);
  std::string message;
  try {
    Result<int> n = store::MergeRuns({a, b}, merged);
    if (!n) message = n.error().ToString();
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("grid_hash"), std::string::npos) << message;
}

}  // namespace
}  // namespace replanbench::ablate
