// Cassettes: versioned JSON-lines recordings of model calls, for replay without a network.
//
// Line 1 is {"format": "replanbench-vlm-cassette", "version": 1}; every further line is one
// call: {"key", "request", "response" {"status", "body", "duration_s", "attempts", "model",
// "system_fingerprint"}, "role", "template_name", "template_hash"}, no other keys. "key" is the
// SHA-256 of the canonical "request" (wire.h, CassetteKey): it ignores base_url, headers and PNG
// encoding; identical requests replay in recorded order. Only answers are recorded (Recordable).
//
// Threads: a Cassette belongs to one client. Errors: InputError naming the file and line for a
// bad header or line, an unknown key, a file that cannot be read or written, and (on replay) an
// entry whose request does not hash to its key.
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
  std::size_t line = 0;        // the entry's line in the file (for errors)
  std::string request_sha256;  // SHA-256 of request.dump(), checked against `key` on replay
};

class Cassette {
 public:
  static constexpr int kVersion = 1;

  // An empty cassette bound to `file` (written on the first Append).
  explicit Cassette(std::filesystem::path file);
  // Reads `file`; throws InputError (file, line, what was expected) for a bad header, an
  // unsupported version or a malformed line.
  static Cassette Load(const std::filesystem::path& file);

  // The next unreplayed entry for `key` in recorded order, or nullptr. Throws InputError (file,
  // line, both hashes) when that entry's recorded request does not hash to `key`.
  const CassetteEntry* Next(const std::string& key);
  // Appends an entry to memory and to the file (creating it with its header).
  void Append(CassetteEntry entry);
  // A miss message: the nearest recorded request (fewest differing leaves) and a line diff of the
  // two canonical requests (at most `max_lines` lines).
  std::string DescribeMiss(const nlohmann::json& canonical, std::size_t max_lines = 40) const;

  // Whether a response may be recorded and replayed as an answer: a 2xx body that `decoded`
  // (DecodeWireResponse of it) read as the provider's response shape.
  static bool Recordable(const WireResponse& wire, const Response& decoded);

  const std::vector<CassetteEntry>& entries() const { return entries_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::vector<CassetteEntry> entries_;
  std::map<std::string, std::vector<std::size_t>> by_key_;
  std::map<std::string, std::size_t> cursor_;
};

}  // namespace replanbench::vlm
