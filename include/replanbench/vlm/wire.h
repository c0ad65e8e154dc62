// The wire layer: request bodies per provider and API, response decoding, canonical cassette
// keys. Public so that tests, dumps and the spec validator see exactly what is sent.
//
// Pure functions: thread-safe. Errors: BuildWireRequest throws InputError for settings the
// provider cannot take; DecodeWireResponse never throws (failures are outcomes).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "replanbench/vlm/config.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// Per-provider rules (vlm-api.md section 4).
struct ProviderProfile {
  std::string token_cap_field;         // "max_completion_tokens" (openai) or "max_tokens"
  bool temperature_always = false;     // local servers: always send temperature (default 0)
  bool system_role_developer = false;  // openai reasoning models: "developer" role
  bool supports_responses = false;
  std::string reasoning_field;  // "reasoning", "reasoning_content" or ""
};
const ProviderProfile& ProfileOf(Provider p);

// A request as it goes over the wire: the path below base_url and the JSON body.
struct WireRequest {
  std::string path;  // "/chat/completions" or "/responses"
  nlohmann::json body;
};

// Builds the body for `config` (provider profile, api, settings merged with request overrides).
// Throws InputError for settings the provider cannot take (an effort value it lacks).
WireRequest BuildWireRequest(const VlmConfig& config, const Request& request);

// A response as it came over the wire.
struct WireResponse {
  int status = 0;  // HTTP status; 0 = no response (transport)
  std::string body;
  std::map<std::string, std::string> headers;  // lower-case names
  double duration_s = 0.0;
  int attempts = 0;
  std::string transport_error;  // curl's message when status == 0
};

// Decodes a wire response (chat or responses) into a Response and parses the answer with
// ParseAnswer. Error bodies of every provider shape are read leniently.
Response DecodeWireResponse(Api api, const WireResponse& wire, const Request& request);

// The canonical form of a wire request for cassette keys: {"path", "body"} with every image data
// URL replaced by {"pixel_hash": PixelHash(decoded image)}. Independent of base_url and secrets.
nlohmann::json CanonicalRequest(const WireRequest& wire);
// SHA-256 of CanonicalRequest(wire).dump().
std::string CassetteKey(const WireRequest& wire);

// The same canonical form and key computed from the request directly, without encoding or
// decoding PNGs: CanonicalRequestFor(c, r) == CanonicalRequest(BuildWireRequest(c, r)).
nlohmann::json CanonicalRequestFor(const VlmConfig& config, const Request& request);
std::string RequestKey(const VlmConfig& config, const Request& request);

// "data:image/png;base64,..." for an image.
std::string PngDataUrl(const Image& image);

}  // namespace replanbench::vlm
