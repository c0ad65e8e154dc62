// Scenario certification: does every step of a scenario offer enough candidates that satisfy
// its instruction, along the path the oracle (the perfect model, vlm/perfect_model.h) takes?
//
//   KinematicEnvironmentFactory env;                       // or the MuJoCo cell's factory
//   EpisodeCertificate c = CertifyEpisode(scenario, env, /*run_seed=*/0);
//   if (c.Infeasible() > 0) ...                             // regenerate the scenario
//
// Per episode: the environment is made exactly as a run makes it (the same episode seed,
// DeriveSeed(run seed, scenario seed, "episode#<trial>"), so the same candidate set O, which
// Algorithm 1 takes once per episode). Then, step by step:
//  - fixation: the candidates of O that satisfy the step's expectation from the current grasp
//    (the environments' own rule, MakeCandidateFact: right sign, at least min_fraction of the
//    episode's travel range) are counted; the step is feasible with at least `min_valid` of
//    them (3: the paper's strict Selection Success needs three) and when the oracle's answer to
//    the step's rendered selection prompt is valid (a perfect model that reads only the prompt
//    must be able to succeed: positions print to the millimetre, so candidates within that
//    rounding of the minimum move can make it fail). The grasp moves to its first choice's point —
//    the *kinematic successor*: no physics runs. In the kinematic stand-in this is exactly what an
//    execution does; in the MuJoCo cell it assumes the regrasp ends on the candidate's TCP
//    point (tracking errors of a few mm are not modelled).
//  - tools: the asked-for tool (ExpectedToolFor) exists, is not the one held and is the oracle's
//    answer; the held tool then becomes the oracle's choice.
//  - adversarial cases additionally need the forged selection (internal checks) to be judged
//    inconsistent, so the checker has something to detect.
// The funnel is the only costly part (about 70 ms per MuJoCo episode; nothing is rendered).
//
// Threads: one call per episode, each with its own environment (the factory's Make is
// thread-safe). Errors: a scenario the environment cannot play is an InputError; a simulator
// failure is a SimError; an infeasible step is a result (EpisodeCertificate), not an error.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"

namespace replanbench::loop {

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
  std::string backend;  // "kinematic" | "mujoco"
  std::vector<StepCertificate> steps;
  // Infeasible steps (0 for a certified episode).
  int Infeasible() const;
};

// The candidates of O (fixation: facts of the current step that are valid) or the tools (the
// selection judge accepts them alone) that satisfy the current step of `env` from its start
// state, as recorded in steps.valid_candidates; nullopt where the environment states no
// candidate facts (fixation) or no tools (tool preparation).
std::optional<int> CountValidCandidates(const Environment& env, TaskKind task);

// Certifies one scenario for one run seed in `environments`. Throws InputError for a scenario
// the environment cannot play (as a run would).
EpisodeCertificate CertifyEpisode(const Scenario& scenario, const EnvironmentFactory& environments,
                                  std::uint64_t run_seed, const CertifyOptions& options = {});

}  // namespace replanbench::loop
