#include "replanbench/loop/episode_runner.h"

#include <algorithm>
#include <chrono>

#include "replanbench/common/check.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/provenance.h"
#include "replanbench/common/rng.h"

namespace replanbench::loop {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

store::CorrectionMode ModeOf(Corrections c) {
  switch (c) {
    case Corrections::kNone:
      return store::CorrectionMode::kNone;
    case Corrections::kInternal:
      return store::CorrectionMode::kInternal;
    case Corrections::kExternal:
      return store::CorrectionMode::kExternal;
    case Corrections::kFull:
      break;
  }
  return store::CorrectionMode::kFull;
}

store::Outcome OutcomeOf(StepOutcome o) {
  switch (o) {
    case StepOutcome::kSuccess:
      return store::Outcome::kSuccess;
    case StepOutcome::kSelectionFailure:
      return store::Outcome::kSelectionFailure;
    case StepOutcome::kExecutionFailure:
      return store::Outcome::kExecutionFailure;
    case StepOutcome::kUnexecutable:
      return store::Outcome::kUnexecutable;
    case StepOutcome::kModelError:
      return store::Outcome::kInfraError;
    case StepOutcome::kNotRun:
      break;
  }
  return store::Outcome::kNotReached;
}

std::string Category(const Scenario& s, int step) {
  if (s.adversarial) {
    return s.adversarial->check == Adversarial::Check::kInternal ? "adversarial_internal"
                                                                 : "adversarial_external";
  }
  if (s.task == TaskKind::kFixation) return "position_adjustment";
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
  return j;
}

std::string ContextJson(const ReasoningContext& c, std::size_t begin, std::size_t end) {
  nlohmann::json j = nlohmann::json::array();
  for (std::size_t i = begin; i < end && i < c.entries().size(); ++i) {
    j.push_back({{"kind", EntryKindName(c.entries()[i].kind)}, {"text", c.entries()[i].text}});
  }
  return j.dump();
}

std::string SourceRelative(const std::string& file) {
  std::error_code ec;
  const auto rel = std::filesystem::relative(file, SourceRoot(), ec);
  if (ec || rel.empty() || rel.native().rfind("..", 0) == 0) return file;
  return rel.generic_string();
}

// the ground-truth judge of Algorithm 1 over the environment
class EnvironmentJudge : public Judge {
 public:
  EnvironmentJudge(const Scenario& s, Environment& env) : scenario_(s), env_(env) {}
  void BeginStep(int step) override { env_.BeginStep(step, scenario_.steps.at(step)); }
  JudgeResult JudgeSelection(int, const Selection& selection) override {
    return env_.JudgeSelection(selection);
  }
  JudgeResult JudgeState(int) override {
    const TransitionJudgement t = env_.JudgeTransition(env_.StepStartFrame(), env_.LastFrame());
    return JudgeResult{t.ok, t.measure, t.detail_json};
  }

 private:
  const Scenario& scenario_;
  Environment& env_;
};

// writes the episode into the store as Algorithm 1 reports it, one transaction per step
class Recorder : public EpisodeListener {
 public:
  Recorder(const Scenario& scenario, const LoopOptions& options, Environment& env, CallLog& calls,
           store::Store* store, std::string episode_key,
           const std::function<void(const AttemptLine&)>& printer, EpisodeResult* result)
      : scenario_(scenario),
        options_(options),
        env_(env),
        calls_(calls),
        store_(store),
        episode_key_(std::move(episode_key)),
        printer_(printer),
        result_(result),
        mark_utc_(store::NowUtcIso()),
        mark_(Clock::now()) {}

  void OnAttempt(const AttemptRecord& a) override {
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
      r.truth_execution_succeeded = env_.JudgeTransition(from, a.after->index).ok;
    }
    r.before_image = Put(a.before, "before");
    if (a.after) r.after_image = Put(*a.after, "after");
    if (options_.before_image != BeforeImage::kReplace && !a.external_before.empty()) {
      r.initial_image = Put(a.external_before[0], "initial");
    }
    r.error = a.error;
    r.calls = calls_.Take(a.step, a.attempt);
    result_->model_calls += static_cast<int>(r.calls.size());
    ++result_->attempts;

    // the progress line
    if (printer_) {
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

  void OnStep(const StepRecord& s, const ReasoningContext& context) override {
    store::StepRecord r;
    r.episode_key = episode_key_;
    r.step_index = s.step + 1;
    r.instruction = s.instruction;
    r.category = Category(scenario_, s.step);
    r.expectation_json = ExpectationJson(scenario_.steps.at(s.step)).dump();
    r.outcome = OutcomeOf(s.outcome);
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
    if (s.outcome != StepOutcome::kNotRun && !r.judge_selection_valid) {
      r.judge_selection_valid = false;
    }
    if (s.final_judge) r.judge_task_success = s.final_judge->ok;
    const Funnel f = env_.CandidateFunnel();
    r.funnel = store::FunnelCounts{f.sampled, f.collision_free, f.reachable, f.plannable};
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

    ++result_->step_outcomes[store::OutcomeName(r.outcome)];
    ++result_->steps;
    if (s.task_success()) ++result_->steps_success;
    if (store_) {
      Result<void> ok = store_->CommitStep(r);
      if (!ok) throw StoreFailure(ok.error().ToString());
    }
  }

  // a failed store write ends the episode (caught by the runner)
  struct StoreFailure : std::runtime_error {
    using std::runtime_error::runtime_error;
  };

 private:
  std::optional<store::ImageRef> Put(const Frame& f, const char* kind) {
    if (!store_ || !f.image) return std::nullopt;
    auto it = images_.find(f.index);
    if (it != images_.end()) return it->second;
    Result<store::ImageRef> ref = store_->PutImage(*f.image, f.index == 0 ? "initial" : kind);
    if (!ref) throw StoreFailure(ref.error().ToString());
    images_.emplace(f.index, *ref);
    return *ref;
  }

  const Scenario& scenario_;
  const LoopOptions& options_;
  Environment& env_;
  CallLog& calls_;
  store::Store* store_;
  std::string episode_key_;
  const std::function<void(const AttemptLine&)>& printer_;
  EpisodeResult* result_;
  std::string mark_utc_;
  Clock::time_point mark_;
  std::vector<store::AttemptRecord> attempts_;
  std::map<int, store::ImageRef> images_;
};

// the first failed step's outcome, else Success
store::Outcome EpisodeOutcome(const std::vector<store::Outcome>& steps) {
  for (store::Outcome o : steps) {
    if (o != store::Outcome::kSuccess && o != store::Outcome::kNotReached) return o;
  }
  return store::Outcome::kSuccess;
}

}  // namespace

void CallLog::Add(int step, int attempt, store::ModelCallRecord call) {
  auto& v = calls_[{step, attempt}];
  call.call_index = static_cast<int>(v.size());
  v.push_back(std::move(call));
}

std::vector<store::ModelCallRecord> CallLog::Take(int step, int attempt) {
  auto it = calls_.find({step, attempt});
  if (it == calls_.end()) return {};
  std::vector<store::ModelCallRecord> out = std::move(it->second);
  calls_.erase(it);
  return out;
}

EpisodeRunner::EpisodeRunner(RunConfig config, const EnvironmentFactory& environments,
                             ModelFactory& models, store::Store* store)
    : config_(std::move(config)), environments_(environments), models_(models), store_(store) {}

store::ConfigRecord EpisodeRunner::ConfigRow() const {
  store::ConfigRecord c;
  c.vlm_config = models_.Name();
  c.corrections = ModeOf(config_.loop.corrections);
  c.scenario_set = config_.scenario_set;
  c.seed = config_.seed;
  c.variant = config_.variant;
  c.synthetic = models_.Synthetic();
  c.options_json = ToJson(config_.loop).dump();
  return c;
}

std::uint64_t EpisodeRunner::EpisodeSeed(const Scenario& scenario) const {
  return DeriveSeed(config_.seed, scenario.seed, "episode#" + std::to_string(config_.trial));
}

store::EpisodeRecord EpisodeRunner::EpisodeRow(const Scenario& scenario) const {
  store::EpisodeRecord e;
  e.config = ConfigRow();
  e.scenario_id = scenario.id;
  e.scenario_file = SourceRelative(scenario.file);
  e.trial = config_.trial;
  e.task = TaskKindName(scenario.task);
  e.arm = ArmName(scenario.arm);
  e.num_steps = scenario.JudgedSteps();
  e.seed = EpisodeSeed(scenario);
  e.started_utc = store::NowUtcIso();
  return e;
}

EpisodeResult EpisodeRunner::Run(const Scenario& scenario) {
  return scenario.adversarial ? RunAdversarial(scenario) : RunAlgorithm(scenario);
}

struct EpisodeRunner::Episode {
  std::unique_ptr<Environment> env;
  std::vector<Candidate> candidates;  // O in prompt order
  CallLog calls;
  EpisodeModelContext model_context;
  EpisodeModels models;
};

std::unique_ptr<EpisodeRunner::Episode> EpisodeRunner::Prepare(
    const Scenario& scenario, std::uint64_t seed, const store::EpisodeRecord& row) {
  auto e = std::make_unique<Episode>();
  const ImageOptions image_options{config_.loop.annotate_images,
                                   config_.loop.occlusion_free_render};
  e->env = environments_.Make(scenario, seed, image_options);
  // O in prompt order (shuffled per episode seed with the option)
  e->candidates = e->env->Candidates();
  if (config_.loop.shuffle_candidates) {
    Rng rng(DeriveSeed(seed, 0, "candidate_order"));
    rng.Shuffle(e->candidates);
  }
  e->model_context = EpisodeModelContext{&scenario, e->env.get(), &e->calls, &config_.loop, seed, {}};
  for (const Candidate& c : e->candidates) e->model_context.prompt_order.push_back(c.id);
  {
    std::lock_guard<std::mutex> lock(models_mutex_);
    e->models = models_.Make(e->model_context);
  }
  if (store_) {
    Result<void> begun = store_->BeginEpisode(row);
    if (!begun) throw InputError("results database: " + begun.error().ToString());
  }
  return e;
}

EpisodeResult EpisodeRunner::RunAlgorithm(const Scenario& scenario) {
  const auto start = Clock::now();
  const std::uint64_t seed = EpisodeSeed(scenario);
  const store::EpisodeRecord row = EpisodeRow(scenario);
  EpisodeResult result;
  result.episode_key = row.Key();
  result.scenario_id = scenario.id;

  // the world first: a scenario it cannot play is an InputError before anything is written
  const std::unique_ptr<Episode> episode = Prepare(scenario, seed, row);
  const std::unique_ptr<Environment>& env = episode->env;
  const std::vector<Candidate>& candidates = episode->candidates;
  CallLog& calls = episode->calls;
  EpisodeModels& models = episode->models;

  // an empty O (every candidate filtered out) is the cell's failure, not the models'
  if (candidates.empty()) return EmptyCandidateSet(scenario, *env, start, std::move(result));

  EpisodeSpec spec;
  spec.task = scenario.task;
  spec.selection_size = scenario.task == TaskKind::kFixation ? 3 : 1;
  spec.instructions = scenario.Instructions();
  spec.candidates = candidates;
  EnvironmentJudge judge(scenario, *env);
  Recorder recorder(scenario, config_.loop, *env, calls, store_, result.episode_key, printer_,
                    &result);
  EpisodeDeps deps{models.selector.get(),
                   models.internal.get(),
                   env.get(),
                   env.get(),
                   models.external.get(),
                   &judge,
                   &recorder};

  std::vector<store::Outcome> outcomes;
  try {
    EpisodeRecord record = RunAlgorithm1(spec, config_.loop, deps);
    for (const StepRecord& s : record.steps) outcomes.push_back(OutcomeOf(s.outcome));
    result.outcome = EpisodeOutcome(outcomes);
    for (const StepRecord& s : record.steps) {
      for (const AttemptRecord& a : s.attempts) {
        if (a.end == AttemptEnd::kModelError) result.error = a.error;
      }
    }
  } catch (const SimError& e) {
    result.outcome = store::Outcome::kInfraError;
    result.error = std::string("simulator: ") + e.what();
  } catch (const Recorder::StoreFailure& e) {
    result.outcome = store::Outcome::kInfraError;
    result.error = std::string("results database: ") + e.what();
  }
  result.wall_s = Seconds(start, Clock::now());
  if (store_) {
    Result<void> done = store_->FinishEpisode(result.episode_key, result.outcome,
                                              store::NowUtcIso(), result.wall_s, result.error);
    if (!done) throw InputError("results database: " + done.error().ToString());
  }
  return result;
}

EpisodeResult EpisodeRunner::EmptyCandidateSet(const Scenario& scenario, Environment& env,
                                               std::chrono::steady_clock::time_point start,
                                               EpisodeResult result) {
  const Funnel f = env.CandidateFunnel();
  auto count = [](const std::optional<int>& n) { return n ? std::to_string(*n) : "?"; };
  result.outcome = store::Outcome::kInfraError;
  result.error = "the candidate set O is empty (funnel: sampled " + count(f.sampled) +
                 ", collision-free " + count(f.collision_free) + ", reachable " +
                 count(f.reachable) + ", plannable " + count(f.plannable) + ")";
  const std::string now = store::NowUtcIso();
  for (int i = 0; i < scenario.JudgedSteps(); ++i) {
    store::StepRecord r;
    r.episode_key = result.episode_key;
    r.step_index = i + 1;
    r.instruction = scenario.steps[i].instruction;
    r.category = Category(scenario, i);
    r.expectation_json = ExpectationJson(scenario.steps[i]).dump();
    r.outcome = store::Outcome::kInfraError;
    r.funnel = store::FunnelCounts{f.sampled, f.collision_free, f.reachable, f.plannable};
    r.error = result.error;
    r.started_utc = r.finished_utc = now;
    ++result.steps;
    ++result.step_outcomes[store::OutcomeName(r.outcome)];
    if (store_) {
      Result<void> ok = store_->CommitStep(r);
      if (!ok) throw InputError("results database: " + ok.error().ToString());
    }
  }
  result.wall_s = Seconds(start, Clock::now());
  if (store_) {
    Result<void> done = store_->FinishEpisode(result.episode_key, result.outcome,
                                              store::NowUtcIso(), result.wall_s, result.error);
    if (!done) throw InputError("results database: " + done.error().ToString());
  }
  return result;
}

EpisodeResult EpisodeRunner::RunAdversarial(const Scenario& scenario) {
  const auto start = Clock::now();
  const std::uint64_t seed = EpisodeSeed(scenario);
  const store::EpisodeRecord row = EpisodeRow(scenario);
  EpisodeResult result;
  result.episode_key = row.Key();
  result.scenario_id = scenario.id;
  const Adversarial& adv = *scenario.adversarial;

  const std::unique_ptr<Episode> episode = Prepare(scenario, seed, row);
  const std::unique_ptr<Environment>& env = episode->env;
  const std::vector<Candidate>& candidates = episode->candidates;
  CallLog& calls = episode->calls;
  EpisodeModels& models = episode->models;

  if (candidates.empty()) return EmptyCandidateSet(scenario, *env, start, std::move(result));

  // one isolated check on a forged input: the checker should answer NO
  ReasoningContext context;
  context.AddInstruction(scenario.steps[0].instruction);
  AttemptRecord a;
  a.step = 0;
  a.attempt = 0;
  a.before = env->Capture(0, "initial");
  env->BeginStep(0, scenario.steps[0]);
  const std::string& l = scenario.steps[0].instruction;
  const int size = scenario.task == TaskKind::kFixation ? 3 : 1;
  StepRecord step;
  step.step = 0;
  step.instruction = l;
  step.outcome = StepOutcome::kSuccess;
  bool detected = false;
  if (adv.check == Adversarial::Check::kInternal) {
    a.selection = env->ForgeSelection(adv.inject);
    a.format = ValidateFormat(*a.selection, candidates, size);
    a.selection_judge = env->JudgeSelection(*a.selection);
    InternalRequest request{scenario.task, 0, 0, &l, &*a.selection, &candidates, &a.before};
    Result<Verdict> v = models.internal->Check(request);
    if (v) {
      a.internal = *v;
      detected = !v->yes;
      a.end = detected ? AttemptEnd::kInternalRejected : AttemptEnd::kAccepted;
      if (detected) context.AddLogicFeedback(v->reason);
    } else {
      a.error = v.error().ToString();
      a.end = AttemptEnd::kModelError;
      step.outcome = StepOutcome::kModelError;
    }
    // the internal-only view of the options, so the recorder writes the verdict
  } else {
    a.execution = env->ForgeExecution(adv.inject);
    a.after = env->Capture(1, "forged.after");
    a.state_judge = JudgeResult{};
    const TransitionJudgement t = env->JudgeTransition(0, 1);
    a.state_judge = JudgeResult{t.ok, t.measure, t.detail_json};
    a.external_before = {a.before};
    ExternalRequest request;
    request.task = scenario.task;
    request.instruction = &l;
    request.before = {&a.external_before[0]};
    request.after = &*a.after;
    Result<Verdict> v = models.external->Check(request);
    if (v) {
      a.external = *v;
      detected = !v->yes;
      a.end = detected ? AttemptEnd::kExternalRejected : AttemptEnd::kAccepted;
      if (detected) context.AddPhysicalFeedback(v->reason);
    } else {
      a.error = v.error().ToString();
      a.end = AttemptEnd::kModelError;
      step.outcome = StepOutcome::kModelError;
    }
  }
  a.n_int = a.end == AttemptEnd::kInternalRejected ? 1 : 0;
  a.n_ext = a.end == AttemptEnd::kExternalRejected ? 1 : 0;
  // the step's judge: did the checker detect the forged input?
  step.final_judge = JudgeResult{detected, detected ? 1.0 : 0.0, detected ? "detected" : "missed"};
  step.context_begin = 0;
  step.context_end = context.entries().size();
  step.attempts.push_back(a);

  LoopOptions recorded = config_.loop;
  recorded.corrections =
      adv.check == Adversarial::Check::kInternal ? Corrections::kInternal : Corrections::kExternal;
  Recorder recorder(scenario, recorded, *env, calls, store_, result.episode_key, printer_, &result);
  try {
    recorder.OnAttempt(a);
    recorder.OnStep(step, context);
    result.outcome = OutcomeOf(step.outcome);
    result.error = a.error;
  } catch (const Recorder::StoreFailure& e) {
    result.outcome = store::Outcome::kInfraError;
    result.error = std::string("results database: ") + e.what();
  }
  result.wall_s = Seconds(start, Clock::now());
  if (store_) {
    Result<void> done = store_->FinishEpisode(result.episode_key, result.outcome,
                                              store::NowUtcIso(), result.wall_s, result.error);
    if (!done) throw InputError("results database: " + done.error().ToString());
  }
  return result;
}

nlohmann::json RunProvenance(const RunConfig& config, const ModelFactory& models,
                             const EnvironmentFactory& environments) {
  nlohmann::json j = store::ProvenanceJson(CollectProvenance());
  j["run_seed"] = config.seed;
  j["threads"] = 1;
  j["prompt_template_hashes"] = models.PromptHashes();
  j["loop_options"] = ToJson(config.loop);
  j["environment"] = environments.Backend();
  j["synthetic_models"] = models.Synthetic();
  // the documented choices where the paper is loose, spelled out
  j["choices"] = {
      {"after_failure",
       config.loop.after_failure == AfterFailure::kEndEpisode
           ? "Algorithm 1 returns: the episode ends, its remaining steps count as failed"
           : "continue with the next instruction"},
      {"unexecutable_selection_without_internal",
       config.loop.unexecutable == Unexecutable::kNoOp
           ? "stored as o_target, nothing executed, x_new captured and checked as usual"
           : "the step fails at once"},
      {"before_image_after_failure", BeforeImageName(config.loop.before_image)},
      {"external_sees_history", config.loop.external_sees_history},
      {"candidate_set", "O generated once per episode, as Algorithm 1 initialises it"},
      {"unparsable_verdict", "counts as a failed check (not YES)"},
  };
  return j;
}

nlohmann::json RunConfiguration(const RunConfig& config, const ModelFactory& models,
                                const EnvironmentFactory& environments) {
  return nlohmann::json{{"vlm", models.Name()},
                        {"vlm_config", models.Describe()},
                        {"scenario_set", config.scenario_set},
                        {"seed", config.seed},
                        {"variant", config.variant},
                        {"trial", config.trial},
                        {"environment", environments.Backend()},
                        {"loop", ToJson(config.loop)}};
}

store::RunRecord MakeRunRecord(const RunConfig& config, const ModelFactory& models,
                               const EnvironmentFactory& environments) {
  store::RunRecord r;
  std::string vlm = models.Name();
  std::replace(vlm.begin(), vlm.end(), ':', '_');
  r.run_id = config.scenario_set + "-" + vlm + "-" + CorrectionsName(config.loop.corrections) +
             "-s" + std::to_string(config.seed);
  r.created_utc = store::NowUtcIso();
  const Provenance p = CollectProvenance();
  r.git_revision = p.git_revision;
  const nlohmann::json configuration = RunConfiguration(config, models, environments);
  r.grid_hash = Sha256Hex(configuration.dump());
  r.provenance_json = RunProvenance(config, models, environments).dump();
  r.config_json = configuration.dump();
  return r;
}

OpenedRun OpenRunStore(const std::filesystem::path& out, const store::RunRecord& wanted,
                       bool resume) {
  const bool exists = std::filesystem::exists(out / store::kDatabaseFile);
  if (!(resume && exists)) return OpenedRun{store::Store::Create(out, wanted), {}, 0};
  OpenedRun r{store::Store::Open(out), {}, 0};
  const std::vector<store::RunRecord> runs = r.db.Runs();
  if (runs.empty() || runs[0].grid_hash != wanted.grid_hash) {
    throw InputError(out.string() + ": --resume: expected the run's configuration (" +
                     (runs.empty() ? std::string("none") : runs[0].config_json) +
                     "), found another one (" + wanted.config_json + ")");
  }
  Result<int> discarded = r.db.DiscardIncompleteEpisodes();
  if (!discarded) throw InputError(out.string() + ": " + discarded.error().ToString());
  r.discarded = *discarded;
  Result<std::set<std::string>> keys = r.db.CompletedEpisodeKeys();
  if (!keys) throw InputError(out.string() + ": " + keys.error().ToString());
  r.completed = *keys;
  return r;
}

RunSummary RunScenarios(const std::vector<Scenario>& scenarios, const RunConfig& config,
                        const EnvironmentFactory& environments, ModelFactory& models,
                        const std::filesystem::path& out, bool resume,
                        std::function<void(const AttemptLine&)> printer) {
  const auto start = Clock::now();
  RunSummary summary;
  OpenedRun opened = OpenRunStore(out, MakeRunRecord(config, models, environments), resume);
  store::Store& db = opened.db;
  summary.discarded = opened.discarded;
  const std::set<std::string>& completed = opened.completed;
  EpisodeRunner runner(config, environments, models, &db);
  runner.set_printer(std::move(printer));
  for (const Scenario& s : scenarios) {
    const std::string key = runner.EpisodeRow(s).Key();
    if (completed.count(key)) {
      EpisodeResult skipped;
      skipped.episode_key = key;
      skipped.scenario_id = s.id;
      skipped.skipped = true;
      summary.episodes.push_back(skipped);
      ++summary.skipped;
      continue;
    }
    summary.episodes.push_back(runner.Run(s));
  }
  summary.wall_s = Seconds(start, Clock::now());
  return summary;
}

}  // namespace replanbench::loop
