// schema.cc: the tables, the version, the JSON checks and the documented columns.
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
using testing::MakeStep;
using testing::PlayEpisode;
using testing::ReadFile;

TEST(SchemaTest, CreateWritesSchemaVersionAndWal) {
  const fs::path dir = FreshDir("run");
  Store s = Store::Create(dir, MakeRun());
  EXPECT_EQ(Count(s, "PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(*s.db().QueryText("PRAGMA journal_mode"), "wal");
  EXPECT_TRUE(fs::is_directory(dir / "images"));
  auto tables = s.db().Tables();
  ASSERT_TRUE(tables);
  EXPECT_EQ(*tables, (std::vector<std::string>{"runs", "configs", "episodes", "steps", "images",
                                               "attempts", "model_calls", "episode_inputs"}));
  ASSERT_EQ(s.Runs().size(), 1u);
  EXPECT_EQ(s.Runs()[0].run_id, "test-run");
  // a second Create on the same directory is refused
  EXPECT_THROW(Store::Create(dir, MakeRun()), InputError);
}

TEST(SchemaTest, InvalidJsonIsRefusedByTheSchema) {
  Store s = Store::Create(FreshDir("run"), MakeRun());
  const EpisodeRecord e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0);
  ASSERT_TRUE(s.BeginEpisode(e));
  StepRecord bad = MakeStep(e, 1, 1, true);
  bad.expectation_json = "{axis: x}";
  EXPECT_FALSE(s.CommitStep(bad));
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 0);
}

TEST(SchemaTest, EveryColumnIsDocumented) {
  const std::string doc = ReadFile(fs::path(RB_SOURCE_DIR) / "docs" / "results-schema.md");
  ASSERT_FALSE(doc.empty()) << "docs/results-schema.md is missing";
  Store s = Store::Create(FreshDir("run"), MakeRun());
  auto tables = s.db().Tables();
  ASSERT_TRUE(tables);
  for (const std::string& table : *tables) {
    const auto at = doc.find("### `" + table + "`");
    ASSERT_NE(at, std::string::npos) << "table " << table << " has no section";
    const auto end = doc.find("### ", at + 4);
    const std::string section = doc.substr(at, end == std::string::npos ? end : end - at);
    auto st = s.db().Prepare("SELECT name FROM pragma_table_info(?)");
    ASSERT_TRUE(st);
    st->Bind(1, table);
    while (*st->Step()) {
      EXPECT_NE(section.find("| `" + st->Text(0) + "` |"), std::string::npos)
          << table << "." << st->Text(0) << " is not documented";
    }
  }
}

}  // namespace
}  // namespace replanbench::store
