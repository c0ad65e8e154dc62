// The memo decorator over a fake environment: an execution or a capture with a key seen before
// is taken over (state and result as if played), an unkeyable one is played, an environment
// without Memoizable passes through, and the memo is bounded.
#include "replanbench/env/memo.h"

#include <gtest/gtest.h>

namespace replanbench::env {
namespace {

struct Counters {
  int plays = 0;
  int renders = 0;
};

// the state is one integer; executing id N adds N; "0" cannot be keyed
class Fake : public loop::Environment {
 public:
  explicit Fake(Counters* counters) : counters_(counters) {}
  loop::ExecutionResult Execute(const loop::ExecuteRequest& request) override {
    ++counters_->plays;
    state_ += std::stoi(request.selection->ids.front());
    return {true, request.selection->ids.front(), "played to " + std::to_string(state_)};
  }
  loop::Frame Capture(int index, const std::string& label) override {
    ++counters_->renders;
    return {index, label, std::make_shared<Image>(2, 2, 3)};
  }
  const std::vector<loop::Candidate>& Candidates() const override { return candidates_; }
  void BeginStep(int, const loop::ScenarioStep&) override {}
  loop::JudgeResult JudgeSelection(const loop::Selection&) const override { return {}; }
  loop::TransitionJudgement JudgeTransition(int, int) const override { return {}; }
  int StepStartFrame() const override { return 0; }
  int LastFrame() const override { return 0; }
  int state() const { return state_; }

 protected:
  Counters* counters_;
  int state_ = 0;
  std::vector<loop::Candidate> candidates_;
};

class MemoizableFake : public Fake, public Memoizable {
 public:
  using Fake::Fake;
  struct Kept : Entry {
    int state = 0;
    loop::ExecutionResult result;
    std::shared_ptr<const Image> image;
  };
  std::optional<std::string> ExecutionKey(const loop::ExecuteRequest& request) override {
    if (request.selection->ids.front() == "0") return std::nullopt;
    return std::to_string(state_) + "+" + request.selection->ids.front();
  }
  std::shared_ptr<const Entry> KeepExecution(const loop::ExecutionResult& r) override {
    auto e = std::make_shared<Kept>();
    e->state = state_;
    e->result = r;
    return e;
  }
  loop::ExecutionResult TakeExecution(const Entry& entry) override {
    const auto& e = static_cast<const Kept&>(entry);
    state_ = e.state;
    return e.result;
  }
  std::string BeginCapture(int) override { return "picture of " + std::to_string(state_); }
  std::shared_ptr<const Entry> RenderCapture() override {
    ++counters_->renders;
    auto e = std::make_shared<Kept>();
    e->image = std::make_shared<Image>(2, 2, 3);
    return e;
  }
  loop::Frame EndCapture(int index, const std::string& label, const Entry& picture) override {
    return {index, label, static_cast<const Kept&>(picture).image};
  }
};

template <class E>
class FakeFactory : public loop::EnvironmentFactory {
 public:
  explicit FakeFactory(Counters* counters) : counters_(counters) {}
  std::unique_ptr<loop::Environment> Make(const loop::Scenario&, std::uint64_t,
                                          const loop::ImageOptions&) const override {
    return std::make_unique<E>(counters_);
  }
  std::string Backend() const override { return "fake"; }
  loop::InputHashes Inputs() const override { return {{"model:fake", "1"}}; }

 private:
  Counters* counters_;
};

loop::ExecutionResult Play(loop::Environment& env, const std::string& id) {
  loop::Selection s;
  s.ids = {id};
  const loop::ExecuteRequest request{loop::TaskKind::kFixation, 0, 0, &s, &env.Candidates()};
  return env.Execute(request);
}

TEST(MemoTest, ExecutionsAndCapturesWithAKnownKeyAreTakenOver) {
  Counters n;
  const MemoEnvironmentFactory factory(std::make_unique<FakeFactory<MemoizableFake>>(&n));
  EXPECT_EQ(factory.Backend(), "fake");
  EXPECT_EQ(factory.Inputs().at("model:fake"), "1");
  const loop::Scenario scenario;
  auto first = factory.Make(scenario, 0, {});
  auto second = factory.Make(scenario, 0, {});
  const loop::Frame a = first->Capture(0, "initial");
  EXPECT_EQ(Play(*first, "2").detail, "played to 2");
  EXPECT_EQ(Play(*first, "3").detail, "played to 5");
  const loop::Frame b = second->Capture(0, "initial");
  EXPECT_EQ(a.image, b.image);  // the same picture, not rendered again
  EXPECT_EQ(Play(*second, "2").detail, "played to 2");
  EXPECT_EQ(Play(*second, "4").detail, "played to 6");  // a new key: played
  EXPECT_EQ(n.plays, 3);
  EXPECT_EQ(n.renders, 1);
  EXPECT_EQ(factory.ExecutionCounts().made, 3);
  EXPECT_EQ(factory.ExecutionCounts().reused, 1);
  EXPECT_EQ(factory.CaptureCounts().made, 1);
  EXPECT_EQ(factory.CaptureCounts().reused, 1);
}

TEST(MemoTest, AnUnkeyableExecutionIsPlayed) {
  Counters n;
  const MemoEnvironmentFactory factory(std::make_unique<FakeFactory<MemoizableFake>>(&n));
  auto env = factory.Make(loop::Scenario{}, 0, {});
  Play(*env, "0");
  Play(*env, "0");
  EXPECT_EQ(n.plays, 2);
  EXPECT_EQ(factory.ExecutionCounts().made, 0);
}

TEST(MemoTest, AnEnvironmentWithoutMemoizablePassesThrough) {
  Counters n;
  const MemoEnvironmentFactory factory(std::make_unique<FakeFactory<Fake>>(&n));
  auto env = factory.Make(loop::Scenario{}, 0, {});
  EXPECT_NE(dynamic_cast<Fake*>(env.get()), nullptr);
  Play(*env, "2");
  auto again = factory.Make(loop::Scenario{}, 0, {});
  Play(*again, "2");
  EXPECT_EQ(n.plays, 2);
  EXPECT_EQ(factory.ExecutionCounts().reused, 0);
}

TEST(MemoTest, TheOldestEntryGoesPastTheBound) {
  Memo<int> memo(2);
  memo.Put("a", 1);
  memo.Put("b", 2);
  memo.Put("a", 3);  // replaced, not added
  EXPECT_EQ(memo.Find("a"), 3);
  memo.Put("c", 4);
  EXPECT_FALSE(memo.Find("a").has_value());
  EXPECT_EQ(memo.Find("b"), 2);
  EXPECT_EQ(memo.Find("c"), 4);
  EXPECT_EQ(memo.Counts().made, 4);
  EXPECT_EQ(memo.Counts().reused, 3);
}

}  // namespace
}  // namespace replanbench::env
