#include "replanbench/vlm/types.h"

#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::vlm {

const char* RoleName(Role role) {
  switch (role) {
    case Role::kSelectFixation: return "select_fixation";
    case Role::kSelectTools: return "select_tools";
    case Role::kInternal: return "internal";
    case Role::kExternal: return "external";
  }
  return "?";
}

bool ParseRole(const std::string& s, Role* out) {
  for (Role r : {Role::kSelectFixation, Role::kSelectTools, Role::kInternal, Role::kExternal}) {
    if (s == RoleName(r)) {
      *out = r;
      return true;
    }
  }
  return false;
}

ContentPart ContentPart::Text(std::string t) {
  ContentPart p;
  p.text = std::move(t);
  return p;
}

ContentPart ContentPart::Picture(std::shared_ptr<const Image> img) {
  ContentPart p;
  p.image = std::move(img);
  return p;
}

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kNone: return "";
    case Verdict::kYes: return "YES";
    case Verdict::kNo: return "NO";
  }
  return "";
}

const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kOk: return "ok";
    case Outcome::kTransport: return "transport";
    case Outcome::kHttpError: return "http_error";
    case Outcome::kTruncated: return "truncated";
    case Outcome::kRefusal: return "refusal";
    case Outcome::kContentFilter: return "content_filter";
    case Outcome::kEmpty: return "empty";
    case Outcome::kParseError: return "parse_error";
    case Outcome::kSchemaError: return "schema_error";
    case Outcome::kInvalidIds: return "invalid_ids";
  }
  return "?";
}

const char* ProviderName(Provider p) {
  switch (p) {
    case Provider::kOpenAi: return "openai";
    case Provider::kVllm: return "vllm";
    case Provider::kOllama: return "ollama";
    case Provider::kLlamaCpp: return "llamacpp";
    case Provider::kLmStudio: return "lmstudio";
    case Provider::kSynthetic: return "synthetic";
    case Provider::kOracle: return "oracle";
  }
  return "?";
}

const char* ApiName(Api a) { return a == Api::kChat ? "chat" : "responses"; }

const char* RecordModeName(RecordMode m) {
  switch (m) {
    case RecordMode::kNone: return "none";
    case RecordMode::kOnce: return "once";
    case RecordMode::kNewEpisodes: return "new_episodes";
    case RecordMode::kAll: return "all";
  }
  return "?";
}

bool ParseRecordMode(const std::string& s, RecordMode* out) {
  for (RecordMode m :
       {RecordMode::kNone, RecordMode::kOnce, RecordMode::kNewEpisodes, RecordMode::kAll}) {
    if (s == RecordModeName(m)) {
      *out = m;
      return true;
    }
  }
  return false;
}

}  // namespace replanbench::vlm
