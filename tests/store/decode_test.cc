// The tables' decoders on hand-written rows: a value that does not parse is a StoreError naming
// the table, the row's key and the column, never a default.
#include "decode.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "replanbench/common/error.h"

namespace replanbench::store::internal {
namespace {

namespace fs = std::filesystem;

Database Fresh(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rb_decode_" + name + "." + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto db = Database::Open(dir / "t.sqlite", Database::Mode::kCreate);
  EXPECT_TRUE(db) << db.error().ToString();
  return std::move(*db);
}

// The StoreError a decoder throws on the only row of `table`, or "" when it throws none.
template <class F>
std::string ErrorOf(Database& db, const std::string& table, F decode) {
  Statement st = Select(db, table, "");
  Row row = RowsOf(st, db, table);
  EXPECT_TRUE(row.Next());
  try {
    decode(row);
  } catch (const StoreError& e) {
    return e.what();
  }
  return "";
}

TEST(DecodeTest, AConfigRowDecodesAndABadEnumNamesTableRowAndColumn) {
  Database db = Fresh("configs");
  ASSERT_TRUE(db.Exec(
      "CREATE TABLE configs (config_key TEXT, vlm_config TEXT, corrections TEXT, scenario_set "
      "TEXT, seed INTEGER, variant TEXT, synthetic INTEGER, options_json TEXT);"
      "INSERT INTO configs VALUES ('k', 'oracle', 'full', 'table3', -1, 'paper', 0, '{}');"));
  {
    Statement st = Select(db, "configs", "");
    Row row = RowsOf(st, db, "configs");
    ASSERT_TRUE(row.Next());
    const StoredConfig c = DecodeConfig(row);
    EXPECT_EQ(c.key, "k");
    EXPECT_EQ(c.record.corrections, CorrectionMode::kFull);
    EXPECT_EQ(c.record.seed, 18446744073709551615ULL);  // 64-bit seeds bit-cast
    EXPECT_FALSE(row.Next());
  }
  ASSERT_TRUE(db.Exec("UPDATE configs SET corrections = 'both';"));
  const std::string what = ErrorOf(db, "configs", [](const Row& r) { DecodeConfig(r); });
  EXPECT_NE(what.find("table configs, row (config_key=k), column corrections"), std::string::npos)
      << what;
  EXPECT_NE(what.find("found \"both\""), std::string::npos) << what;
}

TEST(DecodeTest, TextInAnIntegerColumnAndAMissingColumnAreErrors) {
  Database db = Fresh("types");
  ASSERT_TRUE(
      db.Exec("CREATE TABLE images (sha256 TEXT, width, height INTEGER, kind TEXT);"
              "INSERT INTO images VALUES ('abc', 'wide', 2, 'before');"));
  std::string what = ErrorOf(db, "images", [](const Row& r) { DecodeImage(r); });
  EXPECT_NE(what.find("table images, row (sha256=abc), column width: expected an integer, "
                      "found \"wide\""),
            std::string::npos)
      << what;
  ASSERT_TRUE(
      db.Exec("CREATE TABLE model_calls (call_index INTEGER);"
              "INSERT INTO model_calls VALUES (0);"));
  what = ErrorOf(db, "model_calls", [](const Row& r) { DecodeCall(r); });
  EXPECT_NE(what.find("expected a column role, found none"), std::string::npos) << what;
}

}  // namespace
}  // namespace replanbench::store::internal
