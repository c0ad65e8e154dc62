#include "replanbench/vlm/cassette.h"

#include <algorithm>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "replanbench-vlm-cassette";

json EntryToJson(const CassetteEntry& e) {
  return json{{"key", e.key},
              {"role", e.role},
              {"template_name", e.template_name},
              {"template_hash", e.template_hash},
              {"request", e.request},
              {"response",
               {{"status", e.response.status},
                {"body", e.response.body},
                {"duration_s", e.response.duration_s},
                {"attempts", e.response.attempts},
                {"model", e.model},
                {"system_fingerprint", e.system_fingerprint}}}};
}

// leaves of a JSON value as "path = value" lines, for diffs
void Leaves(const json& j, const std::string& path, std::vector<std::string>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) Leaves(it.value(), path + "." + it.key(), out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      Leaves(j[i], path + "[" + std::to_string(i) + "]", out);
    }
  } else {
    std::string v = j.dump();
    if (v.size() > 160) v = v.substr(0, 157) + "...";
    out->push_back(path + " = " + v);
  }
}

}  // namespace

Cassette::Cassette(std::filesystem::path file) : file_(std::move(file)) {}

Cassette Cassette::Load(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open cassette");
  Cassette c(file);
  std::string line;
  std::size_t number = 0;
  auto fail = [&](const std::string& expected, const std::string& found) {
    throw InputError(file.string() + ":" + std::to_string(number) + ": expected " + expected +
                     ", found " + found);
  };
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) fail("a JSON object on one line", "invalid JSON");
    if (number == 1) {
      if (j.value("format", "") != kFormat) {
        fail(std::string("a header {\"format\": \"") + kFormat + "\", \"version\": 1}",
             j.dump().substr(0, 80));
      }
      if (!j.contains("version") || !j["version"].is_number_integer() ||
          j["version"].get<int>() != kVersion) {
        fail("version " + std::to_string(kVersion),
             j.contains("version") ? j["version"].dump() : "no version");
      }
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() != "format" && it.key() != "version") {
          fail("only the keys format, version in the header", "\"" + it.key() + "\"");
        }
      }
      continue;
    }
    // each member by type, so an error names its JSON path
    auto member = [&](const json& obj, const std::string& path, const char* key, bool required,
                      bool (json::*is)() const noexcept, const char* type) -> const json* {
      const auto it = obj.find(key);
      if (it == obj.end()) {
        if (required) fail(std::string("a member \"") + key + "\" at " + path, "none");
        return nullptr;
      }
      if (!((*it).*is)()) {
        fail(type + std::string(" at ") + path + "." + key, it->dump().substr(0, 80));
      }
      return &*it;
    };
    auto text = [&](const json& obj, const std::string& path, const char* key, bool required) {
      const json* v = member(obj, path, key, required, &json::is_string, "a string");
      return v ? v->get<std::string>() : std::string();
    };
    // strict: a key the format does not know is refused, as in scenarios and grids
    auto only = [&](const json& obj, const std::string& path,
                    std::initializer_list<const char*> keys) {
      for (auto it = obj.begin(); it != obj.end(); ++it) {
        if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; })) {
          std::string names;
          for (const char* k : keys) names += (names.empty() ? "" : ", ") + std::string(k);
          fail("only the keys " + names + " at " + path, "\"" + it.key() + "\"");
        }
      }
    };
    only(j, "$", {"key", "role", "template_name", "template_hash", "request", "response"});
    CassetteEntry e;
    e.line = number;
    e.key = text(j, "$", "key", true);
    e.role = text(j, "$", "role", false);
    e.template_name = text(j, "$", "template_name", false);
    e.template_hash = text(j, "$", "template_hash", false);
    e.request = *member(j, "$", "request", true, &json::is_object, "an object");
    e.request_sha256 = Sha256Hex(e.request.dump());
    const json& r = *member(j, "$", "response", true, &json::is_object, "an object");
    only(r, "$.response",
         {"status", "body", "duration_s", "attempts", "model", "system_fingerprint"});
    e.response.status =
        member(r, "$.response", "status", true, &json::is_number_integer, "an integer")->get<int>();
    e.response.body = text(r, "$.response", "body", true);
    if (const json* d =
            member(r, "$.response", "duration_s", false, &json::is_number, "a number")) {
      e.response.duration_s = d->get<double>();
    }
    if (const json* a =
            member(r, "$.response", "attempts", false, &json::is_number_integer, "an integer")) {
      e.response.attempts = a->get<int>();
    }
    e.model = text(r, "$.response", "model", false);
    e.system_fingerprint = text(r, "$.response", "system_fingerprint", false);
    c.by_key_[e.key].push_back(c.entries_.size());
    c.entries_.push_back(std::move(e));
  }
  if (number == 0) fail("a header line", "an empty file");
  return c;
}

const CassetteEntry* Cassette::Next(const std::string& key) {
  auto it = by_key_.find(key);
  if (it == by_key_.end()) return nullptr;
  std::size_t& cursor = cursor_[key];
  if (cursor >= it->second.size()) return nullptr;
  const CassetteEntry& e = entries_[it->second[cursor++]];
  if (e.request_sha256 != e.key) {
    throw InputError(file_.string() + ":" + std::to_string(e.line) + ": the entry for key " +
                     e.key + " records a request whose hash is " + e.request_sha256 +
                     ": it answers another request (re-record it, --record-mode all)");
  }
  return &e;
}

void Cassette::Append(CassetteEntry entry) {
  const bool fresh = !std::filesystem::exists(file_) || std::filesystem::file_size(file_) == 0;
  if (!file_.parent_path().empty()) std::filesystem::create_directories(file_.parent_path());
  std::ofstream out(file_, std::ios::binary | std::ios::app);
  if (!out) throw InputError(file_.string() + ": cannot write cassette");
  if (fresh) out << json{{"format", kFormat}, {"version", kVersion}}.dump() << "\n";
  out << EntryToJson(entry).dump() << "\n";
  entry.request_sha256 = Sha256Hex(entry.request.dump());
  entry.line = entries_.size() + 2;  // after the header and the entries before it
  by_key_[entry.key].push_back(entries_.size());
  // a recorded entry counts as replayed for this session (it was just served)
  cursor_[entry.key] = by_key_[entry.key].size();
  entries_.push_back(std::move(entry));
}

bool Cassette::Recordable(const WireResponse& wire, const Response& decoded) {
  // an answer is a 2xx body that decoded as the provider's response shape; an HTTP error, a
  // transport failure or a body that is no response would be replayed as if it were one
  if (wire.status < 200 || wire.status >= 300) return false;
  return decoded.outcome != Outcome::kTransport && decoded.outcome != Outcome::kHttpError;
}

std::string Cassette::DescribeMiss(const json& canonical, std::size_t max_lines) const {
  if (entries_.empty()) return "the cassette " + file_.string() + " has no recorded requests";
  std::vector<std::string> mine;
  Leaves(canonical, "$", &mine);
  const CassetteEntry* best = nullptr;
  std::vector<std::string> best_only_here, best_only_there;
  std::size_t best_score = SIZE_MAX;
  for (const CassetteEntry& e : entries_) {
    std::vector<std::string> theirs;
    Leaves(e.request, "$", &theirs);
    std::vector<std::string> a = mine, b = theirs, only_here, only_there;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only_here));
    std::set_difference(b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(only_there));
    const std::size_t score = only_here.size() + only_there.size();
    if (score < best_score) {
      best_score = score;
      best = &e;
      best_only_here = std::move(only_here);
      best_only_there = std::move(only_there);
    }
  }
  std::ostringstream os;
  os << "nearest recorded request: key " << best->key << " (role " << best->role << ", "
     << best_score << " differing values)\n";
  std::size_t lines = 0;
  for (const auto& l : best_only_there) {
    if (lines++ >= max_lines) break;
    os << "- " << l << "\n";
  }
  for (const auto& l : best_only_here) {
    if (lines++ >= max_lines) break;
    os << "+ " << l << "\n";
  }
  if (lines > max_lines) os << "... (more differences)\n";
  os << "('-' recorded, '+' this request)";
  return os.str();
}

}  // namespace replanbench::vlm
