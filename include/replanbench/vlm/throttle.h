// Concurrency and rate limits for latency-bound models: a Client decorator that every live
// (HTTP) client made by MakeClient wears: a process-wide limit on requests in flight
// (SetMaxInFlight, --max-in-flight; 0 = no limit) and, per configuration name, max_concurrent,
// rpm and tpm (token buckets of one minute; a request reserves EstimatePromptTokens and is
// settled with the reported usage). Rate waits come before a slot is taken; a 429 past the
// retries is an http_error outcome (docs/ARCHITECTURE.md, vlm).
//
// Threads: the limits are process-wide and thread-safe (locked); the decorated Client itself
// stays one per thread. Units: requests, tokens, seconds. Errors: none of its own.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "replanbench/vlm/client.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// The process-wide limit on concurrent model requests; 0 = none. Takes effect for the next
// request of every client.
void SetMaxInFlight(int n);
int MaxInFlight();

// Counters of the throttle, process-wide, for tests and benchmarks.
struct ThrottleStats {
  std::int64_t calls = 0;  // requests that passed through a throttled client
  int peak_in_flight = 0;  // most requests in flight at once
  double rate_wait_s = 0;  // total time spent waiting for rpm / tpm
};
ThrottleStats GetThrottleStats();
void ResetThrottleStats();

// Prompt tokens of a request, estimated: text characters / 4 plus, per image, OpenAI's tile
// rule (85 + 170 per 512-px tile after fitting into 2048 and scaling the short side to 768,
// so 765 for 640x480 as in the synthetic profiles; 85 for detail "low").
std::int64_t EstimateImageTokens(int width, int height, const std::string& detail);
std::int64_t EstimatePromptTokens(const Request& request, const std::string& detail);

// A token bucket of `per_minute` units per minute holding at most one minute's worth (starts
// full). Reserve() takes `n` units at time `now_s` (seconds on any monotonic clock) and returns
// how long to wait before using them (the level may go negative: later reservations queue
// behind). Settle() adds (negative) or takes back units after the fact. Thread-safe.
class TokenBucket {
 public:
  explicit TokenBucket(double per_minute);
  double Reserve(double n, double now_s);
  void Settle(double n);
  double level() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

// Wraps `inner` in the throttle for `config` (its max_concurrent, rpm and tpm, and the global
// limit). Used by MakeClient for clients that reach a server; tests may wrap any client.
std::unique_ptr<Client> WithThrottle(std::unique_ptr<Client> inner);

}  // namespace replanbench::vlm
