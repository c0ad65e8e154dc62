// The episode runner: plays one scenario per episode through Algorithm 1 (algorithm.h), or the
// isolated adversarial check (adversarial.h), against an Environment with model clients, and
// writes every call, verdict, image and judge result into the results database, one
// transaction per step. RunScenarios adds resume (resume.h). Sources: episode_runner.cc plays,
// recorder.cc turns records into rows, adversarial.cc, run_record.cc opens a run directory.
//
// Threads: Run keeps all per-episode state in per-episode objects (environment, models,
// context, call log), so it may be called from several threads when the factories' Make is
// thread-safe (the Store locks itself). Errors: an InputError (a scenario that cannot be
// played) propagates before anything is written; a SimError or StoreError in an episode ends
// that episode as InfraError.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/options.h"
#include "replanbench/loop/resume.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/store/records.h"
#include "replanbench/store/store.h"

namespace replanbench::loop {

// Model calls of one episode, keyed by (step, attempt), in call order. The model adapters add
// to it; the runner takes each attempt's calls when it records the attempt.
class CallLog {
 public:
  void Add(int step, int attempt, store::ModelCallRecord call);
  std::vector<store::ModelCallRecord> Take(int step, int attempt);

 private:
  std::map<std::pair<int, int>, std::vector<store::ModelCallRecord>> calls_;
};

// What the model adapters of one episode may use.
struct EpisodeModelContext {
  const Scenario* scenario = nullptr;
  // The environment's capabilities a model may read (environment.h): the prompts' facts, the
  // judges (the Oracle's verdict truth) and the Oracle's other facts; `prompt` and `oracle` are
  // null where the environment does not offer them.
  const PromptFacts* prompt = nullptr;
  const GroundTruth* truth = nullptr;
  const OracleFacts* oracle = nullptr;
  CallLog* calls = nullptr;
  const LoopOptions* options = nullptr;
  std::uint64_t episode_seed = 0;  // model sampling seeds derive from it per step and role
  // The candidate order shown in prompts (ids of O; shuffled per seed with the option).
  std::vector<std::string> prompt_order;
};

// The three models of one episode.
struct EpisodeModels {
  std::unique_ptr<Selector> selector;
  std::unique_ptr<InternalChecker> internal;
  std::unique_ptr<ExternalChecker> external;
};

class ModelFactory {
 public:
  virtual ~ModelFactory() = default;
  // The context outlives the models.
  virtual EpisodeModels Make(const EpisodeModelContext& context) = 0;
  virtual std::string Name() const = 0;  // the --vlm argument, e.g. "synthetic:o4-mini"
  virtual bool Synthetic() const = 0;    // results are labelled synthetic
  // Prompt template name -> SHA-256, for provenance.
  virtual std::map<std::string, std::string> PromptHashes() const = 0;
  virtual nlohmann::json Describe() const = 0;  // the model configuration, echoed
};

struct RunConfig {
  LoopOptions loop;
  std::string scenario_set = "scenarios";  // folder name of the scenarios (table1, table3, ...)
  std::uint64_t seed = 0;                  // run seed
  std::string variant = "paper";           // loop-option variant name
  int trial = 0;                           // repetition index written into episode keys
  // Input hashes every episode records beside its scenario's and the prompts' (resume.h):
  // VlmInputs and EnvironmentInputs of the run.
  InputHashes inputs;
};

// One printed line per attempt (the CLI's progress output).
struct AttemptLine {
  std::string scenario_id;
  int step = 0;     // 1-based
  int attempt = 0;  // 1-based
  std::string instruction;
  std::string choice;    // "4, 7, 9" / "driver_4" / "(unparsable)"
  std::string internal;  // store::InternalVerdictName
  std::string external;  // store::ExternalVerdictName
  std::string judge;     // "ok" / "fail" / "-" (not executed)
};

struct EpisodeResult {
  std::string episode_key;
  std::string scenario_id;
  store::Outcome outcome = store::Outcome::kSuccess;
  bool skipped = false;                      // completed in an earlier, resumed run
  int steps = 0;                             // judged steps
  int steps_success = 0;                     // Algorithm 1 Success and the judge agrees
  std::map<std::string, int> step_outcomes;  // OutcomeName -> count
  int attempts = 0;
  int model_calls = 0;    // calls made by this run (not those of resumed steps)
  int resumed_steps = 0;  // steps rebuilt from the database without model calls
  double wall_s = 0;
  std::string error;  // an infrastructure error that ended the episode
};

class EpisodeRunner {
 public:
  // The factories and the store outlive the runner; `store` may be null (nothing recorded).
  EpisodeRunner(RunConfig config, const EnvironmentFactory& environments, ModelFactory& models,
                store::Store* store);

  void set_printer(std::function<void(const AttemptLine&)> printer) {
    printer_ = std::move(printer);
  }

  // Plays one scenario (Algorithm 1, or an isolated adversarial check) and records it. An
  // InputError (the scenario cannot be played, a bad configuration) propagates before anything
  // is written. A SimError anywhere in the episode (making the world, the grasp funnel,
  // execution, forged inputs, judges, captures) or a failed store write (StoreError) ends this
  // episode as InfraError, with "simulator: ..." or "results database: ..." in `error`, and Run
  // returns normally, so the other episodes keep running: a world that could not be made records
  // every step as InfraError; an episode whose FinishEpisode write failed stays incomplete in
  // the database (a resumed run replays it); one whose BeginEpisode write failed is not touched.
  //
  // `continued`: the episode's row exists (running) and holds these finished steps
  // (store::Store::ReadSteps after ReopenEpisode). They are rebuilt, not paid again: Algorithm 1
  // replays them with the recorded answers (ReplayModels, no model call) against a fresh
  // environment that re-executes the recorded selections, so the simulator state, the context
  // and the seeds are the uninterrupted run's; the first unfinished step is then played live.
  // A replayed step that does not reproduce its record is reported on stderr with the reason,
  // and the episode is played live from that step.
  EpisodeResult Run(const Scenario& scenario,
                    std::optional<std::vector<store::StepRecord>> continued = std::nullopt);
  // Plays `recorded` (an episode's finished steps) again as a continued Run does, without
  // playing on from a step that does not reproduce its record: that is the error
  // (ErrorCode::kInvalid, "step N: what differs"). For a runner without a store.
  Result<EpisodeResult> Replay(const Scenario& scenario,
                               const std::vector<store::StepRecord>& recorded);

  store::ConfigRecord ConfigRow() const;
  store::EpisodeRecord EpisodeRow(const Scenario& scenario) const;
  // The episode's derived seed.
  std::uint64_t EpisodeSeed(const Scenario& scenario) const;
  const RunConfig& config() const { return config_; }

 private:
  // What both episode kinds set up the same way: the environment, O in prompt order, the call
  // log and the models. Heap-held: the models point into it.
  struct Episode;
  // Makes the environment, O in prompt order and the models into `episode`.
  void Prepare(const Scenario& scenario, std::uint64_t seed, Episode* episode);
  // One try of Run: ReplayDiverged when a recorded step is not reproduced.
  EpisodeResult Play(const Scenario& scenario, bool continued,
                     const std::vector<store::StepRecord>& recorded);
  // Play, with that divergence returned instead of thrown (the one place it is caught).
  tl::expected<EpisodeResult, ReplayDiverged> TryPlay(
      const Scenario& scenario, bool continued, const std::vector<store::StepRecord>& recorded);
  // Algorithm 1 over the episode, reported to `listener`, the `recorded` steps answered from
  // the database; returns its steps.
  std::vector<StepRecord> PlayAlgorithm(const Scenario& scenario, Episode& episode,
                                        EpisodeListener& listener,
                                        const std::vector<store::StepRecord>& recorded);
  // The one tail of every episode: the wall time and, for an episode this runner began (or
  // continues), the store's FinishEpisode (a failed write makes the result an InfraError).
  EpisodeResult FinishEpisode(EpisodeResult result, std::chrono::steady_clock::time_point start,
                              bool begun);

  RunConfig config_;
  const EnvironmentFactory& environments_;
  ModelFactory& models_;
  std::mutex models_mutex_;
  store::Store* store_;
  std::function<void(const AttemptLine&)> printer_;
};

// --- the run record and resume (run_record.cc) ---

// The run's provenance (git revision, libraries, compiler, host, run seed, prompt hashes, every
// loop option, the environment backend) and configuration echo, and the runs row built from
// them. The run id is deterministic ("<set>-<vlm>-<corrections>-s<seed>"), so a resumed run
// equals an uninterrupted one.
nlohmann::json RunProvenance(const RunConfig& config, const ModelFactory& models,
                             const EnvironmentFactory& environments);
nlohmann::json RunConfiguration(const RunConfig& config, const ModelFactory& models,
                                const EnvironmentFactory& environments);
store::RunRecord MakeRunRecord(const RunConfig& config, const ModelFactory& models,
                               const EnvironmentFactory& environments);

struct RunSummary {
  std::vector<EpisodeResult> episodes;
  int discarded = 0;         // incomplete episodes without a finished step, played afresh
  int continued = 0;         // incomplete episodes continued from their first open step
  int retried = 0;           // of those, episodes that had ended in an infrastructure error
  int replayed_changed = 0;  // complete episodes replayed because their inputs changed
  int skipped = 0;
  double wall_s = 0;
};

// The run directory's database for `wanted`: created; or, with `resume` and an existing
// database, opened (the writer's lock taken: a second writer is refused), checked to hold the
// same configuration (an InputError otherwise: a resumed run must equal an uninterrupted one),
// and `episodes` (the rows the run will play, with their input hashes) compared with what it
// holds (PlanResume: changed inputs are refused unless `replay_changed`; incomplete episodes
// are reopened for a step-level resume).
struct OpenedRun {
  store::Store db;
  ResumePlan plan;
  // The plan's counts (discarded, continued, retried, replayed_changed) into `summary`.
  void CountInto(RunSummary* summary) const;
};
// The keys in which two runs' configuration JSON texts differ, each with both values (cut to 60
// characters), at most five and a count of the rest: "vlm (recorded \"a\", now \"b\")".
std::string ConfigurationDifference(const std::string& recorded, const std::string& now);
OpenedRun OpenRunStore(const std::filesystem::path& out, const store::RunRecord& wanted,
                       bool resume, const std::vector<store::EpisodeRecord>& episodes = {},
                       bool replay_changed = false);

// Plays `scenarios` into the run directory `out` (created, or opened with `resume`). With
// resume, complete episodes are skipped, incomplete ones continued from their first unfinished
// step (Run's `continued`), and changed inputs refused unless `replay_changed` (OpenRunStore).
// Without resume an existing database is an InputError.
RunSummary RunScenarios(const std::vector<Scenario>& scenarios, const RunConfig& config,
                        const EnvironmentFactory& environments, ModelFactory& models,
                        const std::filesystem::path& out, bool resume,
                        std::function<void(const AttemptLine&)> printer = {},
                        bool replay_changed = false);

}  // namespace replanbench::loop
