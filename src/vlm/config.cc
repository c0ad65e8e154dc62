#include "replanbench/vlm/config.h"

#include <algorithm>

#include "replanbench/common/error.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"
#include "replanbench/vlm/synthetic.h"

namespace replanbench::vlm {
namespace {

// whether the authority of an http(s) URL has no port or a port in 1-65535
bool PortOk(const std::string& url) {
  const std::size_t start = url.find("://") + 3;
  std::string authority = url.substr(start, url.find_first_of("/?#", start) - start);
  authority =
      authority.substr(authority.rfind('@') == std::string::npos ? 0 : authority.rfind('@') + 1);
  // an IPv6 literal "[::1]:8000" keeps its colons inside the brackets
  const std::size_t close = authority.rfind(']');
  const std::size_t colon = authority.rfind(':');
  if (colon == std::string::npos || (close != std::string::npos && colon < close)) return true;
  const std::string port = authority.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  const int n = std::stoi(port);
  return n >= 1 && n <= 65535;
}

const std::vector<std::string> kEfforts = {"none", "minimal", "low", "medium", "high", "xhigh"};

VlmConfig ReadOne(JsonReader& r, const std::string& name) {
  VlmConfig c;
  c.name = name;
  c.source = r.file();
  // the oracle is built in (ParseVlmSpec("oracle")), never a configuration file's provider
  std::vector<std::string> providers = AllNames(kProviderNames);
  std::erase(providers, ProviderName(Provider::kOracle));
  std::erase(providers, ProviderName(Provider::kPixel));
  c.provider = *ParseProvider(r.Enum("provider", providers));
  const bool synthetic = c.provider == Provider::kSynthetic;
  if (synthetic) {
    c.profile = r.String("profile");
    c.profiles_file = r.String("profiles_file", "");
    c.model = r.String("model", "synthetic/" + c.profile);
  } else {
    c.base_url = r.String("base_url");
    while (!c.base_url.empty() && c.base_url.back() == '/') c.base_url.pop_back();
    if (!c.base_url.starts_with("http://") && !c.base_url.starts_with("https://")) {
      r.Fail("base_url", "an http:// or https:// URL", "\"" + c.base_url + "\"");
    }
    if (!PortOk(c.base_url)) {
      r.Fail("base_url", "a URL whose port is in 1-65535", "\"" + c.base_url + "\"");
    }
    c.model = r.String("model");
  }
  c.api = *ParseApi(r.Enum("api", AllNames(kApiNames), "chat"));
  if (r.Has("reasoning_effort")) c.reasoning_effort = r.Enum("reasoning_effort", kEfforts);
  c.temperature = r.OptionalNumber("temperature");
  if (c.temperature && (*c.temperature < 0.0 || *c.temperature > 2.0)) {
    r.Fail("temperature", "a number in [0, 2]", std::to_string(*c.temperature));
  }
  if (r.Has("max_output_tokens")) {
    c.max_output_tokens = r.Int("max_output_tokens");
    if (*c.max_output_tokens < 1) {
      r.Fail("max_output_tokens", "a positive integer", std::to_string(*c.max_output_tokens));
    }
  }
  c.api_key_env = r.String("api_key_env", "");
  c.timeout_s = r.Number("timeout_s", c.timeout_s);
  if (!(c.timeout_s > 0.0)) {
    r.Fail("timeout_s", "a positive number of seconds", FormatNumber(c.timeout_s));
  }
  c.connect_timeout_s = r.Number("connect_timeout_s", c.connect_timeout_s);
  if (!(c.connect_timeout_s > 0.0)) {
    r.Fail("connect_timeout_s", "a positive number of seconds", FormatNumber(c.connect_timeout_s));
  }
  c.max_retries = static_cast<int>(r.Int("max_retries", c.max_retries));
  if (c.max_retries < 0 || c.max_retries > 10) {
    r.Fail("max_retries", "an integer in [0, 10]", std::to_string(c.max_retries));
  }
  c.image_detail = r.Enum("image_detail", {"auto", "low", "high"}, "auto");
  c.max_concurrent = static_cast<int>(r.Int("max_concurrent", 0));
  if (c.max_concurrent < 0) {
    r.Fail("max_concurrent", "an integer >= 0 (0 = no limit)", std::to_string(c.max_concurrent));
  }
  c.rpm = r.OptionalNumber("rpm");
  if (c.rpm && !(*c.rpm > 0.0)) {
    r.Fail("rpm", "a positive number of requests per minute", FormatNumber(*c.rpm));
  }
  c.tpm = r.OptionalNumber("tpm");
  if (c.tpm && !(*c.tpm > 0.0)) {
    r.Fail("tpm", "a positive number of tokens per minute", FormatNumber(*c.tpm));
  }
  if (!synthetic && r.Has("profile")) {
    r.Fail("profile", "no \"profile\" key (it is for provider \"synthetic\")", "one");
  }
  r.Finish();
  // provider rules that the file can break
  if (c.api == Api::kResponses && c.provider != Provider::kOpenAi &&
      c.provider != Provider::kVllm && !synthetic) {
    r.Fail("api",
           "\"chat\" (provider " + std::string(ProviderName(c.provider)) + " has no Responses API)",
           "\"responses\"");
  }
  if (c.provider == Provider::kOpenAi && c.api_key_env.empty()) {
    r.Fail("api_key_env", "the name of the environment variable holding the API key", "nothing");
  }
  if (c.provider == Provider::kOpenAi && c.reasoning() && c.temperature) {
    r.Fail("temperature",
           "no temperature for a reasoning configuration (OpenAI rejects it "
           "unless reasoning_effort is \"none\")",
           std::to_string(*c.temperature));
  }
  return c;
}

}  // namespace

std::map<std::string, VlmConfig> LoadVlmConfigs(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  JsonReader top(j, file.string());
  std::map<std::string, VlmConfig> out;
  for (const std::string& name : top.Keys()) {
    if (name == "$comment") {
      top.Raw(name);
      continue;
    }
    // a name the --vlm resolver takes before any file would never reach the entry
    if (SplitVlmSpec(name).kind != VlmSpecKind::kConfigured) {
      top.Fail(name,
               "a configuration name other than \"oracle\" and \"pixel\" and not starting with "
               "\"synthetic:\" (those are built in)",
               "\"" + name + "\"");
    }
    JsonReader r = top.Object(name);
    out.emplace(name, ReadOne(r, name));
  }
  top.Finish();
  if (out.empty()) throw InputError(file.string() + ": expected at least one configuration");
  return out;
}

VlmConfig ParseVlmSpec(const std::string& spec, const std::filesystem::path& config_file,
                       const std::string& where) {
  // the errors name `where` (a grid's file and path) when given
  auto fail = [&where](const std::string& message) {
    return InputError(where.empty() ? message : where + ": " + message);
  };
  const VlmSpecName parts = SplitVlmSpec(spec);
  // a file given explicitly is read whatever the spec names, so an entry the built-in names
  // would shadow is refused instead of silently ignored
  if (!config_file.empty() && parts.kind != VlmSpecKind::kConfigured) LoadVlmConfigs(config_file);
  if (parts.kind == VlmSpecKind::kOracle) {
    VlmConfig c;
    c.name = spec;
    c.provider = Provider::kOracle;
    c.model = "oracle";
    c.source = "--vlm oracle";
    return c;
  }
  if (parts.kind == VlmSpecKind::kPixel) {
    VlmConfig c;
    c.name = spec;
    c.provider = Provider::kPixel;
    c.model = "pixel";
    c.source = "--vlm pixel";
    return c;
  }
  if (parts.kind == VlmSpecKind::kSynthetic) {
    VlmConfig c;
    c.name = spec;
    c.provider = Provider::kSynthetic;
    c.source = "--vlm " + spec;
    c.profile = parts.base;
    if (auto label = ParseProfileLabel(spec, where.empty() ? c.source : where)) {
      c.profile_overrides = label->overrides;
      for (const auto& [name, value] : c.profile_overrides) {
        if (!FindProfileParameter(name)) {
          throw fail(c.source + ": expected a synthetic-profile parameter (" +
                     ProfileParameterNames() + "), found \"" + name + "\"");
        }
      }
    }
    c.model = "synthetic/" + c.profile;
    if (c.profile.empty()) {
      throw fail("--vlm " + spec + ": expected synthetic:PROFILE, found no profile name");
    }
    return c;
  }
  const std::filesystem::path file =
      config_file.empty() ? DataPath("configs/vlm.json") : config_file;
  auto all = LoadVlmConfigs(file);
  auto it = all.find(spec);
  if (it == all.end()) {
    std::string names;
    for (const auto& [n, c] : all) names += (names.empty() ? "" : ", ") + n;
    throw fail(file.string() + ": no configuration named \"" + spec + "\" (found: " + names +
               "; or use synthetic:PROFILE, oracle or pixel)");
  }
  return it->second;
}

}  // namespace replanbench::vlm
