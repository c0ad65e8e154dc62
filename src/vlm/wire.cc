#include "replanbench/vlm/wire.h"

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/vlm/answer.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

constexpr std::string_view kPngPrefix = "data:image/png;base64,";

std::string Short(std::string_view s, std::size_t n = 120) {
  std::string out(s.substr(0, n));
  if (s.size() > n) out += "...";
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

json SchemaOf(const Request& request) {
  const std::string& text =
      request.response_schema.empty() ? AnswerSchema(request.role) : request.response_schema;
  json schema = json::parse(text, nullptr, false);
  if (schema.is_discarded()) throw InputError("request response_schema: invalid JSON schema text");
  return schema;
}

std::string SchemaName(const Request& request) {
  return request.schema_name.empty() ? AnswerSchemaName(request.role) : request.schema_name;
}

// the merged generation settings
struct Settings {
  std::optional<double> temperature;
  std::optional<std::string> effort;
  std::optional<std::int64_t> max_tokens;
};

Settings Merge(const VlmConfig& c, const Request& r) {
  Settings s;
  s.temperature = r.settings.temperature ? r.settings.temperature : c.temperature;
  s.effort = r.settings.reasoning_effort ? r.settings.reasoning_effort : c.reasoning_effort;
  s.max_tokens = r.settings.max_output_tokens ? r.settings.max_output_tokens : c.max_output_tokens;
  return s;
}

bool IsHostedRules(Provider p) {
  return p == Provider::kOpenAi || p == Provider::kSynthetic || p == Provider::kOracle ||
         p == Provider::kPixel;
}

// temperature: hosted reasoning models reject it; local servers always get it explicitly
std::optional<double> TemperatureToSend(const VlmConfig& c, const Settings& s) {
  const ProviderProfile& prof = ProfileOf(c.provider);
  const bool reasoning = s.effort && *s.effort != "none";
  if (IsHostedRules(c.provider)) {
    if (reasoning) return std::nullopt;
    return s.temperature;
  }
  if (prof.temperature_always) return s.temperature.value_or(0.0);
  return s.temperature;
}

}  // namespace

const ProviderProfile& ProfileOf(Provider p) {
  static const ProviderProfile openai{"max_completion_tokens", false, true, true, ""};
  static const ProviderProfile vllm{"max_tokens", true, false, true, "reasoning"};
  static const ProviderProfile ollama{"max_tokens", true, false, false, "reasoning"};
  static const ProviderProfile llamacpp{"max_tokens", true, false, false, "reasoning_content"};
  static const ProviderProfile lmstudio{"max_tokens", true, false, false, "reasoning_content"};
  switch (p) {
    case Provider::kOpenAi:
    case Provider::kSynthetic:
    case Provider::kOracle:
    case Provider::kPixel:
      return openai;
    case Provider::kVllm:
      return vllm;
    case Provider::kOllama:
      return ollama;
    case Provider::kLlamaCpp:
      return llamacpp;
    case Provider::kLmStudio:
      return lmstudio;
  }
  return openai;
}

std::string PngDataUrl(const Image& image) {
  return std::string(kPngPrefix) + Base64Encode(EncodePng(image));
}

namespace {

// the image as sent, or as the canonical form writes it (no PNG encoding needed)
json ImageValue(const Image& image, bool canonical) {
  if (canonical) return json{{"pixel_hash", PixelHash(image)}};
  return PngDataUrl(image);
}

WireRequest Build(const VlmConfig& config, const Request& request, bool canonical) {
  const ProviderProfile& prof = ProfileOf(config.provider);
  const Settings s = Merge(config, request);
  const std::optional<double> temperature = TemperatureToSend(config, s);
  const bool reasoning = s.effort && *s.effort != "none";
  WireRequest w;
  json& b = w.body;
  b["model"] = config.model;
  if (config.api == Api::kChat) {
    w.path = "/chat/completions";
    json messages = json::array();
    if (!request.system_prompt.empty()) {
      const bool developer = prof.system_role_developer && reasoning;
      messages.push_back(
          {{"role", developer ? "developer" : "system"}, {"content", request.system_prompt}});
    }
    json content = json::array();
    for (const ContentPart& part : request.user_content) {
      if (part.is_image()) {
        content.push_back(
            {{"type", "image_url"},
             {"image_url",
              {{"url", ImageValue(*part.image, canonical)}, {"detail", config.image_detail}}}});
      } else {
        content.push_back({{"type", "text"}, {"text", part.text}});
      }
    }
    messages.push_back({{"role", "user"}, {"content", content}});
    b["messages"] = messages;
    b["response_format"] = {
        {"type", "json_schema"},
        {"json_schema",
         {{"name", SchemaName(request)}, {"schema", SchemaOf(request)}, {"strict", true}}}};
    if (s.max_tokens) b[prof.token_cap_field] = *s.max_tokens;
    if (s.effort) b["reasoning_effort"] = *s.effort;
    if (temperature) b["temperature"] = *temperature;
  } else {
    if (!prof.supports_responses) {
      throw InputError(config.source + ": at $." + config.name + ".api: provider " +
                       ProviderName(config.provider) + " has no Responses API");
    }
    w.path = "/responses";
    if (!request.system_prompt.empty()) b["instructions"] = request.system_prompt;
    json content = json::array();
    for (const ContentPart& part : request.user_content) {
      if (part.is_image()) {
        content.push_back({{"type", "input_image"},
                           {"image_url", ImageValue(*part.image, canonical)},
                           {"detail", config.image_detail}});
      } else {
        content.push_back({{"type", "input_text"}, {"text", part.text}});
      }
    }
    b["input"] = json::array({{{"type", "message"}, {"role", "user"}, {"content", content}}});
    b["text"] = {{"format",
                  {{"type", "json_schema"},
                   {"name", SchemaName(request)},
                   {"schema", SchemaOf(request)},
                   {"strict", true}}}};
    if (s.max_tokens) b["max_output_tokens"] = *s.max_tokens;
    if (s.effort) b["reasoning"] = {{"effort", *s.effort}};
    if (temperature) b["temperature"] = *temperature;
    b["store"] = false;
  }
  return w;
}

}  // namespace

WireRequest BuildWireRequest(const VlmConfig& config, const Request& request) {
  return Build(config, request, /*canonical=*/false);
}

json CanonicalRequestFor(const VlmConfig& config, const Request& request) {
  const WireRequest w = Build(config, request, /*canonical=*/true);
  return json{{"path", w.path}, {"body", w.body}};
}

std::string RequestKey(const VlmConfig& config, const Request& request) {
  return Sha256Hex(CanonicalRequestFor(config, request).dump());
}

namespace {

// "HTTP 429: message (type rate_limit_exceeded, code ...)" from any provider's error shape
std::string ErrorDetail(int status, const std::string& body) {
  std::string detail = "HTTP " + std::to_string(status);
  json j = json::parse(body, nullptr, false);
  if (j.is_discarded()) {
    if (!body.empty()) detail += ": " + Short(body);
    return detail;
  }
  const json* e = &j;
  if (j.is_object() && j.contains("error")) e = &j["error"];
  if (e->is_string()) return detail + ": " + Short(e->get<std::string>());
  if (e->is_object()) {
    if (e->contains("message") && (*e)["message"].is_string()) {
      detail += ": " + Short((*e)["message"].get<std::string>());
    } else if (e->contains("detail")) {
      detail += ": " + Short((*e)["detail"].dump());
    }
    std::string extra;
    if (e->contains("type") && (*e)["type"].is_string()) {
      extra += "type " + (*e)["type"].get<std::string>();
    }
    if (e->contains("code") && !(*e)["code"].is_null()) {
      const json& code = (*e)["code"];
      extra += std::string(extra.empty() ? "" : ", ") + "code " +
               (code.is_string() ? code.get<std::string>() : code.dump());
    }
    if (!extra.empty()) detail += " (" + extra + ")";
    return detail;
  }
  return detail + ": " + Short(body);
}

std::int64_t IntAt(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) return 0;
  const json& v = j[key];
  return v.is_number_integer() || v.is_number_unsigned() ? v.get<std::int64_t>() : 0;
}

std::string StringAt(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_string()) return "";
  return j[key].get<std::string>();
}

void Parse(Response* r, const Request& request) {
  ParseResult p = ParseAnswer(request.role, r->raw_text, r->finish_reason, request.allowed_ids,
                              request.grip_limits ? &*request.grip_limits : nullptr);
  r->outcome = p.outcome;
  r->answer = std::move(p.answer);
  r->extraction = std::move(p.extraction);
  r->error = std::move(p.error);
}

void DecodeChat(const json& j, const Request& request, Response* r) {
  const json& choices = j.contains("choices") ? j["choices"] : json();
  if (!choices.is_array() || choices.empty() || !choices[0].is_object()) {
    r->outcome = Outcome::kHttpError;
    r->error = "response has no choices[0]";
    return;
  }
  const json& choice = choices[0];
  r->finish_reason = StringAt(choice, "finish_reason");
  const json& msg = choice.contains("message") ? choice["message"] : json::object();
  if (msg.is_object() && msg.contains("content")) {
    const json& c = msg["content"];
    if (c.is_string()) {
      r->raw_text = c.get<std::string>();
    } else if (c.is_array()) {  // some servers return content parts
      for (const json& part : c) r->raw_text += StringAt(part, "text");
    }
  }
  for (const char* field : {"reasoning", "reasoning_content"}) {
    if (r->reasoning_text.empty()) r->reasoning_text = StringAt(msg, field);
  }
  const std::string refusal = StringAt(msg, "refusal");
  const json& usage = j.contains("usage") ? j["usage"] : json::object();
  r->usage.prompt_tokens = IntAt(usage, "prompt_tokens");
  r->usage.completion_tokens = IntAt(usage, "completion_tokens");
  r->usage.total_tokens = IntAt(usage, "total_tokens");
  if (usage.is_object() && usage.contains("completion_tokens_details")) {
    r->usage.reasoning_tokens = IntAt(usage["completion_tokens_details"], "reasoning_tokens");
  }
  if (r->finish_reason == "length") {
    r->outcome = Outcome::kTruncated;
    r->error = "the answer was cut at the token cap (finish_reason length)";
    return;
  }
  if (!refusal.empty()) {
    r->outcome = Outcome::kRefusal;
    r->error = "the model refused: " + Short(refusal);
    return;
  }
  Parse(r, request);
}

void DecodeResponses(const json& j, const Request& request, Response* r) {
  const std::string status = StringAt(j, "status");
  std::string refusal;
  if (j.contains("output") && j["output"].is_array()) {
    for (const json& item : j["output"]) {
      if (StringAt(item, "type") == "reasoning" && item.contains("summary") &&
          item["summary"].is_array()) {
        for (const json& s : item["summary"]) r->reasoning_text += StringAt(s, "text");
      }
      if (StringAt(item, "type") != "message" || !item.contains("content") ||
          !item["content"].is_array()) {
        continue;
      }
      for (const json& part : item["content"]) {
        const std::string type = StringAt(part, "type");
        if (type == "output_text") r->raw_text += StringAt(part, "text");
        if (type == "refusal") refusal += StringAt(part, "refusal");
      }
    }
  }
  const json& usage = j.contains("usage") ? j["usage"] : json::object();
  r->usage.prompt_tokens = IntAt(usage, "input_tokens");
  r->usage.completion_tokens = IntAt(usage, "output_tokens");
  r->usage.total_tokens = IntAt(usage, "total_tokens");
  if (usage.is_object() && usage.contains("output_tokens_details")) {
    r->usage.reasoning_tokens = IntAt(usage["output_tokens_details"], "reasoning_tokens");
  }
  if (status == "failed") {
    r->outcome = Outcome::kHttpError;
    r->error = "response status failed: " +
               (j.contains("error") ? Short(j["error"].dump()) : std::string("no detail"));
    return;
  }
  r->finish_reason = "stop";
  if (status == "incomplete") {
    std::string reason;
    if (j.contains("incomplete_details") && j["incomplete_details"].is_object()) {
      reason = StringAt(j["incomplete_details"], "reason");
    }
    r->finish_reason = reason == "content_filter" ? "content_filter" : "incomplete";
  }
  if (r->finish_reason == "incomplete") {
    r->outcome = Outcome::kTruncated;
    r->error = "the response is incomplete (max_output_tokens)";
    return;
  }
  if (!refusal.empty()) {
    r->outcome = Outcome::kRefusal;
    r->error = "the model refused: " + Short(refusal);
    return;
  }
  Parse(r, request);
}

}  // namespace

Response DecodeWireResponse(Api api, const WireResponse& wire, const Request& request) {
  Response r;
  r.latency_s = wire.duration_s;
  r.http_status = wire.status;
  r.http_attempts = wire.attempts;
  if (wire.status == 0) {
    r.outcome = Outcome::kTransport;
    r.error = wire.transport_error.empty() ? "no response" : wire.transport_error;
    return r;
  }
  if (wire.status < 200 || wire.status >= 300) {
    r.outcome = Outcome::kHttpError;
    r.error = ErrorDetail(wire.status, wire.body);
    return r;
  }
  json j = json::parse(wire.body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    r.outcome = Outcome::kHttpError;
    r.error = "HTTP " + std::to_string(wire.status) +
              " body is not a JSON object: " + Short(wire.body, 80);
    return r;
  }
  r.model = StringAt(j, "model");
  r.system_fingerprint = StringAt(j, "system_fingerprint");
  if (api == Api::kChat) {
    DecodeChat(j, request, &r);
  } else {
    DecodeResponses(j, request, &r);
  }
  return r;
}

namespace {

void Canonicalise(json& j) {
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    if (s.starts_with("data:image/")) {
      const std::size_t comma = s.find(',');
      std::string hash;
      if (comma != std::string::npos) {
        auto decoded = DecodePng(Base64Decode(std::string_view(s).substr(comma + 1)));
        if (decoded) hash = PixelHash(*decoded);
      }
      j = hash.empty() ? json{{"data_sha256", Sha256Hex(s)}} : json{{"pixel_hash", hash}};
    }
  } else if (j.is_array()) {
    for (json& e : j) Canonicalise(e);
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) Canonicalise(it.value());
  }
}

}  // namespace

json CanonicalRequest(const WireRequest& wire) {
  json body = wire.body;
  Canonicalise(body);
  return json{{"path", wire.path}, {"body", body}};
}

std::string CassetteKey(const WireRequest& wire) {
  return Sha256Hex(CanonicalRequest(wire).dump());
}

}  // namespace replanbench::vlm
