// Schema version 3 of run.sqlite. docs/results-schema.md documents every column; keep the two
// in step (tests/store/store_test.cc checks that every column is documented).
#include <string>

#include "replanbench/store/store.h"

namespace replanbench::store {

namespace {

constexpr const char* kRunsTable = R"sql(
CREATE TABLE runs (
  run_id TEXT PRIMARY KEY,
  created_utc TEXT NOT NULL,
  git_revision TEXT NOT NULL,
  grid_hash TEXT NOT NULL,
  shard_index INTEGER NOT NULL CHECK (shard_index >= 0),
  shard_count INTEGER NOT NULL CHECK (shard_count >= 1),
  provenance_json TEXT NOT NULL CHECK (json_valid(provenance_json)),
  config_json TEXT NOT NULL CHECK (json_valid(config_json))
) STRICT;
)sql";

constexpr const char* kConfigsTable = R"sql(
CREATE TABLE configs (
  config_key TEXT PRIMARY KEY,
  vlm_config TEXT NOT NULL,
  corrections TEXT NOT NULL CHECK (corrections IN ('none', 'internal', 'external', 'full')),
  scenario_set TEXT NOT NULL,
  seed INTEGER NOT NULL,
  variant TEXT NOT NULL,
  synthetic INTEGER NOT NULL CHECK (synthetic IN (0, 1)),
  options_json TEXT NOT NULL CHECK (json_valid(options_json))
) STRICT;
)sql";

constexpr const char* kEpisodesTable = R"sql(
CREATE TABLE episodes (
  episode_key TEXT PRIMARY KEY,
  run_id TEXT NOT NULL REFERENCES runs (run_id),
  config_key TEXT NOT NULL REFERENCES configs (config_key),
  scenario_id TEXT NOT NULL,
  scenario_file TEXT NOT NULL,
  trial INTEGER NOT NULL,
  task TEXT NOT NULL,
  arm TEXT NOT NULL,
  num_steps INTEGER NOT NULL CHECK (num_steps >= 0),
  seed INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('running', 'complete', 'failed')),
  outcome TEXT CHECK (outcome IS NULL OR outcome IN
      ('Success', 'SelectionFailure', 'ExecutionFailure', 'InfraError', 'NotReached',
       'Unexecutable')),
  error TEXT NOT NULL,
  started_utc TEXT NOT NULL,
  finished_utc TEXT,
  wall_s REAL,
  UNIQUE (config_key, scenario_id, trial)
) STRICT;
)sql";

constexpr const char* kStepsTable = R"sql(
CREATE TABLE steps (
  episode_key TEXT NOT NULL REFERENCES episodes (episode_key) ON DELETE CASCADE,
  step_index INTEGER NOT NULL CHECK (step_index >= 1),
  instruction TEXT NOT NULL,
  category TEXT NOT NULL,
  expectation_json TEXT NOT NULL CHECK (json_valid(expectation_json)),
  outcome TEXT NOT NULL CHECK (outcome IN
      ('Success', 'SelectionFailure', 'ExecutionFailure', 'InfraError', 'NotReached',
       'Unexecutable')),
  n_attempts INTEGER NOT NULL,
  internal_rejections INTEGER NOT NULL,
  external_rejections INTEGER NOT NULL,
  final_selection_json TEXT NOT NULL CHECK (json_valid(final_selection_json)),
  judge_task_success INTEGER CHECK (judge_task_success IN (0, 1)),
  judge_selection_valid INTEGER CHECK (judge_selection_valid IN (0, 1)),
  funnel_sampled INTEGER,
  funnel_collision_free INTEGER,
  funnel_reachable INTEGER,
  funnel_plannable INTEGER,
  valid_candidates INTEGER,
  context_json TEXT NOT NULL CHECK (json_valid(context_json)),
  error TEXT NOT NULL,
  started_utc TEXT NOT NULL,
  finished_utc TEXT NOT NULL,
  wall_s REAL NOT NULL,
  PRIMARY KEY (episode_key, step_index)
) STRICT;
)sql";

constexpr const char* kImagesTable = R"sql(
CREATE TABLE images (
  sha256 TEXT PRIMARY KEY,
  width INTEGER NOT NULL,
  height INTEGER NOT NULL,
  kind TEXT NOT NULL
) STRICT;
)sql";

constexpr const char* kAttemptsTable = R"sql(
CREATE TABLE attempts (
  episode_key TEXT NOT NULL,
  step_index INTEGER NOT NULL,
  attempt_index INTEGER NOT NULL CHECK (attempt_index >= 1),
  selection_json TEXT NOT NULL CHECK (json_valid(selection_json)),
  selection_reason TEXT NOT NULL,
  format_valid INTEGER NOT NULL CHECK (format_valid IN (0, 1)),
  internal_verdict TEXT NOT NULL CHECK (internal_verdict IN
      ('not_run', 'accept', 'reject_format', 'reject', 'error')),
  internal_reason TEXT NOT NULL,
  executed INTEGER NOT NULL CHECK (executed IN (0, 1)),
  execution_ok INTEGER CHECK (execution_ok IN (0, 1)),
  external_verdict TEXT NOT NULL CHECK (external_verdict IN ('not_run', 'yes', 'no', 'error')),
  external_reason TEXT NOT NULL,
  judge_task_success INTEGER CHECK (judge_task_success IN (0, 1)),
  judge_selection_valid INTEGER CHECK (judge_selection_valid IN (0, 1)),
  judge_detail_json TEXT NOT NULL CHECK (judge_detail_json = '' OR json_valid(judge_detail_json)),
  truth_selection_consistent INTEGER CHECK (truth_selection_consistent IN (0, 1)),
  truth_execution_succeeded INTEGER CHECK (truth_execution_succeeded IN (0, 1)),
  before_image TEXT REFERENCES images (sha256),
  after_image TEXT REFERENCES images (sha256),
  initial_image TEXT REFERENCES images (sha256),
  error TEXT NOT NULL,
  physics_warnings_json TEXT NOT NULL CHECK (json_valid(physics_warnings_json)),
  failure_kind TEXT NOT NULL CHECK (failure_kind IN
      ('', 'no_hold', 'drop', 'collision', 'ik', 'no_plan', 'wrong_candidate', 'off_target',
       'other')),
  PRIMARY KEY (episode_key, step_index, attempt_index),
  FOREIGN KEY (episode_key, step_index) REFERENCES steps (episode_key, step_index)
      ON DELETE CASCADE
) STRICT;
)sql";

constexpr const char* kModelCallsTable = R"sql(
CREATE TABLE model_calls (
  episode_key TEXT NOT NULL,
  step_index INTEGER NOT NULL,
  attempt_index INTEGER NOT NULL,
  call_index INTEGER NOT NULL CHECK (call_index >= 0),
  role TEXT NOT NULL CHECK (role IN ('selection', 'internal', 'external')),
  backend TEXT NOT NULL,
  model_id TEXT NOT NULL,
  request_hash TEXT NOT NULL,
  prompt_template_hash TEXT NOT NULL,
  latency_s REAL NOT NULL,
  latency_modelled INTEGER NOT NULL CHECK (latency_modelled IN (0, 1)),
  prompt_tokens INTEGER,
  completion_tokens INTEGER,
  reasoning_tokens INTEGER,
  raw_answer TEXT NOT NULL,
  parsed_json TEXT NOT NULL CHECK (parsed_json = '' OR json_valid(parsed_json)),
  outcome_class TEXT NOT NULL,
  error TEXT NOT NULL,
  http_attempts INTEGER NOT NULL,
  evidence_json TEXT NOT NULL CHECK (evidence_json = '' OR json_valid(evidence_json)),
  PRIMARY KEY (episode_key, step_index, attempt_index, call_index),
  FOREIGN KEY (episode_key, step_index, attempt_index)
      REFERENCES attempts (episode_key, step_index, attempt_index) ON DELETE CASCADE
) STRICT;
)sql";

constexpr const char* kEpisodeInputsTable = R"sql(
CREATE TABLE episode_inputs (
  episode_key TEXT NOT NULL REFERENCES episodes (episode_key) ON DELETE CASCADE,
  input TEXT NOT NULL,
  sha256 TEXT NOT NULL,
  PRIMARY KEY (episode_key, input)
) STRICT;
)sql";

constexpr const char* kIndexes = R"sql(
CREATE INDEX episodes_by_config ON episodes (config_key, status);
CREATE INDEX calls_by_role ON model_calls (role);
)sql";

}  // namespace

const char* SchemaSql() {
  static const std::string sql = [] {
    std::string all;
    for (const char* part : {kRunsTable, kConfigsTable, kEpisodesTable, kStepsTable, kImagesTable,
                             kAttemptsTable, kModelCallsTable, kEpisodeInputsTable, kIndexes}) {
      all += part;
      all += "\n";
    }
    return all;
  }();
  return sql.c_str();
}

}  // namespace replanbench::store
