#include "decode.h"

#include <map>
#include <nlohmann/json.hpp>

#include "replanbench/common/error.h"
#include "replanbench/common/failure_kind.h"

namespace replanbench::store::internal {

namespace {

// the columns that identify a row of each table (its primary key)
const std::vector<std::string>& KeyOf(const std::string& table) {
  static const std::map<std::string, std::vector<std::string>> kKeys = {
      {"runs", {"run_id"}},
      {"configs", {"config_key"}},
      {"episodes", {"episode_key"}},
      {"steps", {"episode_key", "step_index"}},
      {"images", {"sha256"}},
      {"attempts", {"episode_key", "step_index", "attempt_index"}},
      {"model_calls", {"episode_key", "step_index", "attempt_index", "call_index"}},
      {"episode_inputs", {"episode_key", "input"}},
  };
  static const std::vector<std::string> kNone;
  auto it = kKeys.find(table);
  return it == kKeys.end() ? kNone : it->second;
}

constexpr const char* kOutcomes =
    "an outcome (Success, SelectionFailure, ExecutionFailure, InfraError, NotReached, "
    "Unexecutable)";

}  // namespace

std::string Quoted(const std::string& text) {
  std::string out = "\"";  // appended in steps: GCC 12 warns (-Wrestrict) on "\"" + std::string
  out += text;
  out += '"';
  return out;
}

Row::Row(Statement& st, std::string file, std::string table, std::vector<std::string> key)
    : st_(st), file_(std::move(file)), table_(std::move(table)), key_(std::move(key)) {
  for (int i = 0; i < st_.ColumnCount(); ++i) index_[st_.ColumnName(i)] = i;
}

bool Row::Next() {
  const Result<bool> row = st_.Step();
  if (!row) throw StoreError(file_ + ": reading table " + table_ + ": " + row.error().message);
  return *row;
}

int Row::Col(const std::string& name) const {
  auto it = index_.find(name);
  if (it == index_.end()) {
    throw StoreError(file_ + ": table " + table_ + ": expected a column " + name +
                     ", found none (another schema?)");
  }
  return it->second;
}

void Row::Fail(const std::string& name, std::string_view expected, std::string_view found) const {
  std::string key;
  for (const std::string& k : key_) {
    auto it = index_.find(k);
    if (it == index_.end()) continue;
    key += (key.empty() ? "" : ", ") + k + "=" + st_.Text(it->second);
  }
  std::string msg = file_ + ": table " + table_;
  if (!key.empty()) msg += ", row (" + key + ")";
  msg += ", column " + name + ": expected ";
  msg += expected;
  msg += ", found ";
  msg += found;
  throw StoreError(msg);
}

std::int64_t Row::Integer(int col, const std::string& name) const {
  if (st_.Type(col) != ColumnType::kInteger) {
    Fail(name, "an integer", st_.IsNull(col) ? std::string("NULL") : Quoted(st_.Text(col)));
  }
  return st_.Int(col);
}

std::string Row::Text(const std::string& name) const { return st_.Text(Col(name)); }

std::optional<std::string> Row::OptText(const std::string& name) const {
  const int col = Col(name);
  if (st_.IsNull(col)) return std::nullopt;
  return st_.Text(col);
}

std::int64_t Row::Int(const std::string& name) const { return Integer(Col(name), name); }

int Row::Int32(const std::string& name) const { return static_cast<int>(Int(name)); }

double Row::Real(const std::string& name) const {
  const int col = Col(name);
  const ColumnType type = st_.Type(col);
  if (type != ColumnType::kReal && type != ColumnType::kInteger && type != ColumnType::kNull) {
    Fail(name, "a number", Quoted(st_.Text(col)));
  }
  return st_.Real(col);
}

bool Row::Bool(const std::string& name) const {
  const std::int64_t v = Int(name);
  if (v != 0 && v != 1) Fail(name, "0 or 1", std::to_string(v));
  return v == 1;
}

std::optional<bool> Row::OptBool(const std::string& name) const {
  if (st_.IsNull(Col(name))) return std::nullopt;
  return Bool(name);
}

std::optional<int> Row::OptInt32(const std::string& name) const {
  if (st_.IsNull(Col(name))) return std::nullopt;
  return Int32(name);
}

std::optional<std::int64_t> Row::OptInt(const std::string& name) const {
  if (st_.IsNull(Col(name))) return std::nullopt;
  return Int(name);
}

std::vector<std::string> Row::Strings(const std::string& name) const {
  const std::string text = Text(name);
  const auto j = nlohmann::json::parse(text, nullptr, false);
  std::vector<std::string> items;
  bool ok = j.is_array();
  for (const auto& item : ok ? j : nlohmann::json::array()) {
    if (!item.is_string()) ok = false;
    if (ok) items.push_back(item.get<std::string>());
  }
  if (!ok) Fail(name, "a JSON array of strings", text);
  return items;
}

Statement Select(Database& db, const std::string& table, const std::string& where) {
  Result<Statement> st = db.Prepare("SELECT * FROM " + QuoteIdentifier(table) + where);
  if (!st) {
    throw StoreError(db.path().string() + ": reading table " + table + ": " + st.error().message);
  }
  return std::move(*st);
}

Row RowsOf(Statement& st, Database& db, const std::string& table) {
  return Row(st, db.path().string(), table, KeyOf(table));
}

ImageRef DecodeImage(const Row& row) {
  ImageRef ref;
  ref.sha256 = row.Text("sha256");
  ref.width = row.Int32("width");
  ref.height = row.Int32("height");
  ref.kind = row.Text("kind");
  return ref;
}

StoredConfig DecodeConfig(const Row& row) {
  StoredConfig c;
  c.key = row.Text("config_key");
  c.record.vlm_config = row.Text("vlm_config");
  c.record.corrections = row.Enum("corrections", &ParseCorrectionMode,
                                  "a correction configuration (none|internal|external|full)");
  c.record.scenario_set = row.Text("scenario_set");
  c.record.seed = static_cast<std::uint64_t>(row.Int("seed"));
  c.record.variant = row.Text("variant");
  c.record.synthetic = row.Bool("synthetic");
  c.record.options_json = row.Text("options_json");
  return c;
}

StoredEpisode DecodeEpisode(const Row& row, const std::map<std::string, StoredConfig>& configs) {
  StoredEpisode e;
  e.key = row.Text("episode_key");
  e.config_key = row.Text("config_key");
  auto config = configs.find(e.config_key);
  if (config == configs.end()) {
    row.Fail("config_key", "the key of a configs row", Quoted(e.config_key));
  }
  e.record.config = config->second.record;
  e.record.scenario_id = row.Text("scenario_id");
  e.record.scenario_file = row.Text("scenario_file");
  e.record.trial = row.Int32("trial");
  e.record.task = row.Text("task");
  e.record.arm = row.Text("arm");
  e.record.num_steps = row.Int32("num_steps");
  e.record.seed = static_cast<std::uint64_t>(row.Int("seed"));
  e.record.started_utc = row.Text("started_utc");
  e.complete = row.Text("status") == "complete";
  if (e.complete) e.outcome = row.Enum("outcome", &ParseOutcome, kOutcomes);
  e.error = row.Text("error");
  e.finished_utc = row.Text("finished_utc");
  e.wall_s = row.Real("wall_s");
  return e;
}

StepRecord DecodeStep(const Row& row) {
  StepRecord s;
  s.episode_key = row.Text("episode_key");
  s.step_index = row.Int32("step_index");
  s.instruction = row.Text("instruction");
  s.category = row.Text("category");
  s.expectation_json = row.Text("expectation_json");
  s.outcome = row.Enum("outcome", &ParseOutcome, kOutcomes);
  s.internal_rejections = row.Int32("internal_rejections");
  s.external_rejections = row.Int32("external_rejections");
  s.final_selection = row.Strings("final_selection_json");
  s.judge_task_success = row.OptBool("judge_task_success");
  s.judge_selection_valid = row.OptBool("judge_selection_valid");
  s.funnel.sampled = row.OptInt32("funnel_sampled");
  s.funnel.collision_free = row.OptInt32("funnel_collision_free");
  s.funnel.reachable = row.OptInt32("funnel_reachable");
  s.funnel.plannable = row.OptInt32("funnel_plannable");
  s.valid_candidates = row.OptInt32("valid_candidates");
  s.context_json = row.Text("context_json");
  s.error = row.Text("error");
  s.started_utc = row.Text("started_utc");
  s.finished_utc = row.Text("finished_utc");
  s.wall_s = row.Real("wall_s");
  return s;
}

namespace {

// a sha256 column joined with the images table; NULL is no image
std::optional<ImageRef> ImageOf(const Row& row, const std::string& name, const ImageIndex& images) {
  if (!row.OptText(name)) return std::nullopt;
  const std::string sha = row.Text(name);
  auto it = images.find(sha);
  if (it == images.end()) row.Fail(name, "the sha256 of an images row", Quoted(sha));
  return it->second;
}

}  // namespace

AttemptRecord DecodeAttempt(const Row& row, const ImageIndex& images) {
  AttemptRecord a;
  a.attempt_index = row.Int32("attempt_index");
  a.selection = row.Strings("selection_json");
  a.selection_reason = row.Text("selection_reason");
  a.format_valid = row.Bool("format_valid");
  a.internal_verdict =
      row.Enum("internal_verdict", &ParseInternalVerdict,
               "an internal verdict (not_run, accept, reject_format, reject, error)");
  a.internal_reason = row.Text("internal_reason");
  a.executed = row.Bool("executed");
  a.execution_ok = row.OptBool("execution_ok");
  a.failure_kind = row.Enum("failure_kind", &ParseFailureKind,
                            "a failure kind (\"\", no_hold, drop, collision, ik, no_plan, "
                            "wrong_candidate, off_target, other)");
  a.external_verdict = row.Enum("external_verdict", &ParseExternalVerdict,
                                "an external verdict (not_run, yes, no, error)");
  a.external_reason = row.Text("external_reason");
  a.judge_task_success = row.OptBool("judge_task_success");
  a.judge_selection_valid = row.OptBool("judge_selection_valid");
  a.judge_detail_json = row.Text("judge_detail_json");
  a.truth_selection_consistent = row.OptBool("truth_selection_consistent");
  a.truth_execution_succeeded = row.OptBool("truth_execution_succeeded");
  a.before_image = ImageOf(row, "before_image", images);
  a.after_image = ImageOf(row, "after_image", images);
  a.initial_image = ImageOf(row, "initial_image", images);
  a.error = row.Text("error");
  a.physics_warnings = row.Strings("physics_warnings_json");
  return a;
}

ModelCallRecord DecodeCall(const Row& row) {
  ModelCallRecord c;
  c.call_index = row.Int32("call_index");
  c.role = row.Text("role");
  c.backend = row.Text("backend");
  c.model_id = row.Text("model_id");
  c.request_hash = row.Text("request_hash");
  c.prompt_template_hash = row.Text("prompt_template_hash");
  c.latency_s = row.Real("latency_s");
  c.latency_modelled = row.Bool("latency_modelled");
  c.prompt_tokens = row.OptInt("prompt_tokens");
  c.completion_tokens = row.OptInt("completion_tokens");
  c.reasoning_tokens = row.OptInt("reasoning_tokens");
  c.raw_answer = row.Text("raw_answer");
  c.parsed_json = row.Text("parsed_json");
  c.outcome_class = row.Text("outcome_class");
  c.error = row.Text("error");
  c.http_attempts = row.Int32("http_attempts");
  c.evidence_json = row.Text("evidence_json");
  return c;
}

}  // namespace replanbench::store::internal
