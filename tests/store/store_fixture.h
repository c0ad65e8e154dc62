// Builders of small, deterministic records for the store and report tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "replanbench/store/records.h"
#include "replanbench/store/store.h"

namespace replanbench::store::testing {

// A fresh, empty directory under the test's temporary folder.
std::filesystem::path FreshDir(const std::string& name);

RunRecord MakeRun(const std::string& run_id = "test-run", const std::string& grid = "grid-a");

EpisodeRecord MakeEpisode(const std::string& vlm, CorrectionMode mode, const std::string& set,
                          const std::string& scenario, int trial, int num_steps = 5);

// A step with `attempts` attempts: the first attempts-1 rejected by the internal checker,
// the last accepted, executed and verified. `success` sets the judge's verdict.
StepRecord MakeStep(const EpisodeRecord& e, int step_index, int attempts, bool success,
                    const std::string& category = "position_adjustment");

// Plays a whole episode (begin, steps 1..num_steps, finish).
void PlayEpisode(Store& store, const EpisodeRecord& e);

// The integer a query gives (a failed query is a test failure and -1).
std::int64_t Count(Store& s, const std::string& sql);

// The whole file, "" when it cannot be read.
std::string ReadFile(const std::filesystem::path& p);

}  // namespace replanbench::store::testing
