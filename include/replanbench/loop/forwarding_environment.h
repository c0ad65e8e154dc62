// An Environment that forwards every call to the one it wraps: the base of decorators (the
// execution/capture memo, the video replay's recorder), which override what they change.
// Not synchronised (as the wrapped environment); no errors of its own.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "replanbench/loop/environment.h"

namespace replanbench::loop {

class ForwardingEnvironment : public Environment {
 public:
  explicit ForwardingEnvironment(std::unique_ptr<Environment> inner) : inner_(std::move(inner)) {}

  ExecutionResult Execute(const ExecuteRequest& request) override {
    return inner_->Execute(request);
  }
  Frame Capture(int index, const std::string& label) override {
    return inner_->Capture(index, label);
  }
  const std::vector<Candidate>& Candidates() const override { return inner_->Candidates(); }
  Funnel CandidateFunnel() const override { return inner_->CandidateFunnel(); }
  void BeginStep(int step, const ScenarioStep& expectation) override {
    inner_->BeginStep(step, expectation);
  }
  JudgeResult JudgeSelection(const Selection& selection) const override {
    return inner_->JudgeSelection(selection);
  }
  TransitionJudgement JudgeTransition(int from, int to) const override {
    return inner_->JudgeTransition(from, to);
  }
  int StepStartFrame() const override { return inner_->StepStartFrame(); }
  int LastFrame() const override { return inner_->LastFrame(); }
  const PromptFacts* prompt_facts() const override { return inner_->prompt_facts(); }
  const OracleFacts* oracle_facts() const override { return inner_->oracle_facts(); }
  Forger* forger() override { return inner_->forger(); }

 protected:
  Environment& inner() { return *inner_; }

 private:
  std::unique_ptr<Environment> inner_;
};

}  // namespace replanbench::loop
