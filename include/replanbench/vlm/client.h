// The model client interface and its factory.
//
//   ClientOptions opts;                       // cassette, dumps, seed
//   auto client = MakeClient(ParseVlmSpec("synthetic:o4-mini"), opts);
//   Response r = client->Call(request);       // never throws for run-time outcomes
//
// Call() returns every expected failure (transport, HTTP status, truncation, refusal, parse
// errors) as Response::outcome; it throws InputError only for misuse the caller must fix (a
// cassette miss in `none` mode, an unreadable cassette). A Client is not thread-safe: use one
// per episode thread (they may share nothing mutable).
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "replanbench/vlm/config.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

class Client {
 public:
  virtual ~Client() = default;
  virtual Response Call(const Request& request) = 0;
  // The configuration this client was made from (a ScriptedClient reports a synthetic one).
  virtual const VlmConfig& config() const = 0;
};

// Cassette record modes (VCR's): none = replay only, a miss is an error (the CI mode);
// once = record only when the cassette file does not exist yet, else behave as none;
// new_episodes = replay known requests, call the backend for new ones and append them;
// all = always call the backend and append (re-record).
enum class RecordMode { kNone, kOnce, kNewEpisodes, kAll };
const char* RecordModeName(RecordMode m);
std::optional<RecordMode> ParseRecordMode(std::string_view s);  // nullopt if unknown

struct ClientOptions {
  std::filesystem::path cassette;  // "" = no cassette
  RecordMode record_mode = RecordMode::kNone;
  std::filesystem::path dump_requests_dir;  // "" = off; else one JSON file per request body
  std::uint64_t seed = 0;                   // synthetic sampling stream and HTTP retry jitter
  // How the HTTP backend waits between retries, in seconds. Default: sleep. Tests substitute a
  // recorder so no test sleeps.
  std::function<void(double)> sleep;
};

// Makes the client for `config`: HTTP (chat or responses), or synthetic; wrapped in a cassette
// when options.cassette is set, and in a request dumper when options.dump_requests_dir is set.
// Throws InputError for a missing API key variable (named, never its value), an unknown
// synthetic profile, or an unusable cassette.
std::unique_ptr<Client> MakeClient(const VlmConfig& config, const ClientOptions& options = {});

// A scripted client for tests: each Call() pops the next canned answer and writes it in the
// wire format a real model would use (strict JSON in a chat-completions response), so it
// travels through the same response decoder and parser. An empty queue returns kTransport
// with error "scripted client: no answer left".
class ScriptedClient : public Client {
 public:
  struct Item {
    std::string raw_text;  // exact model text to return
    std::string finish_reason = "stop";
    std::string refusal;  // non-empty: a refusal instead of content
    bool transport_failure = false;
    int http_status = 200;  // non-2xx: an HTTP error with an OpenAI error body
  };
  ScriptedClient();
  // Queue a well-formed JSON answer for `role` (ids for fixation, tool, verdict + reason).
  void PushFixation(std::vector<std::string> ids, std::string reason = "scripted");
  void PushTool(std::string tool, std::string reason = "scripted");
  void PushVerdict(bool yes, std::string reason = "scripted");
  void Push(Item item);
  std::size_t remaining() const { return queue_.size(); }
  // Every request received, in order.
  const std::vector<Request>& requests() const { return requests_; }

  Response Call(const Request& request) override;
  const VlmConfig& config() const override { return config_; }

 private:
  VlmConfig config_;
  std::deque<Item> queue_;
  std::vector<Request> requests_;
};

}  // namespace replanbench::vlm
