// Scenario certification: does every step of a scenario offer enough candidates that satisfy
// its instruction (at least `min_valid`, 3 for the strict Selection Success) along the path the
// oracle (vlm/perfect_model.h) takes, and is the oracle's prompt-only answer valid? The
// environment is made exactly as a run makes it (the same episode seed, so the same O); the
// grasp then moves to the oracle's first choice without physics (the kinematic successor).
// Adversarial cases also need their forged selection to be inconsistent (docs: env).
//
// Threads: one call per episode, each with its own environment. Errors: a scenario the
// environment cannot play is an InputError; a simulator failure a SimError; an infeasible step
// is a result (EpisodeCertificate), not an error.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"

namespace replanbench::env {

struct CertifyOptions {
  int min_valid = 3;  // satisfying candidates a fixation step must offer
  int trial = 0;      // the repetition index of the episode key (RunConfig::trial)
};

struct StepCertificate {
  int step = 0;  // 0-based
  std::string instruction;
  int offered = 0;           // candidates in O (fixation) or tools
  int valid_candidates = 0;  // of them, those that satisfy the instruction from the path's state
  bool feasible = false;
  std::vector<std::string> oracle_choice;  // what the oracle answered at this state
  bool oracle_valid = false;               // every id of its answer satisfies the instruction
  std::string detail;                      // why a step is infeasible, or the path's state
};

struct EpisodeCertificate {
  std::string scenario_id;
  std::string scenario_file;
  std::uint64_t run_seed = 0;
  std::uint64_t episode_seed = 0;
  std::string backend;  // the factory's Backend()
  std::vector<StepCertificate> steps;
  // Infeasible steps (0 for a certified episode).
  int Infeasible() const;
};

// Certifies one scenario for one run seed in `environments`. Throws InputError for a scenario
// the environment cannot play (as a run would).
EpisodeCertificate CertifyEpisode(const loop::Scenario& scenario,
                                  const loop::EnvironmentFactory& environments,
                                  std::uint64_t run_seed, const CertifyOptions& options = {});

}  // namespace replanbench::env
