// The isolated adversarial check of a scenario with an "adversarial" block (scenario.h): one
// attempt of one instruction whose input is forged by the environment, so that the checker
// should answer NO. The internal check is shown a forged selection (o_target); the external
// check is shown the state after a forged execution. The step's judge is whether the checker
// detected the forgery ("detected" / "missed").
//
// It plays beside RunAlgorithm1 (algorithm.h) and reports through the same EpisodeListener, so
// the episode runner records both the same way. Errors: a failed model call ends the attempt as
// kModelError (a Result, as in Algorithm 1); a SimError from the environment propagates to the
// runner. Not thread-safe; one call per episode.
#pragma once

#include <vector>

#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"

namespace replanbench::loop {

struct AdversarialDeps {
  Forger* forger = nullptr;             // the forged selection or execution
  ImageSource* images = nullptr;        // x_t, and x_new after a forged execution
  GroundTruth* truth = nullptr;         // the step's expectation and the recorded truth
  InternalChecker* internal = nullptr;  // needed for Adversarial::Check::kInternal
  ExternalChecker* external = nullptr;  // needed for Adversarial::Check::kExternal
  EpisodeListener* listener = nullptr;  // optional
};

// Plays the check of `scenario` (which must have an adversarial block) over `candidates` (O in
// prompt order) and returns its one step, whose outcome is kSuccess, or kModelError when the
// checker's call failed.
StepRecord RunAdversarialCheck(const Scenario& scenario, const std::vector<Candidate>& candidates,
                               const AdversarialDeps& deps);

// The loop options a check is recorded under: the corrections that consist of the checked one.
LoopOptions AdversarialRecordOptions(const LoopOptions& options, const Adversarial& adversarial);

}  // namespace replanbench::loop
