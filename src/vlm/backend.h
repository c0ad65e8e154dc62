// Internal: backends produce a wire response for a wire request; client.cc composes them with
// cassettes and dumps.
#pragma once

#include <memory>

#include "replanbench/vlm/client.h"
#include "replanbench/vlm/wire.h"

namespace replanbench::vlm::internal {

class Backend {
 public:
  virtual ~Backend() = default;
  virtual WireResponse Send(const Request& request, const WireRequest& wire) = 0;
  // True when latency is modelled (synthetic), false when measured.
  virtual bool modelled() const { return false; }
};

// libcurl, chat or responses; the API key is read from config.api_key_env at the first Send.
std::unique_ptr<Backend> MakeHttpBackend(const VlmConfig& config, const ClientOptions& options);
// synthetic profile from config.profile / config.profiles_file.
std::unique_ptr<Backend> MakeSyntheticBackend(const VlmConfig& config,
                                              const ClientOptions& options);

// The SDK's retry delay for attempt `retries_done` (0-based) given the response headers:
// retry-after-ms, then retry-after (seconds or HTTP date), when in (0, 60] s; else
// min(0.5 * 2^n, 8) s less up to 25 % jitter (`jitter_u` in [0, 1)).
double RetryDelay(int retries_done, const std::map<std::string, std::string>& headers,
                  double jitter_u);
// Whether a status or transport failure is retried (408, 409, 429, 5xx, transport), with the
// x-should-retry header taking precedence.
bool ShouldRetry(const WireResponse& r);

}  // namespace replanbench::vlm::internal
