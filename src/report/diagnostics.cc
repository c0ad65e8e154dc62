// The report's own tables: metrics per cell, checker confusion, latency, tokens and cost, paired
// tests and failure causes.
#include "replanbench/report/causes.h"
#include "table_parts.h"

namespace replanbench::report::internal {

Table BuildMetrics(const std::vector<CellMetrics>& cells, bool any_synthetic) {
  Table t;
  t.id = "metrics";
  t.title = "Every cell: success, outcome kinds and attempts per step.";
  t.header = {{{"VLM"},
               {"Set"},
               {"Variant"},
               {"Corrections"},
               {"Episodes"},
               {"Steps"},
               {"Task Succ. [95% CI]"},
               {"deff"},
               {"Sel. Succ. [95% CI]"},
               {"Success"},
               {"SelectionFailure"},
               {"ExecutionFailure"},
               {"Unexecutable"},
               {"NotReached"},
               {"InfraError (excluded)"},
               {"Attempts/step"}}};
  t.align = "llll" + std::string(12, 'c');
  for (const CellMetrics& m : cells) {
    auto count = [&](Outcome o) {
      auto it = m.outcomes.find(o);
      return std::to_string(it == m.outcomes.end() ? 0 : it->second);
    };
    t.rows.push_back({{VlmName(m.key.vlm_config, m.synthetic)},
                      {m.key.scenario_set},
                      {m.key.variant},
                      {store::CorrectionModeName(m.key.corrections)},
                      {std::to_string(m.episodes)},
                      {std::to_string(m.task.n)},
                      {PropCell(m.task)},
                      {Fmt("%.2f", m.task.design_effect)},
                      {PropCell(m.selection)},
                      {count(Outcome::kSuccess)},
                      {count(Outcome::kSelectionFailure)},
                      {count(Outcome::kExecutionFailure)},
                      {count(Outcome::kUnexecutable)},
                      {count(Outcome::kNotReached)},
                      {std::to_string(m.infra_steps)},
                      {Fmt("%.2f", m.attempts_per_step)}});
  }
  t.notes.push_back(
      "Task Succ.: the step ended in Success and the judge agrees; unreached "
      "steps count as failures. Sel. Succ.: every candidate of the final executed "
      "selection is valid, over reached steps. Infrastructure errors are left out "
      "of both denominators.");
  t.notes.push_back(kIntervalNote);
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  if (cells.empty()) t.rows.push_back({{"no complete episodes", 16}});
  return t;
}

std::string Rate(int num, int den) { return den ? Fmt("%.1f%%", 100.0 * num / den) : "n/a"; }

Table BuildConfusion(const std::vector<CellMetrics>& cells, bool any_synthetic) {
  Table t;
  t.id = "confusion";
  t.title = "Checkers against ground truth (positive = the action really is fine).";
  t.header = {{{"VLM"},
               {"Set"},
               {"Corrections"},
               {"Checker"},
               {"TP"},
               {"FN (correct rejected)"},
               {"FP (fault accepted)"},
               {"TN (fault detected)"},
               {"FN rate"},
               {"FP rate"}}};
  t.align = "llll" + std::string(6, 'c');
  for (const CellMetrics& m : cells) {
    for (int k = 0; k < 2; ++k) {
      const Confusion& c = k == 0 ? m.internal : m.external;
      if (c.Total() == 0) continue;
      t.rows.push_back({{VlmName(m.key.vlm_config, m.synthetic)},
                        {m.key.scenario_set},
                        {store::CorrectionModeName(m.key.corrections)},
                        {k == 0 ? "internal" : "external"},
                        {std::to_string(c.tp)},
                        {std::to_string(c.fn)},
                        {std::to_string(c.fp)},
                        {std::to_string(c.tn)},
                        {Rate(c.fn, c.tp + c.fn)},
                        {Rate(c.fp, c.fp + c.tn)}});
    }
  }
  if (t.rows.empty()) t.rows.push_back({{"no checker verdicts with ground truth", 10}});
  t.notes.push_back("Counted over attempts where the checker ran and the ground truth is known.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildConfusionTurns(const std::vector<CellMetrics>& cells, bool any_synthetic) {
  int turns = 5;
  for (const CellMetrics& m : cells) {
    for (const auto& [turn, c] : m.internal_by_turn) turns = std::max(turns, turn);
    for (const auto& [turn, c] : m.external_by_turn) turns = std::max(turns, turn);
  }
  Table t;
  t.id = "confusion_by_turn";
  t.title = "Checker false negatives / false positives per turn.";
  std::vector<Cell> head = {{"VLM"}, {"Set"}, {"Corrections"}, {"Checker"}};
  for (int k = 1; k <= turns; ++k) head.push_back({"Turn " + std::to_string(k)});
  t.header = {head};
  t.align = "llll" + std::string(turns, 'c');
  for (const CellMetrics& m : cells) {
    for (int k = 0; k < 2; ++k) {
      const auto& by_turn = k == 0 ? m.internal_by_turn : m.external_by_turn;
      if (by_turn.empty()) continue;
      std::vector<Cell> row = {{VlmName(m.key.vlm_config, m.synthetic)},
                               {m.key.scenario_set},
                               {store::CorrectionModeName(m.key.corrections)},
                               {k == 0 ? "internal" : "external"}};
      for (int turn = 1; turn <= turns; ++turn) {
        auto it = by_turn.find(turn);
        if (it == by_turn.end()) {
          row.push_back({"-"});
          continue;
        }
        row.push_back({"FN " + std::to_string(it->second.fn) + " / FP " +
                       std::to_string(it->second.fp) + " (n=" + std::to_string(it->second.Total()) +
                       ")"});
      }
      t.rows.push_back(row);
    }
  }
  if (t.rows.empty()) t.rows.push_back({{"no checker verdicts with ground truth", 4 + turns}});
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildLatency(const RunData& run, bool any_synthetic) {
  Table t;
  t.id = "latency";
  t.title = "Model latency per role (successful calls).";
  t.header = {{{"VLM"}, {"Role"}, {"Kind"}, {"Calls"}, {"Mean (s)"}, {"Median (s)"}, {"P90 (s)"}}};
  t.align = "lllcccc";
  for (const LatencyRow& r : ComputeLatency(run)) {
    t.rows.push_back({{VlmName(r.vlm_config, r.synthetic)},
                      {r.role},
                      {r.modelled ? "modelled (synthetic)" : "measured"},
                      {std::to_string(r.calls)},
                      {Fmt("%.3g", r.mean_s)},
                      {Fmt("%.3g", r.median_s)},
                      {Fmt("%.3g", r.p90_s)}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no model calls", 7}});
  t.notes.push_back(
      "Measured: wall time of the call. Modelled: the latency a synthetic model "
      "draws from its profile; nothing waited.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildTokens(const RunData& run, bool any_synthetic) {
  Table t;
  t.id = "tokens";
  t.title = "Tokens and cost per role.";
  const auto rows = ComputeTokens(run);
  bool any_cost = false;
  for (const auto& r : rows) any_cost = any_cost || r.cost_usd.has_value();
  t.header = {{{"VLM"},
               {"Role"},
               {"Model"},
               {"Calls"},
               {"Prompt tokens"},
               {"Completion tokens"},
               {"Reasoning tokens"}}};
  if (any_cost) t.header[0].push_back({"Cost (USD)"});
  t.align = "lll" + std::string(any_cost ? 5 : 4, 'c');
  for (const TokenRow& r : rows) {
    std::vector<Cell> row = {{VlmName(r.vlm_config, r.synthetic)},
                             {r.role},
                             {r.model_id},
                             {std::to_string(r.calls)},
                             {std::to_string(r.prompt)},
                             {std::to_string(r.completion)},
                             {std::to_string(r.reasoning)}};
    if (any_cost) row.push_back({r.cost_usd ? Fmt("%.4f", *r.cost_usd) : "-"});
    t.rows.push_back(row);
  }
  if (t.rows.empty()) t.rows.push_back({{"no model calls", any_cost ? 8 : 7}});
  t.notes.push_back(any_cost ? "Cost = prompt x input price + completion x output price per 1M "
                               "tokens, from the run's configuration echo (pricing)."
                             : "Cost omitted: the run's configuration echo has no pricing.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildPaired(const RunData& run, bool any_synthetic) {
  Table t;
  t.id = "paired_tests";
  t.title =
      "Paired tests of Task Success between correction configurations: trial-level sign-flip "
      "permutation test, Holm-adjusted.";
  t.header = {{{"VLM"},
               {"Set"},
               {"Variant"},
               {"A"},
               {"B"},
               {"Trials"},
               {"Steps"},
               {"A only"},
               {"B only"},
               {"Both"},
               {"Neither"},
               {"A - B (pp)"},
               {"Sign-flip p"},
               {"Holm p"},
               {"Test"}}};
  t.align = "lllll" + std::string(9, 'c') + "l";
  const std::vector<PairedTest> tests = ComputePairedTests(run);
  for (const PairedTest& p : tests) {
    t.rows.push_back(
        {{VlmName(p.vlm_config, p.synthetic)},
         {p.scenario_set},
         {p.variant},
         {store::CorrectionModeName(p.a)},
         {store::CorrectionModeName(p.b)},
         {std::to_string(p.trials)},
         {std::to_string(p.pairs)},
         {std::to_string(p.a_only)},
         {std::to_string(p.b_only)},
         {std::to_string(p.both)},
         {std::to_string(p.neither)},
         {Fmt("%+.1f", 100 * p.difference)},
         {Fmt("%.4g", p.test.p)},
         {Fmt("%.4g", p.p_holm)},
         {p.test.exact ? "exact" : "Monte Carlo, " + std::to_string(p.test.draws) + " draws"}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no paired correction configurations", 15}});
  t.notes.push_back(
      "Trials: the same scenario, trial and seed played under A and B; Steps: the steps counted "
      "under "
      "both (infrastructure errors left out). The test keeps the steps of a trial together: "
      "its statistic is the sum over trials of A's task successes minus B's, and under H0 each "
      "trial's difference is as likely negated (a clustered sign-flip permutation test, "
      "two-sided). Exact over all 2^m sign patterns of the m trials with a nonzero difference "
      "when m <= 20; else 100000 seeded draws, p = (1 + hits) / (1 + draws).");
  t.notes.push_back("Holm p: Holm's step-down adjustment over the " + std::to_string(tests.size()) +
                    " tests of this table (the family).");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildFailureCauses(const RunData& run, bool any_synthetic) {
  // per cell of the paper variant (every set but the adversarial checks), cause -> steps
  std::map<std::string, std::map<std::tuple<int, std::string, int>, std::map<StepCause, int>>>
      by_set;
  std::map<std::string, bool> synthetic;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (c.scenario_set == "adversarial" || c.variant != PaperVariant(run, c.scenario_set)) continue;
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
    auto& counts = by_set[c.scenario_set]
                         [{PaperOrder(c.vlm_config), c.vlm_config, Table3RowIndex(c.corrections)}];
    for (const StepRow& s : e.steps) {
      if (const auto cause = RootCause(e, s)) ++counts[*cause];
    }
  }
  Table t;
  t.id = "failure_causes";
  t.title = "The root cause of every failed step, per Table 3 / Table 1 cell.";
  t.header = {{{"vlm"}, {"corrections"}, {"scenario_set"}, {"cause"}, {"steps"}}};
  t.align = "llllc";
  for (const auto& [set, cells] : by_set) {
    for (const auto& [cell, counts] : cells) {
      const auto& [order, vlm, row] = cell;
      for (const auto& [cause, steps] : counts) {
        t.rows.push_back({{VlmName(vlm, synthetic[vlm])},
                          {store::CorrectionModeName(kTable3Rows[row])},
                          {set},
                          {StepCauseName(cause)},
                          {std::to_string(steps)}});
      }
    }
  }
  if (t.rows.empty()) t.rows.push_back({{"no failed steps", 5}});
  t.notes.push_back(
      "A failed step is one that is not a Task Success; each gets exactly one cause, by the "
      "first rule that applies (docs/ARCHITECTURE.md, report): infrastructure (left out of "
      "the denominators), not_reached (after an earlier failure ended the episode), "
      "infeasible_step (fewer than three candidates satisfying the instruction, or the "
      "asked-for tool missing or held: the harness_checks table counts them), "
      "unexecutable_selection, "
      "selection_failure_valid_rejected / _invalid_rejected (SelectionFailure after rejections "
      "of which at least one / none was of a valid selection), external_false_negative (a "
      "successful execution rejected until ExecutionFailure), external_false_positive (a "
      "failed execution accepted), wrong_selection_executed, execution_failed:<fault> (a valid "
      "selection whose execution failed: no_hold, drop, collision, ik, no_plan, "
      "wrong_candidate, off_target, other).");
  t.notes.push_back(
      "Per cell, the counts without infrastructure sum to the cell's failed steps (Steps minus "
      "Task successes in the metrics table); cells without failed steps have no rows.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace replanbench::report::internal
