// Plain records that the episode runner fills and the store writes, one row each in run.sqlite
// (docs/results-schema.md). Keys are text of natural fields: config "<vlm>|<corrections>|<set>|
// <seed>|<variant>", episode "<config>/<scenario_id>#<trial>", then step, attempt and call
// indices. Units: seconds, tokens as the API reports them, ISO 8601 UTC text; an unknown
// tri-state is std::nullopt (NULL). Plain values: not synchronised; no errors.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/common/failure_kind.h"

namespace replanbench::store {

// The four correction configurations of Table 3.
enum class CorrectionMode {
  kNone,      // "w/o Both (Baseline)"
  kInternal,  // "w/o External": internal correction only
  kExternal,  // "w/o Internal": external correction only
  kFull,      // "Full (Internal + External)"
};
// "none", "internal", "external", "full".
const char* CorrectionModeName(CorrectionMode mode);
std::optional<CorrectionMode> ParseCorrectionMode(std::string_view name);
// The mode named `name`; an InputError "WHERE: expected one of "none", ... found ..." otherwise.
CorrectionMode ParseCorrectionModeOrThrow(std::string_view name, std::string_view where);

// Outcome of a step or an episode. kInfraError (transport failure, timeout, HTTP error after
// retries, a planner crash, a simulator error) is kept apart from the task failures; the report
// never counts it as a model failure and leaves it out of the denominators. An unparsable or
// malformed model answer is the model's failure, not infrastructure: it is a format rejection
// (internal correction on) or kUnexecutable (off). kNotReached marks a step after the episode
// ended (Algorithm 1 returns on a failure); kUnexecutable an unexecutable selection (invalid
// format, unknown id) with internal correction off under the fail-the-step option. Both count
// as task failures.
enum class Outcome {
  kSuccess,
  kSelectionFailure,
  kExecutionFailure,
  kInfraError,
  kNotReached,
  kUnexecutable,
};
// "Success", "SelectionFailure", "ExecutionFailure", "InfraError", "NotReached", "Unexecutable".
const char* OutcomeName(Outcome outcome);
std::optional<Outcome> ParseOutcome(std::string_view name);

// The Internal Correction Model's result on one attempt.
enum class InternalVerdict {
  kNotRun,             // internal correction off (or the attempt never reached it)
  kAccept,             // format valid and the consistency model said YES
  kRejectFormat,       // format validation failed (ids not inside O): no model call needed
  kRejectConsistency,  // the consistency model said NO
  kError,              // the model call failed (infrastructure)
};
// "not_run", "accept", "reject_format", "reject", "error".
const char* InternalVerdictName(InternalVerdict v);
std::optional<InternalVerdict> ParseInternalVerdict(std::string_view name);

// The External Correction Model's result on one attempt.
enum class ExternalVerdict { kNotRun, kYes, kNo, kError };
// "not_run", "yes", "no", "error".
const char* ExternalVerdictName(ExternalVerdict v);
std::optional<ExternalVerdict> ParseExternalVerdict(std::string_view name);

// Current time as ISO 8601 UTC with milliseconds.
std::string NowUtcIso();

// One run (one row of `runs`). A run is a directory holding run.sqlite and images/.
struct RunRecord {
  std::string run_id;        // unique text id, e.g. "20261215T013400Z-paper"
  std::string created_utc;   // ISO 8601 UTC
  std::string git_revision;  // Provenance::git_revision ("...-dirty" when the tree changed)
  std::string grid_hash;     // SHA-256 of the canonical grid/configuration; shards share it
  int shard_index = 0;       // this database's shard of the grid, 0-based
  int shard_count = 1;
  // JSON object (text): git revision, library versions, compiler, host, build type, thread
  // count, run seed, prompt template hashes, loop options and the choices where the paper is
  // loose. ProvenanceJson() in store.h builds the common part.
  std::string provenance_json = "{}";
  // JSON object (text): the configuration echo (grid, VLM configurations, loop options). An
  // optional "pricing" object {"<model_id>": {"input_usd_per_mtok": x, "output_usd_per_mtok":
  // y}} lets the report compute cost; without it cost is omitted.
  std::string config_json = "{}";
};

// One grid cell: the configuration an episode ran under (one row of `configs`).
struct ConfigRecord {
  std::string vlm_config;  // VLM configuration name, e.g. "synthetic:o4-mini", "o4-mini"
  CorrectionMode corrections = CorrectionMode::kFull;
  std::string scenario_set;  // "table1", "table3", "adversarial" (folder name under scenarios/)
  std::uint64_t seed = 0;    // run seed of this cell
  std::string variant = "paper";  // name of the loop-option variant (ablations beyond the paper)
  bool synthetic = false;  // the models are synthetic profiles: results are labelled synthetic
  std::string options_json = "{}";  // JSON object: the loop options of this cell, echoed

  // "<vlm_config>|<corrections>|<scenario_set>|<seed>|<variant>".
  std::string Key() const;
};

// One episode: a scenario played once under a configuration (one row of `episodes`).
struct EpisodeRecord {
  ConfigRecord config;
  std::string scenario_id;    // e.g. "table3/trial_07" (unique within the scenario set)
  std::string scenario_file;  // path of the scenario file, relative to the source root
  int trial = 0;              // repetition index of this scenario (0 when run once)
  std::string task;           // "fixation" | "tools"
  std::string arm;            // acting arm "left" | "right" ("" when not applicable)
  int num_steps = 0;          // instructions in the scenario; unrecorded ones are NotReached
  std::uint64_t seed = 0;     // the episode's derived seed
  std::string started_utc;    // ISO 8601 UTC
  // Content hashes of the files the episode's results depend on, input name -> SHA-256 (rows
  // of `episode_inputs`): "scenario:<file>", "prompt:<template>", "profile:<name>",
  // "model:<file>". A resume compares them with the current files.
  std::map<std::string, std::string> inputs;

  // "<config key>/<scenario_id>#<trial>". The statistics cluster steps by this key (trial).
  std::string Key() const;
};

// Candidate-generation funnel of a step (grasp task). std::nullopt where not applicable
// (tool task) or not measured.
struct FunnelCounts {
  std::optional<int> sampled;         // grasps sampled
  std::optional<int> collision_free;  // after the collision filter
  std::optional<int> reachable;       // with an IK solution
  std::optional<int> plannable;       // with a feasible plan: the candidate set O
};

// A content-addressed PNG under <run>/images/<sha256>.png (Store::PutImage makes one).
struct ImageRef {
  std::string sha256;  // SHA-256 of the picture's size and pixels (Store::PutImage), hex
  int width = 0;       // pixels
  int height = 0;
  std::string kind;  // "before" | "after" | "initial" | "diagnostic" (first use)
};

// One model call (one row of `model_calls`).
struct ModelCallRecord {
  int call_index = 0;                // order within its attempt, 0-based
  std::string role;                  // "selection" | "internal" | "external"
  std::string backend;               // "openai" | "synthetic" | "replay" | "scripted" | ...
  std::string model_id;              // e.g. "o4-mini", "synthetic:o4-mini"
  std::string request_hash;          // SHA-256 of the canonical request (cassette key)
  std::string prompt_template_hash;  // SHA-256 of the prompt template file
  double latency_s = 0;              // seconds: measured wall time, or modelled (see below)
  bool latency_modelled = false;     // true when latency_s is a synthetic model's modelled time
  std::optional<std::int64_t> prompt_tokens;      // as the API reports them
  std::optional<std::int64_t> completion_tokens;  // includes reasoning tokens (OpenAI usage)
  std::optional<std::int64_t> reasoning_tokens;
  std::string raw_answer;            // the model's text as received
  std::string parsed_json;           // the parsed answer as JSON text; "" when unparsable
  std::string outcome_class = "ok";  // "ok" or ErrorCodeName() of the failure ("parse", ...)
  std::string error;                 // error message when outcome_class != "ok"
  int http_attempts = 0;  // HTTP requests made (retries included); 0 for offline backends
  // External calls: the image evidence the harness measured (common/image_evidence.h,
  // EvidenceJson); "" for the other roles.
  std::string evidence_json;
};

// One pass of Algorithm 1's inner loop: select, check, execute, verify (one row of `attempts`).
struct AttemptRecord {
  int attempt_index = 1;               // 1-based within the step
  std::vector<std::string> selection;  // selected ids in the model's order (grasp ids / tool)
  std::string selection_reason;        // the selection model's stated reason
  bool format_valid = false;           // ids parse and lie inside the candidate set O
  InternalVerdict internal_verdict = InternalVerdict::kNotRun;
  std::string internal_reason;       // e_logic when rejected
  bool executed = false;             // the top candidate was executed in the simulator
  std::optional<bool> execution_ok;  // the skill reported a completed motion (when executed)
  FailureKind failure_kind = FailureKind::kNone;  // why the execution failed (attempts column)
  ExternalVerdict external_verdict = ExternalVerdict::kNotRun;
  std::string external_reason;  // e_phys when NO
  // The judge (simulator ground truth, never a model) on this attempt.
  std::optional<bool> judge_task_success;     // the state after execution fulfils the instruction
  std::optional<bool> judge_selection_valid;  // every selected candidate is valid for it
  std::string judge_detail_json;              // free-form JSON text (displacements, tool sizes)
  // Ground truth the checkers are scored against (confusion matrices).
  std::optional<bool> truth_selection_consistent;  // what the internal checker should say
  std::optional<bool> truth_execution_succeeded;   // what the external checker should say
  std::optional<ImageRef> before_image;            // x_t shown to the models
  std::optional<ImageRef> after_image;             // x_new after execution
  std::optional<ImageRef> initial_image;  // the step's initial image, when the option keeps it
  // Pictures kept in `images` beside these without a column of their own (the second view's,
  // named by the External call's evidence_json).
  std::vector<ImageRef> extra_images;
  std::string error;  // the failed call's or the simulator's error, else empty
  // MuJoCo's warnings during the executed skills (empty when none, or nothing ran).
  std::vector<std::string> physics_warnings;
  std::vector<ModelCallRecord> calls;
};

// One instruction of an episode with everything that happened for it. The runner hands a whole
// step to Store::CommitStep, which writes it in one transaction.
struct StepRecord {
  std::string episode_key;  // EpisodeRecord::Key()
  int step_index = 1;       // 1-based instruction number (1..5 in Table 3)
  std::string instruction;  // the human instruction text
  // "position_adjustment" | "initial_selection" | "corrective_selection" |
  // "adversarial_internal" | "adversarial_external" (Table 1 and the adversarial table).
  std::string category;
  std::string expectation_json = "{}";       // ground-truth expectation from the scenario, JSON
  Outcome outcome = Outcome::kSuccess;       // Algorithm 1's result for this instruction
  int internal_rejections = 0;               // n_int at the end of the step
  int external_rejections = 0;               // n_ext at the end of the step
  std::vector<std::string> final_selection;  // the last executed selection (empty if none)
  // The judge on the step's final state (task) and final executed selection.
  std::optional<bool> judge_task_success;
  std::optional<bool> judge_selection_valid;
  FunnelCounts funnel;
  // Candidates of O (fixation) or tools that satisfy the step's instruction from its start
  // state (loop/certify.h, CountValidCandidates); unset when the step was not played.
  std::optional<int> valid_candidates;
  // The step's entries of the persistent reasoning context l_current, in order, as a JSON
  // array of {"kind": "instruction"|"target"|"logic"|"physical"|"success", "text": ...}.
  std::string context_json = "[]";
  std::string error;  // the infrastructure error when outcome == kInfraError
  std::string started_utc;
  std::string finished_utc;
  double wall_s = 0;                    // measured wall time of the step, seconds
  std::vector<AttemptRecord> attempts;  // in order; attempts.size() is the attempt count
};

}  // namespace replanbench::store
