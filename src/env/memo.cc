#include "replanbench/env/memo.h"

#include "replanbench/loop/forwarding_environment.h"

namespace replanbench::env {
namespace {

// forwards everything to the inner environment, taking over executions and captures
class MemoEnvironment : public loop::ForwardingEnvironment {
 public:
  MemoEnvironment(std::unique_ptr<loop::Environment> inner, Memoizable* memoizable,
                  MemoStore* store)
      : ForwardingEnvironment(std::move(inner)), memoizable_(memoizable), store_(store) {}

  loop::ExecutionResult Execute(const loop::ExecuteRequest& request) override {
    const std::optional<std::string> key = memoizable_->ExecutionKey(request);
    if (!key) return inner().Execute(request);
    if (auto kept = store_->executions.Find(*key)) return memoizable_->TakeExecution(**kept);
    loop::ExecutionResult r = inner().Execute(request);
    if (std::shared_ptr<const Memoizable::Entry> e = memoizable_->KeepExecution(r)) {
      store_->executions.Put(*key, std::move(e));
    }
    return r;
  }

  loop::Frame Capture(int index, const std::string& label) override {
    const std::string key = memoizable_->BeginCapture(index);
    std::optional<std::shared_ptr<const Memoizable::Entry>> picture = store_->captures.Find(key);
    if (!picture) {
      picture = memoizable_->RenderCapture();
      store_->captures.Put(key, *picture);
    }
    return memoizable_->EndCapture(index, label, **picture);
  }

 private:
  Memoizable* memoizable_;
  MemoStore* store_;
};

}  // namespace

MemoEnvironmentFactory::MemoEnvironmentFactory(std::unique_ptr<loop::EnvironmentFactory> inner)
    : inner_(std::move(inner)), store_(std::make_shared<MemoStore>()) {}

std::unique_ptr<loop::Environment> MemoEnvironmentFactory::Make(
    const loop::Scenario& scenario, std::uint64_t seed, const loop::ImageOptions& images) const {
  std::unique_ptr<loop::Environment> e = inner_->Make(scenario, seed, images);
  auto* memoizable = dynamic_cast<Memoizable*>(e.get());
  if (!memoizable) return e;
  return std::make_unique<MemoEnvironment>(std::move(e), memoizable, store_.get());
}

loop::ReuseCounts MemoEnvironmentFactory::ExecutionCounts() const {
  return store_->executions.Counts();
}

loop::ReuseCounts MemoEnvironmentFactory::CaptureCounts() const {
  return store_->captures.Counts();
}

}  // namespace replanbench::env
