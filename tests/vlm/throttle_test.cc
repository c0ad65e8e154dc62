// The throughput decorator: the process-wide in-flight limit, per-configuration concurrency,
// token buckets and the prompt-token estimate. No wall-clock assertions: counts only.
#include "replanbench/vlm/throttle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

#include "test_util.h"

namespace replanbench::vlm {
namespace {

// A client that holds each call for a few milliseconds and counts how many overlap.
class SlowClient : public Client {
 public:
  SlowClient(VlmConfig config, std::atomic<int>* now, std::atomic<int>* peak)
      : config_(std::move(config)), now_(now), peak_(peak) {}
  Response Call(const Request&) override {
    const int n = ++*now_;
    int p = peak_->load();
    while (n > p && !peak_->compare_exchange_weak(p, n)) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(15));
    --*now_;
    Response r;
    r.usage.total_tokens = 10;
    return r;
  }
  const VlmConfig& config() const override { return config_; }

 private:
  VlmConfig config_;
  std::atomic<int>* now_;
  std::atomic<int>* peak_;
};

int PeakWith(const VlmConfig& config, int threads, int calls_each) {
  std::atomic<int> now{0}, peak{0};
  std::vector<std::thread> ts;
  for (int t = 0; t < threads; ++t) {
    ts.emplace_back([&] {
      auto c = WithThrottle(std::make_unique<SlowClient>(config, &now, &peak));
      for (int i = 0; i < calls_each; ++i) c->Call(Request{});
    });
  }
  for (auto& t : ts) t.join();
  return peak.load();
}

TEST(ThrottleTest, GlobalLimitBoundsRequestsInFlightAcrossClients) {
  VlmConfig config;
  config.name = "global-limit";
  SetMaxInFlight(2);
  ResetThrottleStats();
  EXPECT_LE(PeakWith(config, 6, 4), 2);
  EXPECT_EQ(GetThrottleStats().calls, 24);
  EXPECT_LE(GetThrottleStats().peak_in_flight, 2);
  SetMaxInFlight(0);
}

TEST(ThrottleTest, PerConfigurationConcurrencyIsSharedByItsClients) {
  VlmConfig config;
  config.name = "one-at-a-time";
  config.max_concurrent = 1;
  EXPECT_EQ(PeakWith(config, 4, 3), 1);
}

// A client whose calls wait inside until `target` calls are in flight at once: a throttle that
// lets them all through returns; one that serialises them would hold the rest back (the wait
// gives up after a deadlock guard of 60 s and the call reports how many it saw).
class RendezvousClient : public Client {
 public:
  struct Shared {
    std::mutex mutex;
    std::condition_variable cv;
    int inside = 0;
    int peak = 0;
  };
  RendezvousClient(VlmConfig config, Shared* shared, int target)
      : config_(std::move(config)), shared_(shared), target_(target) {}
  Response Call(const Request&) override {
    std::unique_lock<std::mutex> lock(shared_->mutex);
    shared_->peak = std::max(shared_->peak, ++shared_->inside);
    shared_->cv.notify_all();
    shared_->cv.wait_for(lock, std::chrono::seconds(60), [&] { return shared_->peak >= target_; });
    --shared_->inside;
    Response r;
    r.usage.total_tokens = 10;
    return r;
  }
  const VlmConfig& config() const override { return config_; }

 private:
  VlmConfig config_;
  Shared* shared_;
  int target_;
};

TEST(ThrottleTest, WithoutLimitsEveryCallIsInFlightAtOnce) {
  VlmConfig config;
  config.name = "unlimited";
  SetMaxInFlight(0);
  RendezvousClient::Shared shared;
  std::vector<std::thread> ts;
  for (int t = 0; t < 4; ++t) {
    ts.emplace_back([&] {
      auto c = WithThrottle(std::make_unique<RendezvousClient>(config, &shared, 4));
      c->Call(Request{});
    });
  }
  for (auto& t : ts) t.join();
  // all four calls were inside the client together: nothing held them back
  EXPECT_EQ(shared.peak, 4);
}

TEST(ThrottleTest, TokenBucketQueuesReservationsBeyondTheMinute) {
  TokenBucket b(60);  // one per second, holds 60
  EXPECT_DOUBLE_EQ(b.Reserve(60, 100.0), 0.0);
  EXPECT_DOUBLE_EQ(b.Reserve(1, 100.0), 1.0);  // empty: wait a second
  EXPECT_DOUBLE_EQ(b.Reserve(1, 100.0), 2.0);  // queued behind the first
  EXPECT_DOUBLE_EQ(b.Reserve(1, 110.0), 0.0);  // ten seconds refilled ten
  b.Settle(20);                                // the server reported 20 more than reserved
  EXPECT_DOUBLE_EQ(b.level(), 7.0 - 20.0);
  EXPECT_DOUBLE_EQ(b.Reserve(0, 110.0), 13.0);
  TokenBucket full(600);
  EXPECT_DOUBLE_EQ(full.Reserve(600, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(full.Reserve(600, 1000.0), 0.0);  // refills to capacity, not beyond
  EXPECT_DOUBLE_EQ(full.Reserve(1, 1000.0), 0.1);
}

TEST(ThrottleTest, PromptTokenEstimate) {
  EXPECT_EQ(EstimateImageTokens(640, 480, "auto"), 765);
  EXPECT_EQ(EstimateImageTokens(1024, 1024, "high"), 765);
  EXPECT_EQ(EstimateImageTokens(4096, 2048, "auto"), 85 + 170 * 6);
  EXPECT_EQ(EstimateImageTokens(640, 480, "low"), 85);
  Request r;
  r.system_prompt = std::string(400, 'a');
  r.user_content.push_back(ContentPart::Text(std::string(400, 'b')));
  r.user_content.push_back(ContentPart::Picture(testing::TestImage(0, 640, 480)));
  EXPECT_EQ(EstimatePromptTokens(r, "auto"), 200 + 765);
}

TEST(ThrottleTest, ConfigKeysAreLoadedAndChecked) {
  // the strict loader knows max_concurrent, rpm and tpm
  const auto dir = std::filesystem::temp_directory_path() / "rb_throttle_cfg";
  std::filesystem::create_directories(dir);
  const auto file = dir / "vlm.json";
  {
    std::ofstream f(file);
    f << R"({"local": {"provider": "vllm", "base_url": "http://127.0.0.1:1/v1", "model": "m",
              "max_concurrent": 4, "rpm": 500, "tpm": 200000}})";
  }
  const VlmConfig c = ParseVlmSpec("local", file);
  EXPECT_EQ(c.max_concurrent, 4);
  EXPECT_EQ(c.rpm.value_or(0), 500);
  EXPECT_EQ(c.tpm.value_or(0), 200000);
  {
    std::ofstream f(file);
    f << R"({"local": {"provider": "vllm", "base_url": "http://127.0.0.1:1/v1", "model": "m",
              "rpm": 0}})";
  }
  try {
    ParseVlmSpec("local", file);
    ADD_FAILURE() << "rpm 0 was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("rpm"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace replanbench::vlm
