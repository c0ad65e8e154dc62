// loop::RunScenarios in parallel threads, for `replanbench run --jobs N`: the same run
// directory, rows and resume rules (step-level resume, input checks, `replay_changed`), with one
// model factory per thread (make_models is called once per worker) and one Environment per episode.
// Episode seeds derive from the run seed and the scenario, never from the thread, so the database
// is the same for any `jobs` (CanonicalDump without the runs row, whose provenance records the
// thread count).
//
// Errors: as loop::RunScenarios; --jobs < 1 is an InputError.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "replanbench/loop/episode_runner.h"

namespace replanbench::ablate {

using ModelFactoryMaker = std::function<std::unique_ptr<loop::ModelFactory>()>;

// Episodes come back in scenario order whatever the number of jobs. `printer` is called under a
// lock (attempt lines of parallel episodes interleave). An exception in one worker stops the
// others after their current episode and is rethrown. When `stop` turns true, no episode is
// begun after those in progress (the episodes never begun keep an empty episode_key).
loop::RunSummary RunScenariosParallel(const std::vector<loop::Scenario>& scenarios,
                                      const loop::RunConfig& config,
                                      const loop::EnvironmentFactory& environments,
                                      const ModelFactoryMaker& make_models,
                                      const std::filesystem::path& out, bool resume, int jobs,
                                      std::function<void(const loop::AttemptLine&)> printer = {},
                                      bool replay_changed = false,
                                      const std::atomic<bool>* stop = nullptr);

}  // namespace replanbench::ablate
