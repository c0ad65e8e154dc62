#include "replanbench/vlm/throttle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

namespace replanbench::vlm {
namespace {

using Clock = std::chrono::steady_clock;

double NowS() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

void SleepS(double s) {
  if (s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

// a counting semaphore whose limit may change (0 = unlimited)
class Slots {
 public:
  void Acquire(int limit) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return limit <= 0 || in_flight_ < limit; });
    ++in_flight_;
  }
  void Release() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      --in_flight_;
    }
    cv_.notify_all();
  }
  int in_flight() const {
    std::lock_guard<std::mutex> lock(mu_);
    return in_flight_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int in_flight_ = 0;
};

// a slot acquired before construction, released at destruction
class SlotHeld {
 public:
  explicit SlotHeld(Slots* slots) : slots_(slots) {}
  SlotHeld(const SlotHeld&) = delete;
  SlotHeld& operator=(const SlotHeld&) = delete;
  ~SlotHeld() { slots_->Release(); }

 private:
  Slots* slots_;
};

struct Global {
  std::mutex mu;
  int max_in_flight = 0;
  Slots slots;
  ThrottleStats stats;
  // per configuration name: slots and buckets shared by every client of that configuration
  struct PerConfig {
    Slots slots;
    std::unique_ptr<TokenBucket> rpm, tpm;
  };
  std::map<std::string, std::shared_ptr<PerConfig>> configs;
};

Global& G() {
  static Global g;
  return g;
}

std::shared_ptr<Global::PerConfig> ConfigLimits(const VlmConfig& c) {
  Global& g = G();
  std::lock_guard<std::mutex> lock(g.mu);
  auto& p = g.configs[c.source + "#" + c.name];
  if (!p) {
    p = std::make_shared<Global::PerConfig>();
    if (c.rpm) p->rpm = std::make_unique<TokenBucket>(*c.rpm);
    if (c.tpm) p->tpm = std::make_unique<TokenBucket>(*c.tpm);
  }
  return p;
}

class ThrottledClient : public Client {
 public:
  explicit ThrottledClient(std::unique_ptr<Client> inner)
      : inner_(std::move(inner)), limits_(ConfigLimits(inner_->config())) {}

  Response Call(const Request& request) override {
    const VlmConfig& c = inner_->config();
    Global& g = G();
    // rate limits first (no slot held while waiting)
    const double tokens = static_cast<double>(EstimatePromptTokens(request, c.image_detail));
    double wait = 0;
    const double now = NowS();
    if (limits_->rpm) wait = std::max(wait, limits_->rpm->Reserve(1, now));
    if (limits_->tpm) wait = std::max(wait, limits_->tpm->Reserve(tokens, now));
    SleepS(wait);
    // then concurrency: the configuration's, then the process's
    limits_->slots.Acquire(c.max_concurrent);
    int global_limit;
    {
      std::lock_guard<std::mutex> lock(g.mu);
      global_limit = g.max_in_flight;
    }
    g.slots.Acquire(global_limit);
    {
      std::lock_guard<std::mutex> lock(g.mu);
      ++g.stats.calls;
      g.stats.rate_wait_s += wait;
      g.stats.peak_in_flight = std::max(g.stats.peak_in_flight, g.slots.in_flight());
    }
    Response r;
    {
      // both slots are given back however the call ends
      const SlotHeld global(&g.slots), own(&limits_->slots);
      r = inner_->Call(request);
    }
    // settle the token bucket with what the server reported
    if (limits_->tpm && r.usage.total_tokens > 0) {
      limits_->tpm->Settle(static_cast<double>(r.usage.total_tokens) - tokens);
    }
    return r;
  }
  const VlmConfig& config() const override { return inner_->config(); }

 private:
  std::unique_ptr<Client> inner_;
  std::shared_ptr<Global::PerConfig> limits_;
};

}  // namespace

void SetMaxInFlight(int n) {
  std::lock_guard<std::mutex> lock(G().mu);
  G().max_in_flight = std::max(0, n);
}

int MaxInFlight() {
  std::lock_guard<std::mutex> lock(G().mu);
  return G().max_in_flight;
}

ThrottleStats GetThrottleStats() {
  std::lock_guard<std::mutex> lock(G().mu);
  return G().stats;
}

void ResetThrottleStats() {
  std::lock_guard<std::mutex> lock(G().mu);
  G().stats = ThrottleStats{};
}

std::int64_t EstimateImageTokens(int width, int height, const std::string& detail) {
  if (detail == "low") return 85;
  double w = width, h = height;
  if (w <= 0 || h <= 0) return 85;
  const double fit = std::min(1.0, 2048.0 / std::max(w, h));
  w *= fit;
  h *= fit;
  const double shrink = 768.0 / std::min(w, h);  // the short side becomes 768 px
  w *= shrink;
  h *= shrink;
  const auto tiles = static_cast<std::int64_t>(std::ceil(w / 512.0) * std::ceil(h / 512.0));
  return 85 + 170 * tiles;
}

std::int64_t EstimatePromptTokens(const Request& request, const std::string& detail) {
  std::size_t chars = request.system_prompt.size() + request.response_schema.size();
  std::int64_t images = 0;
  for (const ContentPart& p : request.user_content) {
    if (p.is_image()) {
      images += EstimateImageTokens(p.image->width, p.image->height, detail);
    } else {
      chars += p.text.size();
    }
  }
  return static_cast<std::int64_t>((chars + 3) / 4) + images;
}

struct TokenBucket::State {
  std::mutex mu;
  double per_s = 0, capacity = 0, level = 0, last = -1;
};

TokenBucket::TokenBucket(double per_minute) : state_(std::make_shared<State>()) {
  state_->per_s = per_minute / 60.0;
  state_->capacity = per_minute;
  state_->level = per_minute;
}

double TokenBucket::Reserve(double n, double now_s) {
  State& s = *state_;
  std::lock_guard<std::mutex> lock(s.mu);
  if (s.last >= 0 && now_s > s.last) {
    s.level = std::min(s.capacity, s.level + (now_s - s.last) * s.per_s);
  }
  if (s.last < 0 || now_s > s.last) s.last = now_s;
  s.level -= n;
  return s.level >= 0 || s.per_s <= 0 ? 0.0 : -s.level / s.per_s;
}

void TokenBucket::Settle(double n) {
  std::lock_guard<std::mutex> lock(state_->mu);
  state_->level -= n;
}

double TokenBucket::level() const {
  std::lock_guard<std::mutex> lock(state_->mu);
  return state_->level;
}

std::unique_ptr<Client> WithThrottle(std::unique_ptr<Client> inner) {
  return std::make_unique<ThrottledClient>(std::move(inner));
}

}  // namespace replanbench::vlm
