#include "replanbench/report/metrics.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "replanbench/common/check.h"

namespace replanbench::report {

namespace {

using store::CorrectionMode;
using store::Outcome;

// Unwraps a store Result in the loader: a failed query on a database that passed the schema
// check is an I/O problem the user must see.
template <class T>
T Need(Result<T> r, const std::filesystem::path& file) {
  if (!r) throw InputError(file.string() + ": " + r.error().message);
  return std::move(*r);
}

std::optional<std::string> OptText(const store::Statement& st, int col) {
  if (st.IsNull(col)) return std::nullopt;
  return st.Text(col);
}

Outcome ParseOutcomeOrThrow(const std::string& text, const std::filesystem::path& file) {
  Outcome o;
  if (!store::ParseOutcome(text, &o)) {
    throw InputError::At(file.string(), "outcome", "an outcome name", "\"" + text + "\"");
  }
  return o;
}

CellKey KeyOf(const ConfigRow& c) {
  return CellKey{c.vlm_config, c.scenario_set, c.variant, c.corrections};
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

// Linear-interpolated quantile of a sorted vector.
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const double pos = q * (sorted.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] * (1 - f) + sorted[i + 1] * f;
}

bool Rejected(const std::string& internal_verdict) {
  return internal_verdict == "reject" || internal_verdict == "reject_format";
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void Confusion::Add(bool truth_ok, bool accepted) {
  if (truth_ok) {
    (accepted ? tp : fn)++;
  } else {
    (accepted ? fp : tn)++;
  }
}

bool EpisodeRow::InfraStep(const StepRow& s) const {
  if (s.outcome == Outcome::kInfraError) return true;
  return s.outcome == Outcome::kNotReached && outcome == Outcome::kInfraError;
}

bool StepTaskSuccess(const StepRow& s) {
  return s.outcome == Outcome::kSuccess && s.judge_task_success.value_or(false);
}

bool StepSelectionSuccess(const StepRow& s) {
  if (s.outcome != Outcome::kSuccess && s.outcome != Outcome::kExecutionFailure) return false;
  return s.judge_selection_valid.value_or(false);
}

std::string PaperColumn(const std::string& vlm_config) {
  std::string n = Lower(vlm_config);
  if (n.rfind("synthetic:", 0) == 0) n = n.substr(10);
  if (n.find("o4-mini") != std::string::npos) return "o4-mini";
  if (n.find("5.4-mini") != std::string::npos || n.find("5-4-mini") != std::string::npos) {
    if (n.find("medium") != std::string::npos) return "5.4-mini (medium)";
    if (n.find("none") != std::string::npos) return "5.4-mini (none)";
  }
  return "";
}

RunData LoadRun(store::Store& s) {
  RunData run;
  run.dir = s.dir();
  run.runs = s.Runs();
  store::Database& db = s.db();
  const auto file = db.path();
  if (!run.runs.empty()) {
    const auto cfg = nlohmann::json::parse(run.runs.front().config_json, nullptr, false);
    if (cfg.is_object() && cfg.contains("pricing") && cfg["pricing"].is_object()) {
      run.pricing = cfg["pricing"];
    }
  }
  // configurations
  {
    auto st = Need(db.Prepare("SELECT config_key, vlm_config, corrections, scenario_set, seed, "
                              "variant, synthetic FROM configs"),
                   file);
    while (Need(st.Step(), file)) {
      ConfigRow c;
      c.key = st.Text(0);
      c.vlm_config = st.Text(1);
      if (!store::ParseCorrectionMode(st.Text(2), &c.corrections)) {
        throw InputError::At(file.string(), "configs.corrections", "none|internal|external|full",
                             st.Text(2));
      }
      c.scenario_set = st.Text(3);
      c.seed = st.Int(4);
      c.variant = st.Text(5);
      c.synthetic = st.Int(6) != 0;
      run.configs[c.key] = c;
    }
  }
  run.incomplete_episodes = static_cast<int>(
      Need(db.QueryInt("SELECT count(*) FROM episodes WHERE status <> 'complete'"), file));
  // episodes, steps, attempts and calls of complete episodes, in key order
  std::map<std::string, std::size_t> episode_at;
  {
    auto st = Need(db.Prepare("SELECT episode_key, config_key, scenario_id, scenario_file, "
                              "trial, task, arm, num_steps, seed, outcome, error, "
                              "coalesce(wall_s, 0) FROM episodes WHERE status = 'complete' "
                              "ORDER BY episode_key"),
                   file);
    while (Need(st.Step(), file)) {
      EpisodeRow e;
      e.key = st.Text(0);
      e.config_key = st.Text(1);
      e.scenario_id = st.Text(2);
      e.scenario_file = st.Text(3);
      e.trial = static_cast<int>(st.Int(4));
      e.task = st.Text(5);
      e.arm = st.Text(6);
      e.num_steps = static_cast<int>(st.Int(7));
      e.seed = st.Int(8);
      e.outcome = ParseOutcomeOrThrow(st.Text(9), file);
      e.error = st.Text(10);
      e.wall_s = st.Real(11);
      episode_at[e.key] = run.episodes.size();
      run.episodes.push_back(std::move(e));
    }
  }
  std::map<std::pair<std::string, int>, StepRow> steps;
  {
    auto st = Need(db.Prepare("SELECT episode_key, step_index, instruction, category, outcome, "
                              "n_attempts, internal_rejections, external_rejections, "
                              "final_selection_json, judge_task_success, judge_selection_valid, "
                              "error, context_json FROM steps"),
                   file);
    while (Need(st.Step(), file)) {
      if (!episode_at.count(st.Text(0))) continue;
      StepRow r;
      r.recorded = true;
      r.step_index = static_cast<int>(st.Int(1));
      r.instruction = st.Text(2);
      r.category = st.Text(3);
      r.outcome = ParseOutcomeOrThrow(st.Text(4), file);
      r.n_attempts = static_cast<int>(st.Int(5));
      r.internal_rejections = static_cast<int>(st.Int(6));
      r.external_rejections = static_cast<int>(st.Int(7));
      r.final_selection_json = st.Text(8);
      r.judge_task_success = st.OptBool(9);
      r.judge_selection_valid = st.OptBool(10);
      r.error = st.Text(11);
      r.context_json = st.Text(12);
      steps[{st.Text(0), r.step_index}] = std::move(r);
    }
  }
  std::map<std::tuple<std::string, int, int>, AttemptRow> attempts;
  {
    auto st = Need(db.Prepare("SELECT episode_key, step_index, attempt_index, selection_json, "
                              "selection_reason, format_valid, internal_verdict, "
                              "internal_reason, executed, execution_ok, external_verdict, "
                              "external_reason, judge_task_success, judge_selection_valid, "
                              "judge_detail_json, truth_selection_consistent, "
                              "truth_execution_succeeded, before_image, after_image, "
                              "initial_image, error, physics_warnings_json FROM attempts"),
                   file);
    while (Need(st.Step(), file)) {
      if (!episode_at.count(st.Text(0))) continue;
      AttemptRow a;
      a.attempt_index = static_cast<int>(st.Int(2));
      a.selection_json = st.Text(3);
      a.selection_reason = st.Text(4);
      a.format_valid = st.Int(5) != 0;
      a.internal_verdict = st.Text(6);
      a.internal_reason = st.Text(7);
      a.executed = st.Int(8) != 0;
      a.execution_ok = st.OptBool(9);
      a.external_verdict = st.Text(10);
      a.external_reason = st.Text(11);
      a.judge_task_success = st.OptBool(12);
      a.judge_selection_valid = st.OptBool(13);
      a.judge_detail_json = st.Text(14);
      a.truth_selection_consistent = st.OptBool(15);
      a.truth_execution_succeeded = st.OptBool(16);
      a.before_image = OptText(st, 17);
      a.after_image = OptText(st, 18);
      a.initial_image = OptText(st, 19);
      a.error = st.Text(20);
      a.physics_warnings_json = st.Text(21);
      attempts[{st.Text(0), static_cast<int>(st.Int(1)), a.attempt_index}] = std::move(a);
    }
  }
  {
    auto st = Need(db.Prepare("SELECT episode_key, step_index, attempt_index, role, backend, "
                              "model_id, latency_s, latency_modelled, prompt_tokens, "
                              "completion_tokens, reasoning_tokens, raw_answer, parsed_json, "
                              "outcome_class, error, http_attempts FROM model_calls "
                              "ORDER BY episode_key, step_index, attempt_index, call_index"),
                   file);
    while (Need(st.Step(), file)) {
      auto it =
          attempts.find({st.Text(0), static_cast<int>(st.Int(1)), static_cast<int>(st.Int(2))});
      if (it == attempts.end()) continue;
      CallRow c;
      c.role = st.Text(3);
      c.backend = st.Text(4);
      c.model_id = st.Text(5);
      c.latency_s = st.Real(6);
      c.latency_modelled = st.Int(7) != 0;
      c.prompt_tokens = st.OptInt(8);
      c.completion_tokens = st.OptInt(9);
      c.reasoning_tokens = st.OptInt(10);
      c.raw_answer = st.Text(11);
      c.parsed_json = st.Text(12);
      c.outcome_class = st.Text(13);
      c.error = st.Text(14);
      c.http_attempts = static_cast<int>(st.Int(15));
      it->second.calls.push_back(std::move(c));
    }
  }
  for (auto& [key, a] : attempts) {
    steps.at({std::get<0>(key), std::get<1>(key)}).attempts.push_back(std::move(a));
  }
  // assemble: steps 1..max(num_steps, last recorded), gaps are NotReached
  std::map<std::string, std::vector<StepRow>> by_episode;
  for (auto& [key, s] : steps) by_episode[key.first].push_back(std::move(s));
  for (EpisodeRow& e : run.episodes) {
    std::vector<StepRow>& recorded = by_episode[e.key];
    int last = e.num_steps;
    for (const StepRow& s : recorded) last = std::max(last, s.step_index);
    std::size_t next = 0;
    for (int i = 1; i <= last; ++i) {
      if (next < recorded.size() && recorded[next].step_index == i) {
        e.steps.push_back(std::move(recorded[next++]));
      } else {
        StepRow missing;
        missing.step_index = i;
        missing.outcome = Outcome::kNotReached;
        e.steps.push_back(std::move(missing));
      }
    }
  }
  // an unreached step takes its category and instruction from the same scenario's step in
  // another episode, so that per-category denominators count it
  std::map<std::pair<std::string, int>, const StepRow*> known;
  for (const EpisodeRow& e : run.episodes) {
    for (const StepRow& s : e.steps) {
      if (s.recorded) known.emplace(std::make_pair(e.scenario_id, s.step_index), &s);
    }
  }
  for (EpisodeRow& e : run.episodes) {
    for (StepRow& s : e.steps) {
      if (s.recorded) continue;
      auto it = known.find({e.scenario_id, s.step_index});
      if (it == known.end()) continue;
      s.category = it->second->category;
      s.instruction = it->second->instruction;
    }
  }
  return run;
}

std::vector<CellMetrics> ComputeCellMetrics(const RunData& run) {
  struct Acc {
    CellMetrics m;
    std::vector<Cluster> task, selection;
    std::vector<double> sel_latency;
    int sel_modelled = 0;
    int attempts = 0, attempt_steps = 0;
  };
  std::map<CellKey, Acc> cells;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    Acc& acc = cells[KeyOf(c)];
    acc.m.key = KeyOf(c);
    acc.m.synthetic = acc.m.synthetic || c.synthetic;
    ++acc.m.episodes;
    Cluster task, selection;
    for (const StepRow& s : e.steps) {
      ++acc.m.outcomes[s.outcome];
      if (e.InfraStep(s)) {
        ++acc.m.infra_steps;
        continue;
      }
      ++task.size;
      task.successes += StepTaskSuccess(s);
      if (s.outcome != Outcome::kNotReached) {
        ++selection.size;
        selection.successes += StepSelectionSuccess(s);
      }
      if (s.recorded) {
        acc.attempts += static_cast<int>(s.attempts.size());
        ++acc.attempt_steps;
        ++acc.m.attempts_histogram[static_cast<int>(s.attempts.size())];
      }
      for (const AttemptRow& a : s.attempts) {
        if (a.truth_selection_consistent && a.internal_verdict != "not_run" &&
            a.internal_verdict != "error") {
          const bool accepted = !Rejected(a.internal_verdict);
          acc.m.internal.Add(*a.truth_selection_consistent, accepted);
          acc.m.internal_by_turn[s.step_index].Add(*a.truth_selection_consistent, accepted);
        }
        if (a.truth_execution_succeeded &&
            (a.external_verdict == "yes" || a.external_verdict == "no")) {
          const bool accepted = a.external_verdict == "yes";
          acc.m.external.Add(*a.truth_execution_succeeded, accepted);
          acc.m.external_by_turn[s.step_index].Add(*a.truth_execution_succeeded, accepted);
        }
        for (const CallRow& call : a.calls) {
          if (call.role != "selection" || call.outcome_class != "ok") continue;
          acc.sel_latency.push_back(call.latency_s);
          acc.sel_modelled += call.latency_modelled;
        }
      }
    }
    acc.task.push_back(task);
    acc.selection.push_back(selection);
  }
  std::vector<CellMetrics> out;
  for (auto& [key, acc] : cells) {
    acc.m.task = ClusteredWilson(acc.task);
    acc.m.selection = ClusteredWilson(acc.selection);
    acc.m.attempts_per_step = acc.attempt_steps ? double(acc.attempts) / acc.attempt_steps : 0;
    acc.m.selection_calls = static_cast<int>(acc.sel_latency.size());
    acc.m.selection_latency_mean_s = Mean(acc.sel_latency);
    acc.m.selection_latency_modelled =
        !acc.sel_latency.empty() && acc.sel_modelled == static_cast<int>(acc.sel_latency.size());
    out.push_back(std::move(acc.m));
  }
  return out;
}

std::vector<LatencyRow> ComputeLatency(const RunData& run, const std::string& scenario_set) {
  std::map<std::tuple<std::string, std::string, bool>, std::vector<double>> samples;
  std::map<std::string, bool> synthetic;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (!scenario_set.empty() && c.scenario_set != scenario_set) continue;
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
    for (const StepRow& s : e.steps) {
      for (const AttemptRow& a : s.attempts) {
        for (const CallRow& call : a.calls) {
          if (call.outcome_class != "ok") continue;
          samples[{c.vlm_config, call.role, call.latency_modelled}].push_back(call.latency_s);
        }
      }
    }
  }
  std::vector<LatencyRow> out;
  for (auto& [key, v] : samples) {
    std::sort(v.begin(), v.end());
    LatencyRow r;
    std::tie(r.vlm_config, r.role, r.modelled) = key;
    r.synthetic = synthetic[r.vlm_config];
    r.calls = static_cast<int>(v.size());
    r.mean_s = Mean(v);
    r.median_s = Quantile(v, 0.5);
    r.p90_s = Quantile(v, 0.9);
    double ss = 0;
    for (double x : v) ss += (x - r.mean_s) * (x - r.mean_s);
    r.sd_s = v.size() > 1 ? std::sqrt(ss / (v.size() - 1)) : 0;
    out.push_back(r);
  }
  return out;
}

std::vector<TokenRow> ComputeTokens(const RunData& run) {
  std::map<std::tuple<std::string, std::string, std::string>, TokenRow> rows;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    for (const StepRow& s : e.steps) {
      for (const AttemptRow& a : s.attempts) {
        for (const CallRow& call : a.calls) {
          TokenRow& r = rows[{c.vlm_config, call.role, call.model_id}];
          r.vlm_config = c.vlm_config;
          r.role = call.role;
          r.model_id = call.model_id;
          r.synthetic = r.synthetic || c.synthetic;
          ++r.calls;
          r.prompt += call.prompt_tokens.value_or(0);
          r.completion += call.completion_tokens.value_or(0);
          r.reasoning += call.reasoning_tokens.value_or(0);
        }
      }
    }
  }
  std::vector<TokenRow> out;
  for (auto& [key, r] : rows) {
    // a price per 1M tokens, by model id, else by VLM configuration name
    const nlohmann::json* price = nullptr;
    for (const std::string& name : {r.model_id, r.vlm_config}) {
      if (!price && run.pricing.contains(name) && run.pricing[name].is_object()) {
        price = &run.pricing[name];
      }
    }
    if (price && price->contains("input_usd_per_mtok") && price->contains("output_usd_per_mtok") &&
        (*price)["input_usd_per_mtok"].is_number() && (*price)["output_usd_per_mtok"].is_number()) {
      r.cost_usd = (r.prompt * (*price)["input_usd_per_mtok"].get<double>() +
                    r.completion * (*price)["output_usd_per_mtok"].get<double>()) /
                   1e6;
    }
    out.push_back(r);
  }
  return out;
}

std::vector<PairedTest> ComputePairedTests(const RunData& run) {
  // (vlm, set, variant) -> corrections -> (scenario, trial, seed, step) -> task success
  using PairKey = std::tuple<std::string, int, std::int64_t, int>;
  std::map<std::tuple<std::string, std::string, std::string>,
           std::map<CorrectionMode, std::map<PairKey, bool>>>
      groups;
  std::map<std::string, bool> synthetic;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
    auto& outcomes = groups[{c.vlm_config, c.scenario_set, c.variant}][c.corrections];
    for (const StepRow& s : e.steps) {
      if (e.InfraStep(s)) continue;
      outcomes[{e.scenario_id, e.trial, c.seed, s.step_index}] = StepTaskSuccess(s);
    }
  }
  std::vector<PairedTest> out;
  for (const auto& [gkey, by_mode] : groups) {
    for (auto ia = by_mode.begin(); ia != by_mode.end(); ++ia) {
      for (auto ib = std::next(ia); ib != by_mode.end(); ++ib) {
        PairedTest t;
        std::tie(t.vlm_config, t.scenario_set, t.variant) = gkey;
        t.a = ia->first;
        t.b = ib->first;
        t.synthetic = synthetic[t.vlm_config];
        int b = 0, c = 0;
        for (const auto& [pk, ok_a] : ia->second) {
          auto it = ib->second.find(pk);
          if (it == ib->second.end()) continue;
          ++t.pairs;
          const bool ok_b = it->second;
          if (ok_a && ok_b) ++t.both;
          if (!ok_a && !ok_b) ++t.neither;
          if (ok_a && !ok_b) ++b;
          if (!ok_a && ok_b) ++c;
        }
        if (t.pairs == 0) continue;
        t.test = McNemar(b, c);
        out.push_back(t);
      }
    }
  }
  return out;
}

std::vector<DetectionRow> ComputeDetection(const RunData& run) {
  struct Acc {
    std::vector<Cluster> internal, external;
    bool synthetic = false;
  };
  std::map<std::string, Acc> by_vlm;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    Cluster internal, external;
    for (const StepRow& s : e.steps) {
      if (s.category == "adversarial_internal") {
        // the first attempt with a faulty selection that the internal checker judged
        for (const AttemptRow& a : s.attempts) {
          if (a.truth_selection_consistent.value_or(true) || a.internal_verdict == "not_run" ||
              a.internal_verdict == "error") {
            continue;
          }
          ++internal.size;
          internal.successes += Rejected(a.internal_verdict);
          break;
        }
      } else if (s.category == "adversarial_external") {
        for (const AttemptRow& a : s.attempts) {
          if (a.truth_execution_succeeded.value_or(true) ||
              (a.external_verdict != "yes" && a.external_verdict != "no")) {
            continue;
          }
          ++external.size;
          external.successes += a.external_verdict == "no";
          break;
        }
      }
    }
    if (internal.size == 0 && external.size == 0) continue;
    Acc& acc = by_vlm[c.vlm_config];
    acc.synthetic = acc.synthetic || c.synthetic;
    if (internal.size) acc.internal.push_back(internal);
    if (external.size) acc.external.push_back(external);
  }
  std::vector<DetectionRow> out;
  for (const auto& [vlm, acc] : by_vlm) {
    DetectionRow r;
    r.vlm_config = vlm;
    r.synthetic = acc.synthetic;
    r.internal = ClusteredWilson(acc.internal);
    r.external = ClusteredWilson(acc.external);
    out.push_back(r);
  }
  return out;
}

}  // namespace replanbench::report
