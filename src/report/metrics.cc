#include "replanbench/report/metrics.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/rng.h"

namespace replanbench::report {

namespace {

using store::CorrectionMode;
using store::Outcome;

// The report's own seed: the Monte Carlo paired tests draw from streams derived from it.
constexpr std::uint64_t kPairedTestSeed = 0x7265706f7274ull;  // "report"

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

using store::ExternalVerdict;
using store::InternalVerdict;

bool Rejected(InternalVerdict v) {
  return v == InternalVerdict::kRejectConsistency || v == InternalVerdict::kRejectFormat;
}

// The internal checker gave a verdict (it ran, and its call did not fail).
bool InternalJudged(InternalVerdict v) {
  return v != InternalVerdict::kNotRun && v != InternalVerdict::kError;
}

bool ExternalJudged(ExternalVerdict v) {
  return v == ExternalVerdict::kYes || v == ExternalVerdict::kNo;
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
  // a sweep point (sweep.h) sets a profile parameter: it is no column of the paper
  if (vlm_config.find('{') != std::string::npos) return "";
  const std::string n = SplitVlmSpec(Lower(vlm_config)).profile;
  if (n.find("o4-mini") != std::string::npos) return "o4-mini";
  if (n.find("5.4-mini") != std::string::npos || n.find("5-4-mini") != std::string::npos) {
    if (n.find("medium") != std::string::npos) return "5.4-mini (medium)";
    if (n.find("none") != std::string::npos) return "5.4-mini (none)";
  }
  return "";
}

RunData LoadRun(store::Store& s) {
  store::StoredRun stored = store::ReadRun(s);
  RunData run;
  run.dir = s.dir();
  run.runs = std::move(stored.runs);
  run.pricing = std::move(stored.pricing);
  run.incomplete_episodes = stored.incomplete_episodes;
  run.statuses = std::move(stored.statuses);
  for (const auto& [key, stored_config] : stored.configs) {
    const store::ConfigRecord& r = stored_config.record;
    ConfigRow c;
    c.key = key;
    c.vlm_config = r.vlm_config;
    c.corrections = r.corrections;
    c.scenario_set = r.scenario_set;
    c.seed = static_cast<std::int64_t>(r.seed);
    c.variant = r.variant;
    c.synthetic = r.synthetic;
    const auto options = nlohmann::json::parse(r.options_json, nullptr, false);
    c.continues_after_failure = options.is_object() && options.contains("after_failure") &&
                                options["after_failure"] == "continue";
    if (options.is_object() && options.contains("before_image") &&
        options["before_image"].is_string()) {
      c.before_image = options["before_image"].get<std::string>();
    }
    if (options.is_object() && options.contains("max_external_failures") &&
        options["max_external_failures"].is_number_integer()) {
      c.max_external_failures = options["max_external_failures"].get<int>();
    }
    run.configs[c.key] = c;
  }
  std::map<std::string, std::vector<StepRow>> by_episode;
  for (store::StoredEpisode& stored_episode : stored.episodes) {
    const store::EpisodeRecord& r = stored_episode.record;
    EpisodeRow e;
    e.key = stored_episode.key;
    e.config_key = stored_episode.config_key;
    e.scenario_id = r.scenario_id;
    e.scenario_file = r.scenario_file;
    e.trial = r.trial;
    e.task = r.task;
    e.arm = r.arm;
    e.num_steps = r.num_steps;
    e.seed = static_cast<std::int64_t>(r.seed);
    e.outcome = stored_episode.outcome;
    e.error = stored_episode.error;
    e.wall_s = stored_episode.wall_s;
    std::vector<StepRow>& steps = by_episode[e.key];
    for (store::StepRecord& step : stored_episode.steps) steps.emplace_back(std::move(step));
    run.episodes.push_back(std::move(e));
  }
  // assemble: steps 1..max(num_steps, last recorded), gaps are NotReached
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
    ClusterSet task, selection;  // by scenario: every seed replays the same scenarios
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
        if (a.truth_selection_consistent && InternalJudged(a.internal_verdict)) {
          const bool accepted = !Rejected(a.internal_verdict);
          acc.m.internal.Add(*a.truth_selection_consistent, accepted);
          acc.m.internal_by_turn[s.step_index].Add(*a.truth_selection_consistent, accepted);
        }
        if (a.truth_execution_succeeded && ExternalJudged(a.external_verdict)) {
          const bool accepted = a.external_verdict == ExternalVerdict::kYes;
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
    acc.task.Add(e.scenario_id, task);
    acc.selection.Add(e.scenario_id, selection);
  }
  std::vector<CellMetrics> out;
  for (auto& [key, acc] : cells) {
    acc.m.task = ClusteredWilson(acc.task.Clusters());
    acc.m.selection = ClusteredWilson(acc.selection.Clusters());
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
    auto price = run.pricing.find(r.model_id);
    if (price == run.pricing.end()) price = run.pricing.find(r.vlm_config);
    if (price != run.pricing.end()) {
      r.cost_usd = (r.prompt * price->second.input_usd_per_mtok +
                    r.completion * price->second.output_usd_per_mtok) /
                   1e6;
    }
    out.push_back(r);
  }
  return out;
}

const char* ScoringName(Scoring s) {
  static constexpr auto kNames = std::to_array<EnumName<Scoring>>(
      {{Scoring::kEpisodeEnds, "episode_ends"}, {Scoring::kEpisodeContinues, "episode_continues"}});
  static_assert(CoversEnum(kNames));
  return NameOf(kNames, s);
}

RunData Rescore(const RunData& run, Scoring scoring) {
  RunData out;
  out.dir = run.dir;
  out.runs = run.runs;
  out.configs = run.configs;
  out.incomplete_episodes = run.incomplete_episodes;
  out.statuses = run.statuses;
  out.pricing = run.pricing;
  for (const EpisodeRow& e : run.episodes) {
    const bool continued = run.configs.at(e.config_key).continues_after_failure;
    if (scoring == Scoring::kEpisodeContinues) {
      if (continued) out.episodes.push_back(e);
      continue;
    }
    if (!continued) {
      out.episodes.push_back(e);
      continue;
    }
    // cut after the first step that did not end in Success, as Algorithm 1 would have
    EpisodeRow cut = e;
    bool ended = false;
    for (StepRow& s : cut.steps) {
      if (ended) {
        StepRow unreached;
        unreached.step_index = s.step_index;
        unreached.category = s.category;
        unreached.instruction = s.instruction;
        s = std::move(unreached);
      } else if (s.outcome != Outcome::kSuccess) {
        ended = true;
        cut.outcome = s.outcome;
      }
    }
    if (!ended) cut.outcome = Outcome::kSuccess;
    out.episodes.push_back(std::move(cut));
  }
  return out;
}

std::vector<PairedTest> ComputePairedTests(const RunData& run) {
  // (vlm, set, variant) -> corrections -> (scenario, trial, seed) -> step -> task success
  using TrialKey = std::tuple<std::string, int, std::int64_t>;
  std::map<std::tuple<std::string, std::string, std::string>,
           std::map<CorrectionMode, std::map<TrialKey, std::map<int, bool>>>>
      groups;
  std::map<std::string, bool> synthetic;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
    auto& trial = groups[{c.vlm_config, c.scenario_set, c.variant}][c.corrections]
                        [{e.scenario_id, e.trial, c.seed}];
    for (const StepRow& s : e.steps) {
      if (e.InfraStep(s)) continue;
      trial[s.step_index] = StepTaskSuccess(s);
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
        std::vector<int> differences;  // per trial: A's successes minus B's
        for (const auto& [trial, steps_a] : ia->second) {
          auto it = ib->second.find(trial);
          if (it == ib->second.end()) continue;
          int d = 0, paired = 0;
          for (const auto& [step, ok_a] : steps_a) {
            auto jt = it->second.find(step);
            if (jt == it->second.end()) continue;
            const bool ok_b = jt->second;
            ++paired;
            if (ok_a && ok_b) ++t.both;
            if (!ok_a && !ok_b) ++t.neither;
            if (ok_a && !ok_b) ++t.a_only;
            if (!ok_a && ok_b) ++t.b_only;
            d += int(ok_a) - int(ok_b);
          }
          if (paired == 0) continue;
          t.pairs += paired;
          differences.push_back(d);
        }
        if (t.pairs == 0) continue;
        t.trials = static_cast<int>(differences.size());
        t.difference = double(t.a_only - t.b_only) / t.pairs;
        // the Monte Carlo stream (many trials only) is named by the comparison
        const std::string name = t.vlm_config + "|" + t.scenario_set + "|" + t.variant + "|" +
                                 store::CorrectionModeName(t.a) + "|" +
                                 store::CorrectionModeName(t.b);
        t.test = SignFlipTest(differences, DeriveSeed(kPairedTestSeed, 0, name));
        out.push_back(t);
      }
    }
  }
  std::vector<double> p;
  for (const PairedTest& t : out) p.push_back(t.test.p);
  const std::vector<double> holm = HolmAdjust(p);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].p_holm = holm[i];
  return out;
}

SelectionDraws ComputeSelectionDraws(const RunData& run, const std::string& vlm_config,
                                     const std::string& scenario_set) {
  SelectionDraws r;
  std::map<std::string, double> by_identity;  // request hash -> latency of its one draw
  std::vector<double> draws;
  int modelled = 0;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (c.vlm_config != vlm_config || c.scenario_set != scenario_set) continue;
    for (const StepRow& s : e.steps) {
      for (const AttemptRow& a : s.attempts) {
        for (const CallRow& call : a.calls) {
          if (call.role != "selection" || call.outcome_class != "ok") continue;
          ++r.calls;
          modelled += call.latency_modelled;
          if (call.request_hash.empty()) {
            draws.push_back(call.latency_s);
          } else {
            by_identity.emplace(call.model_id + "|" + call.request_hash, call.latency_s);
          }
        }
      }
    }
  }
  for (const auto& [identity, latency] : by_identity) draws.push_back(latency);
  r.draws = static_cast<int>(draws.size());
  r.modelled = r.calls > 0 && modelled == r.calls;
  r.mean_s = Mean(draws);
  double ss = 0;
  for (double x : draws) ss += (x - r.mean_s) * (x - r.mean_s);
  r.sd_s = draws.size() > 1 ? std::sqrt(ss / double(draws.size() - 1)) : 0;
  return r;
}

std::vector<DetectionRow> ComputeDetection(const RunData& run) {
  struct Acc {
    ClusterSet internal, external;  // by scenario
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
          if (a.truth_selection_consistent.value_or(true) || !InternalJudged(a.internal_verdict)) {
            continue;
          }
          ++internal.size;
          internal.successes += Rejected(a.internal_verdict);
          break;
        }
      } else if (s.category == "adversarial_external") {
        for (const AttemptRow& a : s.attempts) {
          if (a.truth_execution_succeeded.value_or(true) || !ExternalJudged(a.external_verdict)) {
            continue;
          }
          ++external.size;
          external.successes += a.external_verdict == ExternalVerdict::kNo;
          break;
        }
      }
    }
    if (internal.size == 0 && external.size == 0) continue;
    Acc& acc = by_vlm[c.vlm_config];
    acc.synthetic = acc.synthetic || c.synthetic;
    if (internal.size) acc.internal.Add(e.scenario_id, internal);
    if (external.size) acc.external.Add(e.scenario_id, external);
  }
  std::vector<DetectionRow> out;
  for (const auto& [vlm, acc] : by_vlm) {
    DetectionRow r;
    r.vlm_config = vlm;
    r.synthetic = acc.synthetic;
    r.internal = ClusteredWilson(acc.internal.Clusters());
    r.external = ClusteredWilson(acc.external.Clusters());
    out.push_back(r);
  }
  return out;
}

}  // namespace replanbench::report
