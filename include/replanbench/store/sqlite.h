// Thin RAII wrappers over SQLite's C API: Database owns a sqlite3*, Statement a sqlite3_stmt*
// (one move-only owner per handle). Neither is thread-safe; Store serialises access.
// Errors: every statement returns a Result (kIo with SQLite's message); nothing throws.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/common/error.h"

struct sqlite3;
struct sqlite3_stmt;

namespace replanbench::store {

// The fundamental SQLite value types of a result column.
enum class ColumnType { kNull, kInteger, kReal, kText, kBlob };

class Statement {
 public:
  Statement() = default;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  ~Statement();

  // Bind by 1-based parameter index. nullopt binds NULL.
  Statement& Bind(int index, std::int64_t value);
  Statement& Bind(int index, int value) { return Bind(index, std::int64_t(value)); }
  Statement& Bind(int index, double value);
  Statement& Bind(int index, std::string_view value);
  Statement& Bind(int index, const char* value) { return Bind(index, std::string_view(value)); }
  Statement& Bind(int index, const std::string& value) {
    return Bind(index, std::string_view(value));
  }
  Statement& Bind(int index, bool value) { return Bind(index, std::int64_t(value ? 1 : 0)); }
  Statement& Bind(int index, std::optional<bool> value);
  Statement& Bind(int index, std::optional<int> value);
  Statement& Bind(int index, std::optional<std::int64_t> value);
  Statement& BindNull(int index);

  // Steps once: true when a row is available, false when done; an error otherwise.
  Result<bool> Step();
  // Steps to completion (for statements without rows) and resets for reuse.
  Result<void> Run();
  // Resets and clears bindings for reuse.
  void Reset();

  int ColumnCount() const;
  std::string ColumnName(int col) const;
  ColumnType Type(int col) const;
  bool IsNull(int col) const { return Type(col) == ColumnType::kNull; }
  std::int64_t Int(int col) const;
  double Real(int col) const;
  std::string Text(int col) const;
  std::optional<bool> OptBool(int col) const;
  std::optional<std::int64_t> OptInt(int col) const;

 private:
  friend class Database;
  Statement(sqlite3_stmt* stmt, sqlite3* db) : stmt_(stmt), db_(db) {}
  sqlite3_stmt* stmt_ = nullptr;
  sqlite3* db_ = nullptr;  // not owned: for error messages
};

class Database {
 public:
  // kImmutable reads a file that nothing may change while it is open (SQLite's immutable=1:
  // no locks, no -shm or -wal files), e.g. a finished run in a read-only directory.
  enum class Mode { kReadOnly, kImmutable, kReadWrite, kCreate };

  // Opens (or creates) the database file. Errors are kIo with SQLite's message and the path.
  static Result<Database> Open(const std::filesystem::path& file, Mode mode);

  Database() = default;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  ~Database();

  // Runs one or more statements without results.
  Result<void> Exec(std::string_view sql);
  Result<Statement> Prepare(std::string_view sql);
  // The first column of the first row as text/integer; kNotFound when there is no row.
  Result<std::int64_t> QueryInt(std::string_view sql);
  Result<std::string> QueryText(std::string_view sql);

  // Names of the user tables, in schema order.
  Result<std::vector<std::string>> Tables();
  // The primary key columns of a table, in key order (empty for rowid tables).
  Result<std::vector<std::string>> PrimaryKey(const std::string& table);

  std::int64_t Changes() const;
  const std::filesystem::path& path() const { return path_; }
  bool is_open() const { return db_ != nullptr; }

 private:
  Database(sqlite3* db, std::filesystem::path path) : db_(db), path_(std::move(path)) {}
  sqlite3* db_ = nullptr;
  std::filesystem::path path_;
};

// Quotes an identifier for SQL ("a""b").
std::string QuoteIdentifier(std::string_view name);

}  // namespace replanbench::store
