#include "recorder.h"

#include <nlohmann/json.hpp>

#include "replanbench/loop/environment.h"
#include "replanbench/loop/failure.h"

namespace replanbench::loop {
namespace {

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string Category(const Scenario& s, int step) {
  if (s.adversarial) {
    return s.adversarial->check == Adversarial::Check::kInternal ? "adversarial_internal"
                                                                 : "adversarial_external";
  }
  if (s.task == TaskKind::kFixation) return "position_adjustment";
  if (s.task == TaskKind::kGrip) return "grip_adjustment";
  return step == 0 ? "initial_selection" : "corrective_selection";
}

nlohmann::json ExpectationJson(const ScenarioStep& step) {
  nlohmann::json j = nlohmann::json::object();
  if (step.displacement) {
    j["axis"] = std::string(1, static_cast<char>('x' + step.displacement->axis));
    j["sign"] = step.displacement->sign;
    j["min_fraction"] = step.displacement->min_fraction;
  }
  if (step.tool) {
    if (!step.tool->tool.empty()) j["tool"] = step.tool->tool;
    if (step.tool->relation) j["relation"] = ToolRelationName(*step.tool->relation);
  }
  if (step.grip) {
    const GripRequirement& r = step.grip->requirement;
    nlohmann::json q = {{"kind", GripRequirementKindName(r.kind)}, {"duration_s", r.duration_s}};
    if (r.kind == GripRequirement::Kind::kFirm) {
      q["max_slip_mm"] = r.max_slip_mm;
      q["push_n"] = r.push_n;
      q["twist_nm"] = r.twist_nm;
    } else {
      q["force_cap_n"] = r.force_cap_n;
      q["slide_force_n"] = r.slide_force_n;
    }
    j["grip"] = {{"width", GripDirectionName(step.grip->width)},
                 {"force", GripDirectionName(step.grip->force)},
                 {"size", GripSizeName(step.grip->size)},
                 {"requirement", q}};
  }
  return j;
}

std::string ContextJson(const ReasoningContext& c, std::size_t begin, std::size_t end) {
  nlohmann::json j = nlohmann::json::array();
  for (std::size_t i = begin; i < end && i < c.entries().size(); ++i) {
    j.push_back({{"kind", EntryKindName(c.entries()[i].kind)}, {"text", c.entries()[i].text}});
  }
  return j.dump();
}

store::FunnelCounts Counts(const Funnel& f) {
  return store::FunnelCounts{f.sampled, f.collision_free, f.reachable, f.plannable};
}

}  // namespace

store::Outcome EpisodeOutcome(const std::vector<store::Outcome>& steps) {
  for (store::Outcome o : steps) {
    if (o != store::Outcome::kSuccess && o != store::Outcome::kNotReached) return o;
  }
  return store::Outcome::kSuccess;
}

Recorder::Recorder(const Scenario& scenario, const LoopOptions& options,
                   const Environment* environment, CallLog& calls, store::Store* store,
                   std::string episode_key, const std::function<void(const AttemptLine&)>& printer,
                   EpisodeResult* result, const std::vector<store::StepRecord>* recorded)
    : scenario_(scenario),
      options_(options),
      env_(environment),
      calls_(calls),
      store_(store),
      episode_key_(std::move(episode_key)),
      printer_(printer),
      result_(result),
      recorded_(recorded),
      mark_utc_(store::NowUtcIso()),
      mark_(Clock::now()) {}

void Recorder::OnAttempt(const AttemptRecord& a) {
  const bool replayed = Replayed(a.step);
  store::AttemptRecord r;
  r.attempt_index = a.attempt + 1;
  const bool internal_on = InternalOn(options_.corrections);
  const bool external_on = ExternalOn(options_.corrections);
  if (a.selection) {
    r.selection = a.selection->ids;
    r.selection_reason = a.selection->reason;
  }
  r.format_valid = a.format && a.format->ok;
  if (!internal_on || !a.selection) {
    r.internal_verdict = store::InternalVerdict::kNotRun;
  } else if (!r.format_valid) {
    r.internal_verdict = store::InternalVerdict::kRejectFormat;
    r.internal_reason = a.format->reason;
  } else if (a.internal) {
    r.internal_verdict = a.internal->yes ? store::InternalVerdict::kAccept
                                         : store::InternalVerdict::kRejectConsistency;
    if (!a.internal->yes) r.internal_reason = a.internal->reason;
  } else if (a.end == AttemptEnd::kModelError) {
    r.internal_verdict = store::InternalVerdict::kError;
  }
  if (a.execution) {
    r.executed = true;
    r.execution_ok = a.execution->executed;
  }
  if (a.external) {
    r.external_verdict =
        a.external->yes ? store::ExternalVerdict::kYes : store::ExternalVerdict::kNo;
    if (!a.external->yes) r.external_reason = a.external->reason;
  } else if (external_on && a.after && a.end == AttemptEnd::kModelError) {
    r.external_verdict = store::ExternalVerdict::kError;
  }
  if (a.state_judge) {
    r.judge_task_success = a.state_judge->ok;
    r.judge_detail_json = a.state_judge->detail;
  }
  if (a.execution) {
    r.failure_kind = AttemptFailureKind(true, a.execution->failure_kind, a.execution->executed,
                                        r.judge_task_success);
  }
  if (a.execution) {
    // the skill's own account of the execution, beside the judge's numbers
    nlohmann::json detail = nlohmann::json::object();
    if (!r.judge_detail_json.empty()) {
      detail = nlohmann::json::parse(r.judge_detail_json, nullptr, false);
      if (!detail.is_object()) detail = {{"judge", r.judge_detail_json}};
    }
    detail["execution"] = a.execution->detail;
    detail["executed_id"] = a.execution->executed_id;
    r.judge_detail_json = detail.dump();
    r.physics_warnings = a.execution->physics_warnings;
  }
  if (a.selection_judge) {
    r.judge_selection_valid = a.selection_judge->ok;
    r.truth_selection_consistent = a.selection_judge->ok;
  }
  if (a.after) {
    const int from = a.external_before.empty() ? a.before.index : a.external_before[0].index;
    r.truth_execution_succeeded = env_->JudgeTransition(from, a.after->index).ok;
  }
  // a rebuilt step is compared with its record, not written: no calls, no line; its pictures
  // are put again (a no-op where the file exists), which restores any that an interrupted run
  // had not written yet (the store writes them off the loop's thread)
  {
    std::optional<store::ImageRef> before = Put(a.before, "before");
    std::optional<store::ImageRef> after, initial;
    if (a.after) after = Put(*a.after, "after");
    if (options_.before_image != BeforeImage::kReplace && !a.external_before.empty()) {
      initial = Put(a.external_before[0], "initial");
    }
    if (!replayed) {
      r.before_image = before;
      r.after_image = after;
      r.initial_image = initial;
    }
    // the second view's pictures, named in the External evidence by their address
    std::vector<const Frame*> shown = {&a.before};
    if (a.after) shown.push_back(&*a.after);
    for (const Frame& f : a.external_before) shown.push_back(&f);
    for (const Frame* f : shown) {
      if (!store_ || !f->second_image) continue;
      Result<store::ImageRef> ref = store_->PutImage(f->second_image, "head");
      if (!ref) throw StoreError(ref.error().ToString());
      if (!replayed) r.extra_images.push_back(*ref);
    }
  }
  r.error = a.error;
  r.calls = calls_.Take(a.step, a.attempt);
  if (!replayed) {
    result_->model_calls += static_cast<int>(r.calls.size());
    ++result_->attempts;
  }

  // the progress line
  if (printer_ && !replayed) {
    AttemptLine line;
    line.scenario_id = scenario_.id;
    line.step = a.step + 1;
    line.attempt = a.attempt + 1;
    line.instruction = scenario_.steps.at(a.step).instruction;
    line.choice = a.selection ? TargetText(*a.selection) : "(no answer)";
    line.internal = store::InternalVerdictName(r.internal_verdict);
    line.external = store::ExternalVerdictName(r.external_verdict);
    line.judge = r.judge_task_success ? (*r.judge_task_success ? "ok" : "fail") : "-";
    printer_(line);
  }
  attempts_.push_back(std::move(r));
}

void Recorder::OnStep(const StepRecord& s, const ReasoningContext& context) {
  store::StepRecord r = StepRow(s.step);
  r.instruction = s.instruction;
  r.outcome = s.outcome;
  if (!s.attempts.empty()) {
    r.internal_rejections = s.attempts.back().n_int;
    r.external_rejections = s.attempts.back().n_ext;
  }
  // the last selection that went on to execution
  r.judge_selection_valid = std::nullopt;
  for (std::size_t i = s.attempts.size(); i-- > 0;) {
    const AttemptRecord& a = s.attempts[i];
    if (a.selection && a.end != AttemptEnd::kInternalRejected && a.after) {
      if (a.execution) r.final_selection = a.selection->ids;
      if (a.selection_judge) r.judge_selection_valid = a.selection_judge->ok;
      break;
    }
  }
  if (s.outcome != StepOutcome::kNotReached && !r.judge_selection_valid) {
    r.judge_selection_valid = false;
  }
  if (s.final_judge) r.judge_task_success = s.final_judge->ok;
  r.funnel = Counts(env_->CandidateFunnel());
  if (s.outcome != StepOutcome::kNotReached) {
    r.valid_candidates = CountValidCandidates(*env_, scenario_.task);
  }
  r.context_json = ContextJson(context, s.context_begin, s.context_end);
  for (const AttemptRecord& a : s.attempts) {
    if (a.end == AttemptEnd::kModelError) r.error = a.error;
  }
  const auto now = Clock::now();
  r.started_utc = mark_utc_;
  r.finished_utc = store::NowUtcIso();
  r.wall_s = Seconds(mark_, now);
  mark_ = now;
  mark_utc_ = r.finished_utc;
  r.attempts = std::move(attempts_);
  attempts_.clear();
  // a rebuilt step must reproduce its record, or the state after it is not the recorded one
  if (Replayed(s.step)) {
    const std::string diff = StepDifference((*recorded_)[s.step], r);
    if (!diff.empty()) throw ReplayDiverged(r.step_index, diff);
  }
  Commit(r, s.task_success());
}

void Recorder::RecordUnplayedSteps(const Funnel& funnel, const std::string& error) {
  const std::string now = store::NowUtcIso();
  for (int i = 0; i < scenario_.JudgedSteps(); ++i) {
    store::StepRecord r = StepRow(i);
    r.outcome = store::Outcome::kInfraError;
    r.funnel = Counts(funnel);
    r.error = error;
    r.started_utc = r.finished_utc = now;
    Commit(r, false);
  }
}

store::StepRecord Recorder::StepRow(int step) const {
  store::StepRecord r;
  r.episode_key = episode_key_;
  r.step_index = step + 1;
  r.instruction = scenario_.steps.at(step).instruction;
  r.category = Category(scenario_, step);
  r.expectation_json = ExpectationJson(scenario_.steps.at(step)).dump();
  return r;
}

void Recorder::Commit(const store::StepRecord& r, bool task_success) {
  ++result_->step_outcomes[store::OutcomeName(r.outcome)];
  ++result_->steps;
  if (task_success) ++result_->steps_success;
  if (Replayed(r.step_index - 1)) {
    ++result_->resumed_steps;  // in the database already
    return;
  }
  if (store_) {
    Result<void> ok = store_->CommitStep(r);
    if (!ok) throw StoreError(ok.error().ToString());
  }
}

std::optional<store::ImageRef> Recorder::Put(const Frame& f, const char* kind) {
  if (!store_ || !f.image) return std::nullopt;
  auto it = images_.find(f.index);
  if (it != images_.end()) return it->second;
  Result<store::ImageRef> ref = store_->PutImage(f.image, f.index == 0 ? "initial" : kind);
  if (!ref) throw StoreError(ref.error().ToString());
  images_.emplace(f.index, *ref);
  return *ref;
}

}  // namespace replanbench::loop
