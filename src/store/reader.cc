#include "replanbench/store/reader.h"

#include <tuple>
#include <unordered_map>

namespace replanbench::store {

namespace {

template <class T>
T Need(Result<T> r, const std::string& file) {
  if (!r) throw InputError(file + ": " + r.error().message);
  return std::move(*r);
}

// The current row of a statement, its columns looked up by name.
class Row {
 public:
  Row(Statement& st, std::string file, std::string table)
      : st_(st), file_(std::move(file)), table_(std::move(table)) {
    for (int i = 0; i < st_.ColumnCount(); ++i) index_[st_.ColumnName(i)] = i;
  }

  bool Next() { return Need(st_.Step(), file_); }

  std::string Text(const std::string& name) const { return st_.Text(Col(name)); }
  std::int64_t Int(const std::string& name) const { return st_.Int(Col(name)); }
  int Int32(const std::string& name) const { return static_cast<int>(st_.Int(Col(name))); }
  double Real(const std::string& name) const { return st_.Real(Col(name)); }  // NULL reads 0
  bool Bool(const std::string& name) const { return st_.Int(Col(name)) != 0; }
  std::optional<bool> OptBool(const std::string& name) const { return st_.OptBool(Col(name)); }
  std::optional<int> OptInt32(const std::string& name) const {
    const auto v = st_.OptInt(Col(name));
    return v ? std::optional<int>(static_cast<int>(*v)) : std::nullopt;
  }
  std::optional<std::int64_t> OptInt(const std::string& name) const {
    return st_.OptInt(Col(name));
  }

  // An enum stored by name; `parse` is the enum's Parse function.
  template <class E>
  E Enum(const std::string& name, bool (*parse)(std::string_view, E*), const char* expected) const {
    const std::string text = Text(name);
    E value{};
    if (!parse(text, &value)) Fail(name, expected, "\"" + text + "\"");
    return value;
  }

  // A JSON array of id strings.
  std::vector<std::string> Ids(const std::string& name) const {
    const std::string text = Text(name);
    const auto j = nlohmann::json::parse(text, nullptr, false);
    std::vector<std::string> ids;
    bool ok = j.is_array();
    for (const auto& item : ok ? j : nlohmann::json::array()) {
      if (!item.is_string()) ok = false;
      if (ok) ids.push_back(item.get<std::string>());
    }
    if (!ok) Fail(name, "a JSON array of id strings", text);
    return ids;
  }

  // A sha256 column, joined with the images table; NULL is no image.
  std::optional<ImageRef> Image(const std::string& name,
                                const std::unordered_map<std::string, ImageRef>& images) const {
    const int col = Col(name);
    if (st_.IsNull(col)) return std::nullopt;
    const std::string sha = st_.Text(col);
    auto it = images.find(sha);
    if (it != images.end()) return it->second;
    ImageRef ref;  // an image row is missing: keep the reference
    ref.sha256 = sha;
    return ref;
  }

  [[noreturn]] void Fail(const std::string& name, std::string_view expected,
                         std::string_view found) const {
    throw InputError::At(file_, table_ + "." + name, expected, found);
  }

 private:
  int Col(const std::string& name) const {
    auto it = index_.find(name);
    if (it == index_.end()) {
      throw InputError::At(file_, table_, "a column " + name, "none (another schema?)");
    }
    return it->second;
  }

  Statement& st_;
  std::string file_;
  std::string table_;
  std::unordered_map<std::string, int> index_;
};

constexpr const char* kOutcomes =
    "an outcome (Success, SelectionFailure, ExecutionFailure, InfraError, NotReached, "
    "Unexecutable)";

}  // namespace

Pricing ReadPricing(JsonReader& pricing) {
  Pricing out;
  for (const std::string& model : pricing.Keys()) {
    JsonReader m = pricing.Object(model);
    Price price;
    price.input_usd_per_mtok = m.Number("input_usd_per_mtok");
    price.output_usd_per_mtok = m.Number("output_usd_per_mtok");
    m.Finish();
    out[model] = price;
  }
  pricing.Finish();
  return out;
}

nlohmann::json PricingJson(const Pricing& pricing) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [model, price] : pricing) {
    j[model] = {{"input_usd_per_mtok", price.input_usd_per_mtok},
                {"output_usd_per_mtok", price.output_usd_per_mtok}};
  }
  return j;
}

StoredRun ReadRun(Store& store, const ReadOptions& options) {
  StoredRun run;
  run.runs = store.Runs();
  Database& db = store.db();
  const std::string file = db.path().string();
  if (!run.runs.empty()) {
    const std::string origin = file + " (runs.config_json)";
    const nlohmann::json cfg = ParseJson(run.runs.front().config_json, origin);
    if (cfg.is_object() && cfg.contains("pricing")) {
      JsonReader pricing(cfg.at("pricing"), origin, "$.pricing");
      run.pricing = ReadPricing(pricing);
    }
  }
  // images, for the attempts' references
  std::unordered_map<std::string, ImageRef> images;
  {
    auto st = Need(db.Prepare("SELECT * FROM images"), file);
    Row row(st, file, "images");
    while (row.Next()) {
      ImageRef ref;
      ref.sha256 = row.Text("sha256");
      ref.width = row.Int32("width");
      ref.height = row.Int32("height");
      ref.kind = row.Text("kind");
      images[ref.sha256] = ref;
    }
  }
  {
    auto st = Need(db.Prepare("SELECT * FROM configs ORDER BY config_key"), file);
    Row row(st, file, "configs");
    while (row.Next()) {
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
      run.configs[c.key] = std::move(c);
    }
  }
  run.incomplete_episodes = static_cast<int>(
      Need(db.QueryInt("SELECT count(*) FROM episodes WHERE status <> 'complete'"), file));
  // episodes, then their steps, attempts and calls, each matched by key
  std::map<std::string, std::size_t> episode_at;
  {
    auto st = Need(db.Prepare(std::string("SELECT * FROM episodes") +
                              (options.complete_only ? " WHERE status = 'complete'" : "") +
                              " ORDER BY episode_key"),
                   file);
    Row row(st, file, "episodes");
    while (row.Next()) {
      StoredEpisode e;
      e.key = row.Text("episode_key");
      e.config_key = row.Text("config_key");
      auto config = run.configs.find(e.config_key);
      if (config == run.configs.end()) {
        row.Fail("config_key", "the key of a configs row", "\"" + e.config_key + "\"");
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
      episode_at[e.key] = run.episodes.size();
      run.episodes.push_back(std::move(e));
    }
  }
  std::map<std::pair<std::string, int>, StepRecord> steps;
  {
    auto st = Need(db.Prepare("SELECT * FROM steps"), file);
    Row row(st, file, "steps");
    while (row.Next()) {
      StepRecord s;
      s.episode_key = row.Text("episode_key");
      if (!episode_at.count(s.episode_key)) continue;
      s.step_index = row.Int32("step_index");
      s.instruction = row.Text("instruction");
      s.category = row.Text("category");
      s.expectation_json = row.Text("expectation_json");
      s.outcome = row.Enum("outcome", &ParseOutcome, kOutcomes);
      s.internal_rejections = row.Int32("internal_rejections");
      s.external_rejections = row.Int32("external_rejections");
      s.final_selection = row.Ids("final_selection_json");
      s.judge_task_success = row.OptBool("judge_task_success");
      s.judge_selection_valid = row.OptBool("judge_selection_valid");
      s.funnel.sampled = row.OptInt32("funnel_sampled");
      s.funnel.collision_free = row.OptInt32("funnel_collision_free");
      s.funnel.reachable = row.OptInt32("funnel_reachable");
      s.funnel.plannable = row.OptInt32("funnel_plannable");
      s.context_json = row.Text("context_json");
      s.error = row.Text("error");
      s.started_utc = row.Text("started_utc");
      s.finished_utc = row.Text("finished_utc");
      s.wall_s = row.Real("wall_s");
      s.valid_candidates = row.OptInt32("valid_candidates");
      steps[{s.episode_key, s.step_index}] = std::move(s);
    }
  }
  std::map<std::tuple<std::string, int, int>, AttemptRecord> attempts;
  {
    auto st = Need(db.Prepare("SELECT * FROM attempts"), file);
    Row row(st, file, "attempts");
    while (row.Next()) {
      const std::string key = row.Text("episode_key");
      if (!episode_at.count(key)) continue;
      AttemptRecord a;
      a.attempt_index = row.Int32("attempt_index");
      a.selection = row.Ids("selection_json");
      a.selection_reason = row.Text("selection_reason");
      a.format_valid = row.Bool("format_valid");
      a.internal_verdict =
          row.Enum("internal_verdict", &ParseInternalVerdict,
                   "an internal verdict (not_run, accept, reject_format, reject, error)");
      a.internal_reason = row.Text("internal_reason");
      a.executed = row.Bool("executed");
      a.execution_ok = row.OptBool("execution_ok");
      a.external_verdict = row.Enum("external_verdict", &ParseExternalVerdict,
                                    "an external verdict (not_run, yes, no, error)");
      a.external_reason = row.Text("external_reason");
      a.judge_task_success = row.OptBool("judge_task_success");
      a.judge_selection_valid = row.OptBool("judge_selection_valid");
      a.judge_detail_json = row.Text("judge_detail_json");
      a.truth_selection_consistent = row.OptBool("truth_selection_consistent");
      a.truth_execution_succeeded = row.OptBool("truth_execution_succeeded");
      a.before_image = row.Image("before_image", images);
      a.after_image = row.Image("after_image", images);
      a.initial_image = row.Image("initial_image", images);
      a.error = row.Text("error");
      a.physics_warnings = row.Ids("physics_warnings_json");
      attempts[{key, row.Int32("step_index"), a.attempt_index}] = std::move(a);
    }
  }
  {
    auto st = Need(db.Prepare("SELECT * FROM model_calls ORDER BY episode_key, step_index, "
                              "attempt_index, call_index"),
                   file);
    Row row(st, file, "model_calls");
    while (row.Next()) {
      auto it = attempts.find(
          {row.Text("episode_key"), row.Int32("step_index"), row.Int32("attempt_index")});
      if (it == attempts.end()) continue;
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
      it->second.calls.push_back(std::move(c));
    }
  }
  // nest: attempts into steps, steps into episodes, each in key order
  for (auto& [key, a] : attempts) {
    auto step = steps.find({std::get<0>(key), std::get<1>(key)});
    if (step == steps.end()) {
      throw InputError::At(file, "attempts", "a steps row for every attempt",
                           "an attempt of " + std::get<0>(key) + " step " +
                               std::to_string(std::get<1>(key)) + " without one");
    }
    step->second.attempts.push_back(std::move(a));
  }
  for (auto& [key, s] : steps) {
    run.episodes[episode_at.at(key.first)].steps.push_back(std::move(s));
  }
  return run;
}

}  // namespace replanbench::store
