#include "replanbench/loop/adversarial.h"

#include "replanbench/common/check.h"

namespace replanbench::loop {

StepRecord RunAdversarialCheck(const Scenario& scenario, const std::vector<Candidate>& candidates,
                               const AdversarialDeps& deps) {
  RB_CHECK(scenario.adversarial.has_value());
  const Adversarial& adv = *scenario.adversarial;
  Forger& forger = *deps.forger;
  ImageSource& images = *deps.images;
  GroundTruth& truth = *deps.truth;

  // one isolated check on a forged input: the checker should answer NO
  ReasoningContext context;
  context.AddInstruction(scenario.steps[0].instruction);
  AttemptRecord a;
  a.step = 0;
  a.attempt = 0;
  a.before = images.Capture(0, "initial");
  truth.BeginStep(0, scenario.steps[0]);
  const std::string& l = scenario.steps[0].instruction;
  const int size = scenario.task == TaskKind::kFixation ? 3 : 1;
  StepRecord step;
  step.step = 0;
  step.instruction = l;
  step.outcome = StepOutcome::kSuccess;
  bool detected = false;
  if (adv.check == Adversarial::Check::kInternal) {
    a.selection = forger.ForgeSelection(adv.inject);
    a.format = ValidateFormat(*a.selection, candidates, size);
    a.selection_judge = truth.JudgeSelection(*a.selection);
    InternalRequest request{scenario.task, 0, 0, &l, &*a.selection, &candidates, &a.before};
    Result<Verdict> v = deps.internal->Check(request);
    if (v) {
      a.internal = *v;
      detected = !v->yes;
      a.end = detected ? AttemptEnd::kInternalRejected : AttemptEnd::kAccepted;
      if (detected) context.AddLogicFeedback(v->reason);
    } else {
      a.error = v.error().ToString();
      a.end = AttemptEnd::kModelError;
      step.outcome = StepOutcome::kInfraError;
    }
  } else {
    a.execution = forger.ForgeExecution(adv.inject);
    a.after = images.Capture(1, "forged.after");
    const TransitionJudgement t = truth.JudgeTransition(0, 1);
    a.state_judge = JudgeResult{t.ok, t.measure, t.detail_json};
    a.external_before = {a.before};
    ExternalRequest request;
    request.task = scenario.task;
    request.instruction = &l;
    request.before = {&a.external_before[0]};
    request.after = &*a.after;
    Result<Verdict> v = deps.external->Check(request);
    if (v) {
      a.external = *v;
      detected = !v->yes;
      a.end = detected ? AttemptEnd::kExternalRejected : AttemptEnd::kAccepted;
      if (detected) context.AddPhysicalFeedback(v->reason);
    } else {
      a.error = v.error().ToString();
      a.end = AttemptEnd::kModelError;
      step.outcome = StepOutcome::kInfraError;
    }
  }
  a.n_int = a.end == AttemptEnd::kInternalRejected ? 1 : 0;
  a.n_ext = a.end == AttemptEnd::kExternalRejected ? 1 : 0;
  // the step's judge: did the checker detect the forged input?
  step.final_judge = JudgeResult{detected, detected ? 1.0 : 0.0, detected ? "detected" : "missed"};
  step.context_begin = 0;
  step.context_end = context.entries().size();
  step.attempts.push_back(a);
  if (deps.listener) {
    deps.listener->OnAttempt(a);
    deps.listener->OnStep(step, context);
  }
  return step;
}

LoopOptions AdversarialRecordOptions(const LoopOptions& options, const Adversarial& adversarial) {
  LoopOptions recorded = options;
  recorded.corrections = adversarial.check == Adversarial::Check::kInternal
                             ? Corrections::kInternal
                             : Corrections::kExternal;
  return recorded;
}

}  // namespace replanbench::loop
