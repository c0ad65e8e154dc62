#include "replanbench/store/sqlite.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace replanbench::store {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rb_sqlite_" + name + "." + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir / "t.sqlite";
}

TEST(SqliteTest, BindsAndReadsBackEveryType) {
  auto db = Database::Open(Fresh("types"), Database::Mode::kCreate);
  ASSERT_TRUE(db) << db.error().ToString();
  ASSERT_TRUE(db->Exec("CREATE TABLE t (i INTEGER, r REAL, s TEXT, b INTEGER, n INTEGER)"));
  auto ins = db->Prepare("INSERT INTO t VALUES (?1, ?2, ?3, ?4, ?5)");
  ASSERT_TRUE(ins);
  ins->Bind(1, std::int64_t{1} << 40).Bind(2, 0.25).Bind(3, "it's").Bind(4, true);
  ins->Bind(5, std::optional<int>());
  ASSERT_TRUE(ins->Run());
  EXPECT_EQ(db->Changes(), 1);
  auto sel = db->Prepare("SELECT i, r, s, b, n FROM t");
  ASSERT_TRUE(sel);
  auto row = sel->Step();
  ASSERT_TRUE(row);
  ASSERT_TRUE(*row);
  EXPECT_EQ(sel->ColumnCount(), 5);
  EXPECT_EQ(sel->ColumnName(2), "s");
  EXPECT_EQ(sel->Int(0), std::int64_t{1} << 40);
  EXPECT_DOUBLE_EQ(sel->Real(1), 0.25);
  EXPECT_EQ(sel->Text(2), "it's");
  EXPECT_EQ(sel->OptBool(3), std::optional<bool>(true));
  EXPECT_TRUE(sel->IsNull(4));
  EXPECT_EQ(sel->OptInt(4), std::nullopt);
  auto done = sel->Step();
  ASSERT_TRUE(done);
  EXPECT_FALSE(*done);  // one row only
}

TEST(SqliteTest, QueriesWithoutARowAreNotFound) {
  auto db = Database::Open(Fresh("none"), Database::Mode::kCreate);
  ASSERT_TRUE(db);
  ASSERT_TRUE(db->Exec("CREATE TABLE t (x INTEGER PRIMARY KEY, y TEXT)"));
  auto n = db->QueryInt("SELECT x FROM t");
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, ErrorCode::kNotFound);
  ASSERT_TRUE(db->Exec("INSERT INTO t VALUES (3, 'three')"));
  EXPECT_EQ(*db->QueryInt("SELECT x FROM t"), 3);
  EXPECT_EQ(*db->QueryText("SELECT y FROM t"), "three");
}

TEST(SqliteTest, ErrorsCarrySqlitesMessage) {
  auto db = Database::Open(Fresh("errors"), Database::Mode::kCreate);
  ASSERT_TRUE(db);
  auto bad = db->Exec("CREATE TABLE (");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("syntax error"), std::string::npos) << bad.error().message;
  auto missing = db->Prepare("SELECT * FROM nowhere");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("nowhere"), std::string::npos);
}

TEST(SqliteTest, TablesAndPrimaryKeysInSchemaOrder) {
  auto db = Database::Open(Fresh("schema"), Database::Mode::kCreate);
  ASSERT_TRUE(db);
  ASSERT_TRUE(
      db->Exec("CREATE TABLE b (k1 TEXT, k2 INTEGER, v REAL, PRIMARY KEY (k2, k1));"
               "CREATE TABLE a (v TEXT);"));
  EXPECT_EQ(*db->Tables(), (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(*db->PrimaryKey("b"), (std::vector<std::string>{"k2", "k1"}));
  EXPECT_TRUE(db->PrimaryKey("a")->empty());
}

TEST(SqliteTest, ReadOnlyRefusesWritesAndAMissingFileIsAnIoError) {
  const fs::path file = Fresh("ro");
  {
    auto db = Database::Open(file, Database::Mode::kCreate);
    ASSERT_TRUE(db);
    ASSERT_TRUE(db->Exec("CREATE TABLE t (x INTEGER)"));
  }
  auto ro = Database::Open(file, Database::Mode::kReadOnly);
  ASSERT_TRUE(ro);
  EXPECT_FALSE(ro->Exec("INSERT INTO t VALUES (1)"));
  auto none = Database::Open(file.parent_path() / "missing.sqlite", Database::Mode::kReadOnly);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kIo);
  EXPECT_NE(none.error().message.find("missing.sqlite"), std::string::npos);
}

TEST(SqliteTest, QuoteIdentifierDoublesQuotes) {
  EXPECT_EQ(QuoteIdentifier("steps"), "\"steps\"");
  EXPECT_EQ(QuoteIdentifier("a\"b"), "\"a\"\"b\"");
}

}  // namespace
}  // namespace replanbench::store
