#include "replanbench/loop/episode_runner.h"

#include <chrono>
#include <cstdio>

#include "recorder.h"
#include "replanbench/common/provenance.h"
#include "replanbench/common/rng.h"
#include "replanbench/loop/adversarial.h"

namespace replanbench::loop {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string SourceRelative(const std::string& file) {
  std::error_code ec;
  const auto rel = std::filesystem::relative(file, SourceRoot(), ec);
  if (ec || rel.empty() || rel.native().rfind("..", 0) == 0) return file;
  return rel.generic_string();
}

std::string EmptySetError(const Funnel& f) {
  auto count = [](const std::optional<int>& n) { return n ? std::to_string(*n) : "?"; };
  return "the candidate set O is empty (funnel: sampled " + count(f.sampled) + ", collision-free " +
         count(f.collision_free) + ", reachable " + count(f.reachable) + ", plannable " +
         count(f.plannable) + ")";
}

// the ground-truth judge of Algorithm 1 over the environment
class EnvironmentJudge : public Judge {
 public:
  EnvironmentJudge(const Scenario& s, GroundTruth& truth) : scenario_(s), env_(truth) {}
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
  GroundTruth& env_;
};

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
  c.corrections = config_.loop.corrections;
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
  // what the results depend on, so that a resume notices an edited file
  e.inputs = config_.inputs;
  e.inputs.merge(ScenarioInputs(scenario));
  e.inputs.merge(PromptInputs(models_.PromptHashes()));
  // the grip prompts are the grip task's alone: no other episode depends on them
  if (scenario.task != TaskKind::kGrip) {
    std::erase_if(e.inputs, [](const auto& in) {
      return in.first.starts_with("prompt:") && in.first.ends_with("_grip");
    });
  }
  return e;
}

struct EpisodeRunner::Episode {
  std::unique_ptr<Environment> env;   // null when the world could not be made
  std::vector<Candidate> candidates;  // O in prompt order
  CallLog calls;
  EpisodeModelContext model_context;
  EpisodeModels models;
};

void EpisodeRunner::Prepare(const Scenario& scenario, std::uint64_t seed, Episode* e) {
  const ImageOptions image_options{config_.loop.annotate_images, config_.loop.occlusion_free_render,
                                   ExternalOn(config_.loop.corrections),
                                   config_.loop.second_view != SecondView::kNone};
  e->env = environments_.Make(scenario, seed, image_options);
  if (scenario.adversarial && !e->env->forger()) {
    throw InputError(scenario.file + ": the " + environments_.Backend() +
                     " environment cannot forge the inputs of an adversarial check");
  }
  // O in prompt order (shuffled per episode seed with the option)
  e->candidates = e->env->Candidates();
  if (config_.loop.shuffle_candidates) {
    Rng rng(DeriveSeed(seed, 0, "candidate_order"));
    rng.Shuffle(e->candidates);
  }
  // each model reads only the capabilities it needs (the factory refuses missing ones)
  e->model_context =
      EpisodeModelContext{&scenario, e->env->prompt_facts(), e->env.get(), e->env->oracle_facts(),
                          &e->calls, &config_.loop,          seed,         {}};
  for (const Candidate& c : e->candidates) e->model_context.prompt_order.push_back(c.id);
  std::lock_guard<std::mutex> lock(models_mutex_);
  e->models = models_.Make(e->model_context);
}

std::vector<StepRecord> EpisodeRunner::PlayAlgorithm(
    const Scenario& scenario, Episode& episode, EpisodeListener& listener,
    const std::vector<store::StepRecord>& recorded) {
  EpisodeSpec spec;
  spec.task = scenario.task;
  spec.selection_size = scenario.task == TaskKind::kFixation ? 3 : 1;
  spec.instructions = scenario.Instructions();
  spec.candidates = episode.candidates;
  if (scenario.task == TaskKind::kGrip && episode.env->prompt_facts()) {
    spec.grip_limits = episode.env->prompt_facts()->GripRanges();
  }
  EnvironmentJudge judge(scenario, *episode.env);
  EpisodeModels& models = episode.models;
  // the finished steps answer from the database, the rest from the models
  const ReplayedModels replay =
      ReplayModels(models.selector.get(), models.internal.get(), models.external.get(), &recorded);
  const bool rebuild = !recorded.empty();
  EpisodeDeps deps{rebuild ? replay.selector.get() : models.selector.get(),
                   rebuild ? replay.internal.get() : models.internal.get(),
                   episode.env.get(),
                   episode.env.get(),
                   rebuild ? replay.external.get() : models.external.get(),
                   &judge,
                   &listener};
  return RunAlgorithm1(spec, config_.loop, deps).steps;
}

EpisodeResult EpisodeRunner::Run(const Scenario& scenario,
                                 std::optional<std::vector<store::StepRecord>> continued) {
  const bool resumed = continued.has_value();
  std::vector<store::StepRecord> recorded =
      resumed ? std::move(*continued) : std::vector<store::StepRecord>{};
  for (;;) {
    tl::expected<EpisodeResult, ReplayDiverged> played = TryPlay(scenario, resumed, recorded);
    if (played) return std::move(*played);
    // the state after that step cannot be rebuilt exactly: keep the steps before it
    const ReplayDiverged& d = played.error();
    if (!store_) throw d;  // nothing to cut: Replay is the call for a runner without a store
    const std::string key = EpisodeRow(scenario).Key();
    std::fprintf(stderr, "resume: %s: %s; playing it again from step %d\n", key.c_str(), d.what(),
                 d.step_index());
    Result<void> cut = store_->TruncateSteps(key, d.step_index() - 1);
    if (!cut) throw StoreError(store_->dir().string() + ": " + cut.error().ToString());
    recorded.resize(static_cast<std::size_t>(d.step_index() - 1));
  }
}

Result<EpisodeResult> EpisodeRunner::Replay(const Scenario& scenario,
                                            const std::vector<store::StepRecord>& recorded) {
  tl::expected<EpisodeResult, ReplayDiverged> played = TryPlay(scenario, true, recorded);
  if (!played) return MakeError(ErrorCode::kInvalid, played.error().what());
  return std::move(*played);
}

tl::expected<EpisodeResult, ReplayDiverged> EpisodeRunner::TryPlay(
    const Scenario& scenario, bool continued, const std::vector<store::StepRecord>& recorded) {
  try {
    return Play(scenario, continued, recorded);
  } catch (const ReplayDiverged& d) {
    return tl::unexpected<ReplayDiverged>(d);
  }
}

EpisodeResult EpisodeRunner::Play(const Scenario& scenario, bool continued,
                                  const std::vector<store::StepRecord>& recorded) {
  const auto start = Clock::now();
  const std::uint64_t seed = EpisodeSeed(scenario);
  const store::EpisodeRecord row = EpisodeRow(scenario);
  EpisodeResult result;
  result.episode_key = row.Key();
  result.scenario_id = scenario.id;
  auto fail = [&result](const char* what, const std::exception& e) {
    result.outcome = store::Outcome::kInfraError;
    result.error = std::string(what) + ": " + e.what();
  };

  // an isolated check whose one step was recorded before the run stopped: finish it as recorded
  if (scenario.adversarial && !recorded.empty()) {
    const store::StepRecord& done = recorded.front();
    result.outcome = done.outcome;
    result.error = done.error;
    result.steps = result.resumed_steps = 1;
    ++result.step_outcomes[store::OutcomeName(done.outcome)];
    result.steps_success =
        done.outcome == store::Outcome::kSuccess && done.judge_task_success.value_or(false);
    return FinishEpisode(std::move(result), start, /*begun=*/true);
  }
  // the world first: a scenario it cannot play is an InputError before anything is written; a
  // simulator failure making it is this episode's InfraError
  const auto episode = std::make_unique<Episode>();
  try {
    Prepare(scenario, seed, episode.get());
  } catch (const SimError& e) {
    fail("simulator", e);
    episode->env.reset();
  }
  // an adversarial check is recorded under the correction it checks
  const LoopOptions options = scenario.adversarial
                                  ? AdversarialRecordOptions(config_.loop, *scenario.adversarial)
                                  : config_.loop;
  Recorder recorder(scenario, options, episode->env.get(), episode->calls, store_,
                    result.episode_key, printer_, &result, &recorded);
  // a continued episode's row exists: this runner finishes it
  bool begun = continued;
  try {
    if (store_ && !continued) {
      Result<void> ok = store_->BeginEpisode(row);
      if (!ok) throw StoreError(ok.error().ToString());
    }
    begun = true;
    if (!episode->env) {
      // the world could not be made: nothing was played
      recorder.RecordUnplayedSteps(Funnel{}, result.error);
    } else if (episode->candidates.empty() && scenario.task != TaskKind::kGrip) {
      // an empty O (every candidate filtered out) is the cell's failure, not the models'
      result.outcome = store::Outcome::kInfraError;
      result.error = EmptySetError(episode->env->CandidateFunnel());
      recorder.RecordUnplayedSteps(episode->env->CandidateFunnel(), result.error);
    } else {
      const std::vector<StepRecord> steps =
          scenario.adversarial
              ? std::vector<StepRecord>{RunAdversarialCheck(
                    scenario, episode->candidates,
                    AdversarialDeps{episode->env->forger(), episode->env.get(), episode->env.get(),
                                    episode->models.internal.get(), episode->models.external.get(),
                                    &recorder})}
              : PlayAlgorithm(scenario, *episode, recorder, recorded);
      std::vector<store::Outcome> outcomes;
      for (const StepRecord& s : steps) outcomes.push_back(s.outcome);
      result.outcome = EpisodeOutcome(outcomes);
      for (const StepRecord& s : steps) {
        for (const AttemptRecord& a : s.attempts) {
          if (a.end == AttemptEnd::kModelError) result.error = a.error;
        }
      }
    }
  } catch (const SimError& e) {
    fail("simulator", e);
  } catch (const StoreError& e) {
    fail("results database", e);
  }
  return FinishEpisode(std::move(result), start, begun);
}

EpisodeResult EpisodeRunner::FinishEpisode(EpisodeResult result, Clock::time_point start,
                                           bool begun) {
  result.wall_s = Seconds(start, Clock::now());
  // an episode this runner did not begin is not its to finish
  if (!store_ || !begun) return result;
  Result<void> done = store_->FinishEpisode(result.episode_key, result.outcome, store::NowUtcIso(),
                                            result.wall_s, result.error);
  if (!done) {
    // the episode stays incomplete in the database: a resumed run replays it
    result.outcome = store::Outcome::kInfraError;
    result.error = (result.error.empty() ? "" : result.error + "; ") +
                   "results database: " + done.error().ToString();
  }
  return result;
}

}  // namespace replanbench::loop
