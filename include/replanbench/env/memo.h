// Reuse across episodes: MemoEnvironmentFactory wraps any factory, and where an environment it
// makes offers Memoizable, takes over an execution or a capture that an earlier episode made
// with the same key instead of playing or rendering it again (an ablation plays each trial
// under every configuration from the same start state with the same seeds). The environment
// computes the keys from everything the computation reads, so a result never depends on what
// was reused; an environment without Memoizable is passed through unchanged.
//
// Threads: Memo and the factory's Make are thread-safe (locked); an environment belongs to one
// episode. Errors: none of its own (the inner environment's pass through).
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "replanbench/loop/environment.h"

namespace replanbench::env {

// A bounded map from key to entry: past `max_entries` the oldest entry goes (only the number of
// reuses changes, never a result). Counts what was put (made) and found (reused).
template <typename Entry>
class Memo {
 public:
  explicit Memo(std::size_t max_entries) : max_entries_(max_entries) {}

  std::optional<Entry> Find(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(key);
    if (it == entries_.end()) return std::nullopt;
    ++reused_;
    return it->second;
  }
  void Put(const std::string& key, Entry entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++made_;
    if (!entries_.insert_or_assign(key, std::move(entry)).second) return;
    order_.push_back(key);
    while (order_.size() > max_entries_) {
      entries_.erase(order_.front());
      order_.pop_front();
    }
  }
  loop::ReuseCounts Counts() {
    std::lock_guard<std::mutex> lock(mutex_);
    return {made_, reused_};
  }

 private:
  std::size_t max_entries_;
  std::mutex mutex_;
  std::map<std::string, Entry> entries_;
  std::deque<std::string> order_;
  long made_ = 0, reused_ = 0;
};

// What an environment offers to have its executions and captures taken over. Entries are
// opaque to the memo and immutable once kept.
class Memoizable {
 public:
  struct Entry {
    virtual ~Entry() = default;
  };
  virtual ~Memoizable() = default;

  // The key of everything Execute(request) reads now; nullopt when the state cannot be keyed.
  virtual std::optional<std::string> ExecutionKey(const loop::ExecuteRequest& request) = 0;
  // After a played execution `result`: what it left behind, to be kept (null: not keyable). The
  // environment's state afterwards must be the one TakeExecution of the entry gives.
  virtual std::shared_ptr<const Entry> KeepExecution(const loop::ExecutionResult& result) = 0;
  // Puts the environment where the kept execution left it; returns its result.
  virtual loop::ExecutionResult TakeExecution(const Entry& entry) = 0;

  // Records captured frame `index` (the state now) and returns the key of its picture.
  virtual std::string BeginCapture(int index) = 0;
  // Renders the picture of the frame BeginCapture recorded.
  virtual std::shared_ptr<const Entry> RenderCapture() = 0;
  // Completes the capture with a picture (rendered here or taken over).
  virtual loop::Frame EndCapture(int index, const std::string& label, const Entry& picture) = 0;
};

// The kept executions and captures of one factory.
struct MemoStore {
  // a State is a few kB, a capture about 1 MB (640x360 RGB and its labels): a grid's trial group
  // needs a few dozen; 64 keep 99 % of the paper grid's capture reuses at --jobs 2
  Memo<std::shared_ptr<const Memoizable::Entry>> executions{4096};
  Memo<std::shared_ptr<const Memoizable::Entry>> captures{64};
};

class MemoEnvironmentFactory : public loop::EnvironmentFactory {
 public:
  explicit MemoEnvironmentFactory(std::unique_ptr<loop::EnvironmentFactory> inner);
  std::unique_ptr<loop::Environment> Make(const loop::Scenario& scenario, std::uint64_t seed,
                                          const loop::ImageOptions& images) const override;
  std::string Backend() const override { return inner_->Backend(); }
  loop::InputHashes Inputs() const override { return inner_->Inputs(); }
  std::map<std::string, std::string> Settings() const override { return inner_->Settings(); }
  loop::ReuseCounts ExecutionCounts() const override;
  loop::ReuseCounts CaptureCounts() const override;
  const loop::EnvironmentFactory& inner() const { return *inner_; }

 private:
  std::unique_ptr<loop::EnvironmentFactory> inner_;
  std::shared_ptr<MemoStore> store_;
};

}  // namespace replanbench::env
