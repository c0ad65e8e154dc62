// export.cc: CSV (RFC 4180) and JSON Lines exports of every table.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "replanbench/store/store.h"
#include "store_fixture.h"

namespace replanbench::store {
namespace {

namespace fs = std::filesystem;
using testing::Count;
using testing::FreshDir;
using testing::MakeEpisode;
using testing::MakeRun;
using testing::PlayEpisode;
using testing::ReadFile;

TEST(ExportTest, ExportsCsvAndJsonLines) {
  const fs::path dir = FreshDir("run");
  Store s = Store::Create(dir, MakeRun());
  PlayEpisode(s, MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0));
  auto csv = ExportTables(s.db(), dir / "csv", ExportFormat::kCsv);
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->size(), 8u);  // one file per table
  const std::string calls = ReadFile(dir / "csv" / "model_calls.csv");
  EXPECT_EQ(calls.rfind("episode_key,step_index,attempt_index,call_index,role,", 0), 0u);
  // the raw answer holds a newline, a comma and quotes: RFC 4180 quoting
  EXPECT_NE(calls.find("\"{\"\"ids\"\": [12, 40, 7],\n \"\"reason\"\": \"\"left, then up\"\"}\""),
            std::string::npos);
  int lines = 0;
  std::istringstream steps(ReadFile(dir / "csv" / "steps.csv"));
  for (std::string line; std::getline(steps, line);) ++lines;
  EXPECT_EQ(lines, 1 + 5);

  auto jsonl = ExportTables(s.db(), dir / "jsonl", ExportFormat::kJsonl);
  ASSERT_TRUE(jsonl);
  std::istringstream in(ReadFile(dir / "jsonl" / "attempts.jsonl"));
  int rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_TRUE(j.at("selection_json").is_array()) << line;  // JSON columns stay JSON
    EXPECT_TRUE(j.at("execution_ok").is_null() || j.at("execution_ok").is_number_integer());
  }
  EXPECT_EQ(rows, Count(s, "SELECT count(*) FROM attempts"));
}

}  // namespace
}  // namespace replanbench::store
