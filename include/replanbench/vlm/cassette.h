// Cassettes: versioned JSON-lines recordings of model calls, for replay without a network.
//
// Line 1 is a header {"format": "replanbench-vlm-cassette", "version": 1}; every further line
// is one call: {"key", "request" (canonical, images as pixel hashes), "response" {"status",
// "body", "duration_s", "model", "system_fingerprint"}, "role", "template_name",
// "template_hash"}. Keys are CassetteKey() (wire.h): SHA-256 of the canonical request, so they
// ignore base_url, headers and PNG encoding. Identical requests replay in recorded order. Only
// final non-transient responses are recorded: transport failures, 408/409/429 and 5xx never are,
// so they are never replayed as answers. Headers (and so the Authorization key) never are.
//
// Threads: a Cassette belongs to one client (record with one writer, --jobs 1). Errors: a bad
// header or line, or a file that cannot be read or written, is an InputError naming the file (and
// the line); a miss in `none` mode is the client's InputError with a diff to the nearest request.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "replanbench/vlm/wire.h"

namespace replanbench::vlm {

struct CassetteEntry {
  std::string key;
  nlohmann::json request;  // CanonicalRequest()
  WireResponse response;   // status, body, duration_s (headers are not recorded)
  std::string model;
  std::string system_fingerprint;
  std::string role;
  std::string template_name;
  std::string template_hash;
};

class Cassette {
 public:
  static constexpr int kVersion = 1;

  // An empty cassette bound to `file` (written on the first Append).
  explicit Cassette(std::filesystem::path file);
  // Reads `file`; throws InputError (file, line, what was expected) for a bad header, an
  // unsupported version or a malformed line.
  static Cassette Load(const std::filesystem::path& file);

  // The next unreplayed entry for `key` in recorded order, or nullptr.
  const CassetteEntry* Next(const std::string& key);
  // Appends an entry to memory and to the file (creating it with its header).
  void Append(CassetteEntry entry);
  // A miss message: the nearest recorded request (fewest differing leaves) and a line diff of the
  // two canonical requests (at most `max_lines` lines).
  std::string DescribeMiss(const nlohmann::json& canonical, std::size_t max_lines = 40) const;

  // Whether a response may be recorded and replayed as an answer (not transient).
  static bool Recordable(const WireResponse& r);

  const std::vector<CassetteEntry>& entries() const { return entries_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::vector<CassetteEntry> entries_;
  std::map<std::string, std::vector<std::size_t>> by_key_;
  std::map<std::string, std::size_t> cursor_;
};

}  // namespace replanbench::vlm
