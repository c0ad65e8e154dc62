// The external checker's false negatives: per cell with External Correction, its
// ExecutionFailures split by what the External Correction Model rejected.
#include <map>
#include <tuple>

#include "table_parts.h"

namespace replanbench::report::internal {

namespace {

using store::ExternalVerdict;

// the rejected executions of one step: judged successful (false negatives) or failed
struct Rejections {
  int successful = 0;
  int failed = 0;
};

Rejections StepRejections(const StepRow& s) {
  Rejections r;
  for (const AttemptRow& a : s.attempts) {
    if (!a.executed || a.external_verdict != ExternalVerdict::kNo) continue;
    if (a.truth_execution_succeeded.value_or(false)) {
      ++r.successful;
    } else {
      ++r.failed;
    }
  }
  return r;
}

struct Counts {
  int execution_failures = 0;
  int with_false_negative = 0;  // at least one successful execution rejected
  int final_successful = 0;     // ... and the judge finds the step's final state successful
  int only_successful = 0;      // ... and every rejected execution had succeeded
  int real = 0;                 // no successful execution was rejected
  int recovered = 0;            // Task Successes after at least one false negative
  int false_negatives = 0;      // rejected successful executions, every step of the cell
};

}  // namespace

Table BuildExternalFalseNegatives(const RunData& run, bool any_synthetic) {
  // (paper order, VLM, set, variant, before image, Table 3 row) -> counts
  using Key = std::tuple<int, std::string, std::string, std::string, std::string, int>;
  std::map<Key, Counts> cells;
  std::map<std::string, bool> synthetic;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (c.scenario_set == "adversarial") continue;
    if (c.corrections != CorrectionMode::kExternal && c.corrections != CorrectionMode::kFull) {
      continue;
    }
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
    Counts& n = cells[{PaperOrder(c.vlm_config), c.vlm_config, c.scenario_set, c.variant,
                       c.before_image, Table3RowIndex(c.corrections)}];
    for (const StepRow& s : e.steps) {
      if (!s.recorded || e.InfraStep(s)) continue;
      const Rejections r = StepRejections(s);
      n.false_negatives += r.successful;
      if (s.outcome == Outcome::kSuccess && StepTaskSuccess(s) && r.successful > 0) ++n.recovered;
      if (s.outcome != Outcome::kExecutionFailure) continue;
      ++n.execution_failures;
      if (r.successful == 0) {
        ++n.real;
        continue;
      }
      ++n.with_false_negative;
      if (s.judge_task_success.value_or(false)) ++n.final_successful;
      if (r.failed == 0) ++n.only_successful;
    }
  }
  Table t;
  t.id = "external_false_negatives";
  t.title =
      "The External Correction Model's false negatives: each cell's ExecutionFailures by what "
      "it rejected.";
  t.header = {{{"VLM"},
               {"Set"},
               {"Variant"},
               {"Before image"},
               {"Corrections"},
               {"ExecutionFailures"},
               {"With a false negative"},
               {"of which final state successful"},
               {"of which every rejected move successful"},
               {"Without (real failures)"},
               {"Successes after a false negative"},
               {"False negatives"}}};
  t.align = "lllll" + std::string(7, 'c');
  for (const auto& [key, n] : cells) {
    const auto& [order, vlm, set, variant, before, row] = key;
    t.rows.push_back({{VlmName(vlm, synthetic[vlm])},
                      {set},
                      {variant},
                      {before},
                      {store::CorrectionModeName(kTable3Rows[row])},
                      {std::to_string(n.execution_failures)},
                      {std::to_string(n.with_false_negative)},
                      {std::to_string(n.final_successful)},
                      {std::to_string(n.only_successful)},
                      {std::to_string(n.real)},
                      {std::to_string(n.recovered)},
                      {std::to_string(n.false_negatives)}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no cell with External Correction", 12}});
  t.notes.push_back(
      "Per cell with External Correction (w/o Internal and Full), steps scored as in Table 3 "
      "(an episode ends at its first failure), infrastructure errors left out. An "
      "ExecutionFailure is a step whose executions the External Correction Model rejected "
      "loop.max_external_failures times. With a false negative: at least one of the rejected "
      "executions had succeeded by the judge (ground truth), the steps failure_causes names "
      "external_false_negative; of those, the ones whose final state the judge finds "
      "successful (the move was done, the checker kept saying NO) and the ones whose every "
      "rejected execution had succeeded. Without: every rejected execution had failed (a real "
      "failure). Successes after a false negative: steps that still ended in a Task Success "
      "after at least one. False negatives: every NO on a successful execution in the cell.");
  t.notes.push_back(
      "Before image: the loop.before_image rule the cell ran under. replace (Algorithm 1, "
      "x_{t+1} <- x_new): a retry after a false negative compares two images of the "
      "finished move; keep_initial: the External Correction Model also sees the step's "
      "initial image; initial_only: it sees the step's initial image instead.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace replanbench::report::internal
