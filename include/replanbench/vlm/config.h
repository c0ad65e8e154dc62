// VLM configurations: a JSON file that maps a name to settings (configs/vlm.json), loaded
// strictly, so the paper's three columns are data. Keys: provider (openai | vllm | ollama |
// llamacpp | lmstudio | synthetic), base_url, api (chat | responses), model, reasoning_effort,
// temperature, max_output_tokens, api_key_env, timeout_s, connect_timeout_s, max_retries,
// image_detail, profile and profiles_file (synthetic), max_concurrent, rpm, tpm (throttle.h).
// Names the --vlm resolver takes first ("oracle", "pixel", "synthetic:...") are refused as keys.
//
// Units: seconds (timeouts). Configurations are plain values (thread-safe to read). Errors:
// InputError naming the file and JSON path for a bad file, an unknown name or key, a
// non-positive timeout (with its value) or a base_url port outside 1-65535.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "replanbench/common/enum_names.h"

namespace replanbench::vlm {

// kOracle is the built-in perfect model (perfect_model.h), made only by ParseVlmSpec("oracle");
// kPixel the built-in pixel agent (pixel_model.h), made only by ParseVlmSpec("pixel").
enum class Provider { kOpenAi, kVllm, kOllama, kLlamaCpp, kLmStudio, kSynthetic, kOracle, kPixel };
inline constexpr auto kProviderNames = std::to_array<EnumName<Provider>>({
    {Provider::kOpenAi, "openai"},
    {Provider::kVllm, "vllm"},
    {Provider::kOllama, "ollama"},
    {Provider::kLlamaCpp, "llamacpp"},
    {Provider::kLmStudio, "lmstudio"},
    {Provider::kSynthetic, "synthetic"},
    {Provider::kOracle, "oracle"},
    {Provider::kPixel, "pixel"},
});
static_assert(CoversEnum(kProviderNames));
const char* ProviderName(Provider p);  // "openai", "vllm", ...
std::optional<Provider> ParseProvider(std::string_view s);

enum class Api { kChat, kResponses };
inline constexpr auto kApiNames =
    std::to_array<EnumName<Api>>({{Api::kChat, "chat"}, {Api::kResponses, "responses"}});
static_assert(CoversEnum(kApiNames));
const char* ApiName(Api a);  // "chat", "responses"
std::optional<Api> ParseApi(std::string_view s);

struct VlmConfig {
  std::string name;  // the key in the configuration file
  Provider provider = Provider::kSynthetic;
  std::string base_url;  // ".../v1", without a trailing slash
  Api api = Api::kChat;
  std::string model;                            // model id or snapshot sent in requests
  std::optional<std::string> reasoning_effort;  // none | minimal | low | medium | high | xhigh
  std::optional<double> temperature;            // sent only where the provider allows it
  std::optional<std::int64_t> max_output_tokens;
  std::string api_key_env;            // environment variable holding the key; "" = none
  double timeout_s = 120.0;           // total time per HTTP attempt, s
  double connect_timeout_s = 10.0;    // connection phase, s
  int max_retries = 2;                // retries after the first attempt (SDK default 2)
  std::string image_detail = "auto";  // auto | low | high
  std::string profile;                // synthetic: profile name (synthetic.h)
  std::string profiles_file;          // synthetic: profile file; "" = the shipped one
  // synthetic: parameters set over the profile's, in order (synthetic.h, SetProfileParameter),
  // from a name "synthetic:PROFILE{name=value,...}" (common/profile_label.h)
  std::vector<std::pair<std::string, double>> profile_overrides;
  std::string source;  // file the configuration came from (for errors)
  // throughput limits shared by every client of this configuration in the process (throttle.h)
  int max_concurrent = 0;     // requests in flight at once; 0 = no limit
  std::optional<double> rpm;  // requests per minute
  std::optional<double> tpm;  // tokens per minute (prompt + completion)

  // Whether the configuration runs a reasoning model (effort set and not "none").
  bool reasoning() const { return reasoning_effort && *reasoning_effort != "none"; }
};

// Loads every configuration in `file`. Throws InputError naming the file, the JSON path, what
// was expected and what was found.
std::map<std::string, VlmConfig> LoadVlmConfigs(const std::filesystem::path& file);

// Resolves a --vlm argument: "synthetic:PROFILE" needs no file (the shipped profiles file,
// configs/synthetic_profiles.json), nor does "oracle" (the perfect model, perfect_model.h: the
// harness's ceiling), nor "pixel" (the pixel agent, pixel_model.h); any other NAME is looked up in
// `config_file`. A synthetic name may set profile parameters,
// "synthetic:o4-mini{fn_logit_base=-1.5}" (a sweep point; the name is kept whole as the
// configuration's name). Throws InputError when the name or file is unknown, listing the names that
// exist, or when a parameter is unknown or out of its range; its message starts with `where` when
// given.
VlmConfig ParseVlmSpec(const std::string& spec, const std::filesystem::path& config_file = {},
                       const std::string& where = {});

}  // namespace replanbench::vlm
