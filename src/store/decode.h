// The one decoder of each table of run.sqlite, by column name, shared by ReadRun (reader.cc)
// and Store::ReadSteps (store_resume.cc). A failed SQLite step, a missing column or a value
// that does not parse is a StoreError naming the file, the table, the row's key and the column.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "replanbench/store/reader.h"
#include "replanbench/store/records.h"
#include "replanbench/store/sqlite.h"

namespace replanbench::store::internal {

// `text` in double quotes, for error messages.
std::string Quoted(const std::string& text);

// The current row of a statement over one table, its columns looked up by name.
class Row {
 public:
  // `key` names the columns that identify a row of `table` in error messages.
  Row(Statement& st, std::string file, std::string table, std::vector<std::string> key);

  // Steps to the next row: false at the end; a StoreError when SQLite fails.
  bool Next();

  std::string Text(const std::string& name) const;
  std::optional<std::string> OptText(const std::string& name) const;  // NULL is nullopt
  std::int64_t Int(const std::string& name) const;
  int Int32(const std::string& name) const;
  double Real(const std::string& name) const;  // NULL (a running episode's wall_s) reads 0
  bool Bool(const std::string& name) const;
  std::optional<bool> OptBool(const std::string& name) const;
  std::optional<int> OptInt32(const std::string& name) const;
  std::optional<std::int64_t> OptInt(const std::string& name) const;
  // A JSON array of strings.
  std::vector<std::string> Strings(const std::string& name) const;

  // An enum stored by name; `parse` is the enum's Parse function.
  template <class E>
  E Enum(const std::string& name, std::optional<E> (*parse)(std::string_view),
         const char* expected) const {
    const std::string text = Text(name);
    if (const std::optional<E> value = parse(text)) return *value;
    Fail(name, expected, Quoted(text));
  }

  // StoreError "FILE: table T, row (K=V, ...), column C: expected E, found F".
  [[noreturn]] void Fail(const std::string& name, std::string_view expected,
                         std::string_view found) const;

 private:
  int Col(const std::string& name) const;
  std::int64_t Integer(int col, const std::string& name) const;

  Statement& st_;
  std::string file_;
  std::string table_;
  std::vector<std::string> key_;
  std::unordered_map<std::string, int> index_;
};

// Rows of `images` by sha256.
using ImageIndex = std::unordered_map<std::string, ImageRef>;

// Statements over each table (SELECT * FROM <table> + `where`), wrapped as Rows.
Statement Select(Database& db, const std::string& table, const std::string& where);
Row RowsOf(Statement& st, Database& db, const std::string& table);

ImageRef DecodeImage(const Row& row);
StoredConfig DecodeConfig(const Row& row);
// An episodes row; its configuration must be in `configs`.
StoredEpisode DecodeEpisode(const Row& row, const std::map<std::string, StoredConfig>& configs);
StepRecord DecodeStep(const Row& row);
// An attempts row (without its calls); an image it references must be in `images`.
AttemptRecord DecodeAttempt(const Row& row, const ImageIndex& images);
ModelCallRecord DecodeCall(const Row& row);

}  // namespace replanbench::store::internal
