#include "replanbench/vlm/client.h"

#include <atomic>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "backend.h"
#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/rng.h"
#include "replanbench/vlm/cassette.h"
#include "replanbench/vlm/perfect_model.h"
#include "replanbench/vlm/pixel_model.h"
#include "replanbench/vlm/synthetic.h"
#include "replanbench/vlm/throttle.h"

namespace replanbench::vlm {
namespace internal {
namespace {

class SyntheticBackend : public Backend {
 public:
  SyntheticBackend(SyntheticProfile profile, std::uint64_t seed)
      : profile_(std::move(profile)), rng_(Mix64(seed ^ HashString("synthetic"))) {}

  WireResponse Send(const Request& request, const WireRequest&) override {
    const std::uint64_t seed = request.sample_seed != 0
                                   ? Mix64(request.sample_seed ^ HashString(RoleName(request.role)))
                                   : rng_.NextU64();
    SyntheticReply reply = SyntheticAnswer(profile_, request, seed);
    WireResponse w;
    w.status = 200;
    w.body = std::move(reply.body);
    w.duration_s = reply.latency_s;
    w.attempts = 0;  // no HTTP
    return w;
  }
  bool modelled() const override { return true; }

 private:
  SyntheticProfile profile_;
  Rng rng_;
};

// the perfect model (perfect_model.h): reads the rendered prompt; its checkers read the Oracle
class PerfectBackend : public Backend {
 public:
  WireResponse Send(const Request& request, const WireRequest&) override {
    WireResponse w;
    w.status = 200;
    w.body = PerfectModelBody(request);
    w.duration_s = 0.0;
    w.attempts = 0;  // no HTTP
    return w;
  }
  bool modelled() const override { return true; }
};

// the pixel agent (pixel_model.h): reads the rendered prompt and the images, never the Oracle
class PixelBackend : public Backend {
 public:
  explicit PixelBackend(const PixelCalibration& calibration) : calibration_(calibration) {}
  WireResponse Send(const Request& request, const WireRequest&) override {
    WireResponse w;
    w.status = 200;
    w.body = PixelModelBody(request, calibration_);
    w.duration_s = 0.0;
    w.attempts = 0;  // no HTTP
    return w;
  }
  bool modelled() const override { return true; }

 private:
  const PixelCalibration& calibration_;
};

}  // namespace

std::unique_ptr<Backend> MakeSyntheticBackend(const VlmConfig& config,
                                              const ClientOptions& options) {
  return std::make_unique<SyntheticBackend>(
      ResolveSyntheticProfile(config.profiles_file, config.profile, config.profile_overrides,
                              config.source),
      options.seed);
}

}  // namespace internal

namespace {

std::atomic<std::uint64_t> g_dump_counter{0};

// backend + optional cassette + optional request dumps
class BackendClient : public Client {
 public:
  BackendClient(VlmConfig config, ClientOptions options, std::unique_ptr<internal::Backend> backend,
                std::unique_ptr<Cassette> cassette, bool record)
      : config_(std::move(config)),
        options_(std::move(options)),
        backend_(std::move(backend)),
        cassette_(std::move(cassette)),
        record_(record) {}

  Response Call(const Request& request) override {
    // a synthetic model without dumps never needs the body (PNG encoding is most of a
    // synthetic call's cost); the key comes from pixel hashes, never from decoding PNGs
    const bool need_wire = !backend_->modelled() || !options_.dump_requests_dir.empty();
    const WireRequest wire = need_wire ? BuildWireRequest(config_, request) : WireRequest{};
    const Api api = backend_->modelled() ? Api::kChat : config_.api;
    nlohmann::json canonical = CanonicalRequestFor(config_, request);
    const std::string key = Sha256Hex(canonical.dump());
    if (!options_.dump_requests_dir.empty()) Dump(request, wire, key);

    // replay
    if (cassette_ && options_.record_mode != RecordMode::kAll) {
      if (const CassetteEntry* e = cassette_->Next(key)) {
        Response r = DecodeWireResponse(api, e->response, request);
        r.replayed = true;
        r.latency_modelled = config_.provider == Provider::kSynthetic ||
                             config_.provider == Provider::kOracle ||
                             config_.provider == Provider::kPixel;
        r.cassette_key = key;
        return r;
      }
      if (!record_) {
        throw InputError("cassette " + cassette_->file().string() + " (record mode " +
                         RecordModeName(options_.record_mode) + "): no recorded answer for this " +
                         RoleName(request.role) + " request (key " + key + ")\n" +
                         cassette_->DescribeMiss(canonical));
      }
    }
    const WireResponse w = backend_->Send(request, wire);
    Response r = DecodeWireResponse(api, w, request);
    r.latency_modelled = backend_->modelled();
    r.cassette_key = key;
    if (cassette_ && record_ && Cassette::Recordable(w, r)) {
      CassetteEntry e;
      e.key = key;
      e.request = std::move(canonical);
      e.response = w;
      e.response.headers.clear();
      e.model = r.model;
      e.system_fingerprint = r.system_fingerprint;
      e.role = RoleName(request.role);
      e.template_name = request.template_name;
      e.template_hash = request.template_hash;
      cassette_->Append(std::move(e));
    }
    return r;
  }

  const VlmConfig& config() const override { return config_; }

 private:
  void Dump(const Request& request, const WireRequest& wire, const std::string& key) {
    std::filesystem::create_directories(options_.dump_requests_dir);
    char name[96];
    std::snprintf(name, sizeof name, "%06llu-%s.json",
                  static_cast<unsigned long long>(++g_dump_counter), RoleName(request.role));
    nlohmann::json doc = {{"configuration", config_.name},
                          {"provider", ProviderName(config_.provider)},
                          {"url_path", wire.path},
                          {"template_name", request.template_name},
                          {"template_hash", request.template_hash},
                          {"cassette_key", key},
                          {"body", wire.body}};
    std::ofstream out(options_.dump_requests_dir / name, std::ios::binary);
    if (!out) throw InputError((options_.dump_requests_dir / name).string() + ": cannot write");
    out << doc.dump(2) << "\n";
  }

  VlmConfig config_;
  ClientOptions options_;
  std::unique_ptr<internal::Backend> backend_;
  std::unique_ptr<Cassette> cassette_;
  bool record_;
};

// a backend that must never be reached (replay-only clients need no key and no network)
class NoBackend : public internal::Backend {
 public:
  WireResponse Send(const Request&, const WireRequest&) override {
    WireResponse w;
    w.transport_error = "replay-only client";
    return w;
  }
};

}  // namespace

std::unique_ptr<Client> MakeClient(const VlmConfig& config, const ClientOptions& options) {
  std::unique_ptr<Cassette> cassette;
  bool record = false;
  if (!options.cassette.empty()) {
    const bool exists = std::filesystem::exists(options.cassette);
    switch (options.record_mode) {
      case RecordMode::kNone:
        if (!exists) {
          throw InputError(options.cassette.string() +
                           ": cassette not found (record mode none replays only; use "
                           "--record-mode once to record it)");
        }
        break;
      case RecordMode::kOnce:
        record = !exists;
        break;
      case RecordMode::kNewEpisodes:
      case RecordMode::kAll:
        record = true;
        break;
    }
    cassette = std::make_unique<Cassette>(exists ? Cassette::Load(options.cassette)
                                                 : Cassette(options.cassette));
  }
  const Cassette* cassette_ptr = cassette.get();
  std::unique_ptr<internal::Backend> backend;
  if (config.provider == Provider::kSynthetic) {
    backend = internal::MakeSyntheticBackend(config, options);
  } else if (config.provider == Provider::kOracle) {
    backend = std::make_unique<internal::PerfectBackend>();
  } else if (config.provider == Provider::kPixel) {
    backend = std::make_unique<internal::PixelBackend>(DefaultPixelCalibration());
  } else if (cassette && !record) {
    backend = std::make_unique<NoBackend>();
  } else {
    backend = internal::MakeHttpBackend(config, options);
  }
  auto client = std::make_unique<BackendClient>(config, options, std::move(backend),
                                                std::move(cassette), record);
  // a client that reaches a server obeys the throughput limits (throttle.h)
  const bool live = config.provider != Provider::kSynthetic &&
                    config.provider != Provider::kOracle && config.provider != Provider::kPixel &&
                    (!cassette_ptr || record);
  if (live) return WithThrottle(std::move(client));
  return client;
}

// ---------------------------------------------------------------------------------------------

namespace {
ScriptedClient::Item TextItem(std::string text) {
  ScriptedClient::Item item;
  item.raw_text = std::move(text);
  return item;
}
}  // namespace

ScriptedClient::ScriptedClient() {
  config_.name = "scripted";
  config_.provider = Provider::kSynthetic;
  config_.model = "scripted";
  config_.source = "ScriptedClient";
}

void ScriptedClient::PushFixation(std::vector<std::string> ids, std::string reason) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const std::string& id = ids[k];
    const bool numeric =
        !id.empty() && id.size() < 10 && id.find_first_not_of("0123456789") == std::string::npos;
    const std::string key = "new_grasp_" + std::to_string(k + 1);
    if (numeric) {
      j[key] = std::stoll(id);
    } else {
      j[key] = id;  // a non-numeric id is a schema error, as from a real model
    }
  }
  j["reason"] = std::move(reason);
  Push(TextItem(j.dump()));
}

void ScriptedClient::PushTool(std::string tool, std::string reason) {
  Push(TextItem(
      nlohmann::json{{"new_tool", std::move(tool)}, {"reason", std::move(reason)}}.dump()));
}

void ScriptedClient::PushVerdict(bool yes, std::string reason) {
  Push(TextItem(
      nlohmann::json{{"verdict", yes ? "YES" : "NO"}, {"reason", std::move(reason)}}.dump()));
}

void ScriptedClient::Push(Item item) { queue_.push_back(std::move(item)); }

Response ScriptedClient::Call(const Request& request) {
  requests_.push_back(request);
  WireResponse w;
  if (queue_.empty()) {
    w.transport_error = "scripted client: no answer left";
    return DecodeWireResponse(Api::kChat, w, request);
  }
  Item item = std::move(queue_.front());
  queue_.pop_front();
  if (item.transport_failure) {
    w.transport_error = "scripted client: transport failure";
    return DecodeWireResponse(Api::kChat, w, request);
  }
  w.status = item.http_status;
  w.attempts = 1;
  if (item.http_status < 200 || item.http_status >= 300) {
    w.body = nlohmann::json{{"error",
                             {{"message", "scripted HTTP error"},
                              {"type", "server_error"},
                              {"param", nullptr},
                              {"code", nullptr}}}}
                 .dump();
  } else {
    nlohmann::json message = {{"role", "assistant"}};
    message["content"] = item.refusal.empty() ? nlohmann::json(item.raw_text) : nullptr;
    message["refusal"] = item.refusal.empty() ? nullptr : nlohmann::json(item.refusal);
    w.body = nlohmann::json{{"id", "scripted"},
                            {"object", "chat.completion"},
                            {"created", 0},
                            {"model", "scripted"},
                            {"choices",
                             nlohmann::json::array({{{"index", 0},
                                                     {"message", message},
                                                     {"logprobs", nullptr},
                                                     {"finish_reason", item.finish_reason}}})}}
                 .dump();
  }
  Response r = DecodeWireResponse(Api::kChat, w, request);
  r.latency_modelled = true;
  return r;
}

}  // namespace replanbench::vlm
