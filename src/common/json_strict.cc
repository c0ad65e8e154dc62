#include "replanbench/common/json_strict.h"

#include <fstream>
#include <sstream>

namespace replanbench {

nlohmann::json ReadJsonFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseJson(ss.str(), file.string());
}

nlohmann::json ParseJson(std::string_view text, std::string_view origin) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    // re-parse with exceptions on to get the byte position of the syntax error
    try {
      const auto reparsed = nlohmann::json::parse(text);
      (void)reparsed;
    } catch (const nlohmann::json::parse_error& e) {
      // find the line and column of the byte offset
      std::size_t line = 1, col = 1;
      for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
        if (text[i] == '\n') {
          ++line;
          col = 1;
        } else {
          ++col;
        }
      }
      throw InputError(std::string(origin) + ":" + std::to_string(line) + ":" +
                       std::to_string(col) + ": invalid JSON: " + e.what());
    }
    throw InputError(std::string(origin) + ": invalid JSON");
  }
  return j;
}

std::string DescribeJson(const nlohmann::json& j) {
  auto shorten = [](std::string s) {
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
  };
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::boolean:
      return std::string("a boolean ") + j.dump();
    case nlohmann::json::value_t::string:
      return "a string " + shorten(j.dump());
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
    case nlohmann::json::value_t::number_float:
      return "a number " + j.dump();
    case nlohmann::json::value_t::object:
      return "an object";
    case nlohmann::json::value_t::array:
      return "an array of " + std::to_string(j.size()) + " elements";
    default:
      return "an unsupported value";
  }
}

JsonReader::JsonReader(const nlohmann::json& j, std::string file, std::string path)
    : j_(&j), file_(std::move(file)), path_(std::move(path)) {
  if (!j.is_object()) throw InputError::At(file_, path_, "an object", DescribeJson(j));
}

std::string JsonReader::PathOf(std::string_view key) const {
  if (key.empty()) return path_;
  return path_ + "." + std::string(key);
}

void JsonReader::Fail(std::string_view key, std::string_view expected,
                      std::string_view found) const {
  throw InputError::At(file_, PathOf(key), expected, found);
}

bool JsonReader::Has(std::string_view key) const { return j_->contains(key); }

const nlohmann::json& JsonReader::Need(std::string_view key) {
  auto it = j_->find(key);
  if (it == j_->end()) Fail(key, "a required key", "nothing (the key is missing)");
  used_.emplace(key);
  return *it;
}

const nlohmann::json& JsonReader::Raw(std::string_view key) { return Need(key); }

std::string JsonReader::String(std::string_view key) {
  const auto& v = Need(key);
  if (!v.is_string()) Fail(key, "a string", DescribeJson(v));
  return v.get<std::string>();
}

double JsonReader::Number(std::string_view key) {
  const auto& v = Need(key);
  if (!v.is_number()) Fail(key, "a number", DescribeJson(v));
  return v.get<double>();
}

std::int64_t JsonReader::Int(std::string_view key) {
  const auto& v = Need(key);
  if (v.is_number_integer() || v.is_number_unsigned()) return v.get<std::int64_t>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d == static_cast<double>(static_cast<std::int64_t>(d))) return static_cast<std::int64_t>(d);
  }
  Fail(key, "an integer", DescribeJson(v));
}

bool JsonReader::Bool(std::string_view key) {
  const auto& v = Need(key);
  if (!v.is_boolean()) Fail(key, "a boolean", DescribeJson(v));
  return v.get<bool>();
}

std::vector<double> JsonReader::Numbers(std::string_view key) {
  const auto& v = Need(key);
  if (!v.is_array()) Fail(key, "an array of numbers", DescribeJson(v));
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number()) {
      Fail(std::string(key) + "[" + std::to_string(i) + "]", "a number", DescribeJson(v[i]));
    }
    out.push_back(v[i].get<double>());
  }
  return out;
}

std::vector<std::string> JsonReader::Strings(std::string_view key) {
  const auto& v = Need(key);
  if (!v.is_array()) Fail(key, "an array of strings", DescribeJson(v));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string()) {
      Fail(std::string(key) + "[" + std::to_string(i) + "]", "a string", DescribeJson(v[i]));
    }
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

std::string JsonReader::String(std::string_view key, std::string fallback) {
  return Has(key) ? String(key) : fallback;
}
double JsonReader::Number(std::string_view key, double fallback) {
  return Has(key) ? Number(key) : fallback;
}
std::int64_t JsonReader::Int(std::string_view key, std::int64_t fallback) {
  return Has(key) ? Int(key) : fallback;
}
bool JsonReader::Bool(std::string_view key, bool fallback) {
  return Has(key) ? Bool(key) : fallback;
}
std::optional<double> JsonReader::OptionalNumber(std::string_view key) {
  if (!Has(key)) return std::nullopt;
  return Number(key);
}
std::optional<std::string> JsonReader::OptionalString(std::string_view key) {
  if (!Has(key)) return std::nullopt;
  return String(key);
}

std::string JsonReader::Enum(std::string_view key, const std::vector<std::string>& allowed) {
  std::string v = String(key);
  for (const auto& a : allowed) {
    if (a == v) return v;
  }
  std::string expected = "one of";
  for (std::size_t i = 0; i < allowed.size(); ++i) {
    expected += (i ? ", \"" : " \"") + allowed[i] + "\"";
  }
  Fail(key, expected, "\"" + v + "\"");
}

std::string JsonReader::Enum(std::string_view key, const std::vector<std::string>& allowed,
                             std::string fallback) {
  return Has(key) ? Enum(key, allowed) : fallback;
}

JsonReader JsonReader::Object(std::string_view key) {
  const auto& v = Need(key);
  return JsonReader(v, file_, PathOf(key));
}

std::vector<JsonReader> JsonReader::Objects(std::string_view key) {
  const auto& v = Need(key);
  if (!v.is_array()) Fail(key, "an array of objects", DescribeJson(v));
  std::vector<JsonReader> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    out.emplace_back(v[i], file_, PathOf(key) + "[" + std::to_string(i) + "]");
  }
  return out;
}

std::vector<std::string> JsonReader::Keys() const {
  std::vector<std::string> keys;
  for (auto it = j_->begin(); it != j_->end(); ++it) keys.push_back(it.key());
  return keys;
}

void JsonReader::Finish() {
  for (auto it = j_->begin(); it != j_->end(); ++it) {
    if (!used_.count(it.key())) {
      throw InputError(file_ + ": at " + PathOf(it.key()) + ": unknown key \"" + it.key() +
                       "\" (check its spelling against the documented schema)");
    }
  }
}

}  // namespace replanbench
