// A hand-made RunData for the report's unit tests: one configuration per call of AddCell, one
// episode per trial, steps given as a string of outcomes ('S' success, 'E' execution failure
// with a stored failure kind, '.' not reached).
#pragma once

#include <string>

#include "replanbench/report/metrics.h"

namespace replanbench::report::testing {

inline ConfigRow AddCell(RunData* run, const std::string& vlm, store::CorrectionMode mode,
                         const std::string& set = "table3") {
  ConfigRow c;
  c.key = vlm + "|" + store::CorrectionModeName(mode) + "|" + set + "|0|paper";
  c.vlm_config = vlm;
  c.scenario_set = set;
  c.variant = "paper";
  c.corrections = mode;
  c.synthetic = vlm.rfind("synthetic:", 0) == 0;
  run->configs[c.key] = c;
  return c;
}

inline void AddEpisode(RunData* run, const ConfigRow& c, int trial, const std::string& steps,
                       FailureKind kind = FailureKind::kNoPlan) {
  EpisodeRow e;
  e.config_key = c.key;
  e.scenario_id = c.scenario_set + "/trial_" + std::to_string(trial);
  e.key = c.key + "/" + e.scenario_id + "#0";
  e.trial = 0;
  e.task = "fixation";
  e.num_steps = static_cast<int>(steps.size());
  e.outcome = store::Outcome::kSuccess;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i] == '.') {
      StepRow missing;
      missing.step_index = static_cast<int>(i) + 1;
      e.steps.push_back(missing);
      continue;
    }
    store::StepRecord s;
    s.episode_key = e.key;
    s.step_index = static_cast<int>(i) + 1;
    s.category = "position_adjustment";
    s.funnel.plannable = 12;
    const bool ok = steps[i] == 'S';
    s.outcome = ok ? store::Outcome::kSuccess : store::Outcome::kExecutionFailure;
    s.judge_task_success = ok;
    s.judge_selection_valid = true;
    s.final_selection = {"1", "2", "3"};
    store::AttemptRecord a;
    a.format_valid = a.executed = true;
    a.execution_ok = ok;
    a.failure_kind = ok ? FailureKind::kNone : kind;
    a.judge_task_success = ok;
    a.judge_selection_valid = a.truth_selection_consistent = true;
    a.truth_execution_succeeded = ok;
    s.attempts.push_back(a);
    if (!ok) e.outcome = store::Outcome::kExecutionFailure;
    e.steps.emplace_back(std::move(s));
  }
  run->statuses.push_back({e.key, c.key, e.scenario_id, e.trial, true});
  run->episodes.push_back(std::move(e));
}

}  // namespace replanbench::report::testing
