// `replanbench ablate --grid FILE --plan`: what a grid will cost before it runs. Per VLM
// configuration: model calls (minimum: one attempt per step; expected: from the synthetic
// profile's rates, else the paper's ~1.2 attempts per step), expected prompt / completion /
// reasoning tokens (estimated: prompt characters / 4 plus tokens per image), cost from the
// grid's `pricing`, and the expected wall time at the given --jobs / --max-in-flight from the
// per-role latency (the profile's modelled latency, else the paper's 17.7 s selection, 13 s
// internal, 10 s external for o4-mini). Estimates, labelled so; nothing is run.
//
// Units: tokens, US dollars, seconds. Pure function of the grid and options: thread-safe; the
// grid's errors are its loader's (grid.h).
#pragma once

#include <string>
#include <vector>

#include "replanbench/ablate/grid.h"

namespace replanbench::ablate {

struct VlmPlan {
  std::string vlm;
  std::string model;  // model id (the pricing key, with the VLM name)
  bool synthetic = false;
  std::string attempts_basis;  // where the expected attempts per step come from
  std::string latency_basis;
  int episodes = 0;
  int steps = 0;
  double calls_min = 0;  // one attempt per step
  double calls_expected = 0;
  double prompt_tokens = 0;      // expected totals
  double completion_tokens = 0;  // visible answer + reasoning (OpenAI's convention)
  double reasoning_tokens = 0;
  bool priced = false;
  std::string price_key;  // the pricing entry used (VLM name, model id or profile)
  double cost_usd = 0;
  double model_time_s = 0;  // sum of the expected latencies of every call
  double wall_s = 0;        // model_time_s / effective concurrency
};

struct Plan {
  std::vector<VlmPlan> vlms;
  int jobs = 1;
  int max_in_flight = 0;
  int concurrency = 1;  // min(jobs, max_in_flight or jobs)
  double wall_s = 0;    // the VLM configurations one after another in one process
  double cost_usd = 0;
};

Plan MakePlan(const Grid& grid, const ScenarioLibrary& library, int jobs, int max_in_flight);
std::string FormatPlan(const Plan& plan);

// Thresholds above which a plan is worth a second look before it runs.
struct PlanLimits {
  double warn_cost_usd = 100;  // expected cost, US dollars
  double warn_hours = 24;      // expected wall time, hours
};
// One "warning: ..." line per exceeded limit (empty when the plan is within both).
std::vector<std::string> PlanWarnings(const Plan& plan, const PlanLimits& limits);

}  // namespace replanbench::ablate
