// `replanbench ablate --grid FILE --plan`: what a grid will cost before it runs. Per VLM
// configuration: model calls (minimum: one attempt per step; expected: from the synthetic
// profile's rates, else the paper's ~1.2 attempts per step), expected tokens, cost from the
// grid's `pricing`, and time kept apart by kind: a real model's API time (the paper's per-role
// latency), a synthetic profile's modelled latency (never slept), none for a built-in model.
// The wall time is the harness's CPU time (a per-step constant for the environment, physics
// mode and memo, measured on the bench host) over min(--jobs, cores) plus the real models' API
// time over the request concurrency. Estimates, labelled so; nothing is run.
//
// Units: tokens, US dollars, seconds. Pure function of its arguments: thread-safe; the grid's
// errors are its loader's (grid.h).
#pragma once

#include <string>
#include <vector>

#include "replanbench/ablate/grid.h"
#include "replanbench/env/registry.h"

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
  bool built_in = false;          // oracle or synthetic: no API call is made
  double modelled_latency_s = 0;  // synthetic: the profile's latencies, summed (never slept)
  double api_time_s = 0;          // a real model: the expected latencies of every call
  double wall_s = 0;              // api_time_s / request concurrency (0 when built in)
};

// Where the run plays and how many cores it has: the harness's CPU time per judged step.
struct PlanOptions {
  int jobs = 1;
  int max_in_flight = 0;
  env::EnvKind env = env::EnvKind::kMujoco;  // the grid's, or --env
  skills::PhysicsMode physics = skills::PhysicsMode::kHybrid;
  bool reuse = true;  // the execution and capture memo (--no-reuse turns it off)
  int cores = 1;      // cores the workers share (the host's)
};

struct Plan {
  std::vector<VlmPlan> vlms;
  int jobs = 1;
  int max_in_flight = 0;
  int concurrency = 1;    // min(jobs, max_in_flight or jobs)
  int cpu_parallel = 1;   // min(jobs, cores)
  int steps = 0;          // judged steps of every episode
  double cpu_step_s = 0;  // the harness's CPU time per judged step (constant, see cpu_basis)
  std::string cpu_basis;
  double cpu_s = 0;   // steps * cpu_step_s
  double wall_s = 0;  // cpu_s / cpu_parallel + the real models' API time / concurrency
  double cost_usd = 0;
};

Plan MakePlan(const Grid& grid, const ScenarioLibrary& library, const PlanOptions& options);
std::string FormatPlan(const Plan& plan);

// Thresholds above which a plan is worth a second look before it runs.
struct PlanLimits {
  double warn_cost_usd = 100;  // expected cost, US dollars
  double warn_hours = 24;      // expected wall time, hours
};
// One "warning: ..." line per exceeded limit (empty when the plan is within both).
std::vector<std::string> PlanWarnings(const Plan& plan, const PlanLimits& limits);

}  // namespace replanbench::ablate
