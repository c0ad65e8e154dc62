// Metrics computed from a results database only (definitions in docs/ARCHITECTURE.md, report):
// Task Success (Success and the judge agrees; unreached steps fail), strict Selection Success
// over reached steps, infrastructure errors out of both denominators, checker confusion against
// ground truth, clustered Wilson intervals, paired tests; every metric under
// Rescore(run, kEpisodeEnds) unless a table says otherwise.
// Threads: pure functions of a RunData; LoadRun reads through store::ReadRun.
// Errors: a database whose rows do not parse is a StoreError naming the file, table and column.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "replanbench/report/stats.h"
#include "replanbench/store/reader.h"
#include "replanbench/store/records.h"
#include "replanbench/store/store.h"

namespace replanbench::report {

// The store's typed rows (store/reader.h), as the report reads them.
using CallRow = store::ModelCallRecord;
using AttemptRow = store::AttemptRecord;

// One instruction of an episode: its recorded step, or a NotReached placeholder for an
// instruction the episode never reached (no row; category and instruction are taken from the
// same scenario's step in another episode when one recorded it).
struct StepRow : store::StepRecord {
  StepRow() { outcome = store::Outcome::kNotReached; }
  explicit StepRow(store::StepRecord recorded_step)
      : store::StepRecord(std::move(recorded_step)), recorded(true) {}
  bool recorded = false;  // false: no row (the episode ended first); outcome is NotReached
};

struct ConfigRow {
  std::string key, vlm_config, scenario_set, variant;
  store::CorrectionMode corrections = store::CorrectionMode::kFull;
  std::int64_t seed = 0;
  bool synthetic = false;
  bool continues_after_failure = false;  // its loop options say after_failure = "continue"
  std::string before_image = "replace";  // its loop options' before_image
  int max_external_failures = 3;         // its loop options' max_external_failures
};

struct EpisodeRow {
  std::string key, config_key, scenario_id, scenario_file, task, arm, error;
  int trial = 0, num_steps = 0;
  std::int64_t seed = 0;
  store::Outcome outcome = store::Outcome::kSuccess;
  double wall_s = 0;
  std::vector<StepRow> steps;  // 1..max(num_steps, recorded), gaps filled as NotReached

  // Steps that count (infrastructure failures left out), with their success flags.
  bool InfraStep(const StepRow& s) const;
};

struct RunData {
  std::filesystem::path dir;
  std::vector<store::RunRecord> runs;
  std::map<std::string, ConfigRow> configs;
  std::vector<EpisodeRow> episodes;  // complete episodes, ordered by key
  int incomplete_episodes = 0;       // status 'running' or 'failed': left out of every metric
  std::vector<store::EpisodeStatus> statuses;  // every episode row (completeness.h)
  store::Pricing pricing;                      // runs[0].config_json.pricing, typed
};

// Reads the run through store::ReadRun (complete episodes only) and fills the unreached steps.
RunData LoadRun(store::Store& store);

// How the steps after a failed step are scored: the paper does not say.
enum class Scoring {
  // The paper layout's default: the episode ends at its first step that did not end in Success
  // (Algorithm 1 returns); the later steps are NotReached and count as failed.
  kEpisodeEnds,
  // The episode goes on with the next instruction. Only cells run with loop.after_failure =
  // "continue" can be scored so: an end_episode cell never played its later steps.
  kEpisodeContinues,
};
const char* ScoringName(Scoring s);  // "episode_ends", "episode_continues"

// The run under `scoring`. kEpisodeEnds cuts the episodes of continue cells after their first
// step that did not end in Success (the later steps become NotReached placeholders, and the
// episode takes that step's outcome); end_episode cells are unchanged. kEpisodeContinues keeps
// the episodes of continue cells only.
RunData Rescore(const RunData& run, Scoring scoring);

bool StepTaskSuccess(const StepRow& s);
bool StepSelectionSuccess(const StepRow& s);

// A grid cell without its seed (seeds add trials).
struct CellKey {
  std::string vlm_config, scenario_set, variant;
  store::CorrectionMode corrections = store::CorrectionMode::kFull;
  auto Tie() const { return std::tie(vlm_config, scenario_set, variant, corrections); }
  bool operator<(const CellKey& o) const { return Tie() < o.Tie(); }
  bool operator==(const CellKey& o) const { return Tie() == o.Tie(); }
};

struct Confusion {
  int tp = 0;  // correct action accepted
  int fn = 0;  // correct action rejected (false negative)
  int fp = 0;  // faulty action accepted (false positive)
  int tn = 0;  // faulty action rejected (detected)
  int Total() const { return tp + fn + fp + tn; }
  void Add(bool truth_ok, bool accepted);
};

struct CellMetrics {
  CellKey key;
  bool synthetic = false;
  int episodes = 0;
  ClusteredProportion task;                // over counted steps
  ClusteredProportion selection;           // over reached counted steps
  std::map<store::Outcome, int> outcomes;  // every step, NotReached and InfraError included
  int infra_steps = 0;                     // left out of the denominators
  double attempts_per_step = 0;            // over recorded, counted steps
  std::map<int, int> attempts_histogram;   // attempts -> steps
  Confusion internal, external;
  std::map<int, Confusion> internal_by_turn, external_by_turn;  // step_index 1..
  double selection_latency_mean_s = 0;  // mean latency of the selection calls
  bool selection_latency_modelled = false;
  int selection_calls = 0;
};

std::vector<CellMetrics> ComputeCellMetrics(const RunData& run);

struct LatencyRow {
  std::string vlm_config, role;
  bool modelled = false;
  bool synthetic = false;
  int calls = 0;
  double mean_s = 0, median_s = 0, p90_s = 0, sd_s = 0;
};
// Per VLM configuration, role and kind (measured / modelled); `scenario_set` empty = all sets.
std::vector<LatencyRow> ComputeLatency(const RunData& run, const std::string& scenario_set = "");

struct TokenRow {
  std::string vlm_config, role, model_id;
  bool synthetic = false;
  int calls = 0;
  std::int64_t prompt = 0, completion = 0, reasoning = 0;
  std::optional<double> cost_usd;  // only when the run's pricing names the model
};
std::vector<TokenRow> ComputeTokens(const RunData& run);

struct PairedTest {
  std::string vlm_config, scenario_set, variant;
  store::CorrectionMode a = store::CorrectionMode::kNone, b = store::CorrectionMode::kFull;
  bool synthetic = false;
  int trials = 0;                        // trials played under both A and B (the clusters)
  int pairs = 0, both = 0, neither = 0;  // steps counted under both
  int a_only = 0, b_only = 0;            // steps only A / only B succeeded at
  double difference = 0;                 // Task Success of A minus B over the paired steps
  SignFlipResult test;                   // trial-level sign-flip test of A - B
  double p_holm = 1;                     // test.p adjusted by Holm over every returned test
};
// Task Success between every two correction configurations of the same VLM configuration,
// scenario set and variant: steps paired on (scenario, trial, seed, step), the test on the
// per-trial differences (the clusters), seeded by the names of the pair; Holm's adjustment
// runs over the whole returned family.
std::vector<PairedTest> ComputePairedTests(const RunData& run);

// Adversarial detection: per VLM configuration, for each checker, the cases (steps of category
// adversarial_internal / adversarial_external) and how many the checker caught on the first
// faulty attempt it saw.
struct DetectionRow {
  std::string vlm_config;
  bool synthetic = false;
  ClusteredProportion internal, external;
};
std::vector<DetectionRow> ComputeDetection(const RunData& run);

// The selection calls of one VLM configuration in one scenario set, each model draw counted
// once: calls with the same model and request hash are one draw (a step's first selection
// call is the same request, and so the same draw, in every correction configuration); a call
// without a request hash is its own draw. modelled: every call's latency is a synthetic
// model's modelled time (an input, not a measurement).
struct SelectionDraws {
  int calls = 0;  // ok selection calls
  int draws = 0;  // distinct draws among them
  bool modelled = false;
  double mean_s = 0, sd_s = 0;  // over the draws (sd: n - 1)
};
SelectionDraws ComputeSelectionDraws(const RunData& run, const std::string& vlm_config,
                                     const std::string& scenario_set);

// The paper's name of a VLM configuration's column ("o4-mini", "5.4-mini (medium)",
// "5.4-mini (none)") or "" when it maps to none. Matches on the name without "synthetic:"; a
// sweep point ("synthetic:o4-mini{fn_logit_base=-1.5}", sweep.h) maps to none.
std::string PaperColumn(const std::string& vlm_config);

}  // namespace replanbench::report
