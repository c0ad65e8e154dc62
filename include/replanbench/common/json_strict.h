// Strict JSON loading for user-facing files (scenarios, VLM configurations, grids, candidate
// sets). nlohmann-json's *_WITH_DEFAULT macros ignore unknown keys; this reader does not.
//
// Every error is an InputError naming the file, the JSON path ("$.steps[2].axis"), what was
// expected and what was found. Use it only at the edge: load into plain structs and pass those
// inward.
//
// A JsonReader reads one document on one thread; nothing here is shared.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/common/error.h"

namespace replanbench {

// Reads and parses a JSON file; a missing file or a syntax error is an InputError.
nlohmann::json ReadJsonFile(const std::filesystem::path& file);
// Parses JSON text; `origin` names the source in errors.
nlohmann::json ParseJson(std::string_view text, std::string_view origin);

// A short description of a JSON value's type and content for error messages:
// "a string \"abc\"", "a number 3", "an object", ...
std::string DescribeJson(const nlohmann::json& j);

class JsonReader {
 public:
  // Reads `j`, located at `path` inside `file`. Throws when `j` is not an object.
  JsonReader(const nlohmann::json& j, std::string file, std::string path = "$");
  JsonReader(const JsonReader&) = delete;
  JsonReader& operator=(const JsonReader&) = delete;
  JsonReader(JsonReader&&) = default;

  bool Has(std::string_view key) const;

  // Required values; a missing key or a wrong type is an InputError.
  std::string String(std::string_view key);
  double Number(std::string_view key);
  std::int64_t Int(std::string_view key);
  bool Bool(std::string_view key);
  std::vector<double> Numbers(std::string_view key);
  std::vector<std::string> Strings(std::string_view key);

  // Optional values: `fallback` when the key is absent; a wrong type is still an error.
  std::string String(std::string_view key, std::string fallback);
  double Number(std::string_view key, double fallback);
  std::int64_t Int(std::string_view key, std::int64_t fallback);
  bool Bool(std::string_view key, bool fallback);
  std::optional<double> OptionalNumber(std::string_view key);
  std::optional<std::string> OptionalString(std::string_view key);

  // A string that must be one of `allowed`.
  std::string Enum(std::string_view key, const std::vector<std::string>& allowed);
  std::string Enum(std::string_view key, const std::vector<std::string>& allowed,
                   std::string fallback);

  // Nested object / array of objects. Each child must be Finish()ed by the caller.
  JsonReader Object(std::string_view key);
  std::vector<JsonReader> Objects(std::string_view key);
  // Raw access for free-form values (marks the key as used).
  const nlohmann::json& Raw(std::string_view key);
  // Keys of this object, in file order (nlohmann sorts them).
  std::vector<std::string> Keys() const;

  // Throws naming the first key that was never read (an unknown key).
  void Finish();

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string PathOf(std::string_view key) const;

  // Throws an InputError at `key` (or at this object when key is empty).
  [[noreturn]] void Fail(std::string_view key, std::string_view expected,
                         std::string_view found) const;

 private:
  const nlohmann::json& Need(std::string_view key);
  const nlohmann::json* j_;
  std::string file_;
  std::string path_;
  std::set<std::string, std::less<>> used_;
};

}  // namespace replanbench
