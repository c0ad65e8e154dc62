// The ablation driver: plays every episode of a grid (grid.h) through the episode runner into
// one results database, in --jobs threads (workers.h), with progress and an ETA, resumable.
// Every episode's seeds derive from (run seed, configuration, scenario), never the thread or
// the order, so the rows are the same for any --jobs (store's CanonicalDump compares them).
//
// Threads: each worker has its own model clients (one VlmModelFactory per VLM per thread) and
// one Environment per episode; the Store serialises the writes; a cassette being recorded needs
// --jobs 1. Errors: bad options and a wrong run directory are InputErrors before anything runs;
// a simulator or database failure of one episode is its InfraError; an exception a worker
// cannot contain stops the others after their episodes and is rethrown.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "replanbench/ablate/grid.h"
#include "replanbench/env/registry.h"
#include "replanbench/loop/environment.h"
#include "replanbench/store/records.h"
#include "replanbench/vlm/client.h"

namespace replanbench::ablate {

struct AblateOptions {
  std::filesystem::path out;                 // run directory: run.sqlite + images/
  bool resume = false;                       // continue an interrupted run in `out`
  bool replay_changed = false;               // resume: replay the episodes whose inputs changed
  int jobs = 1;                              // worker threads
  Shard shard;                               // this process's shard of the grid
  std::optional<env::EnvKind> env_override;  // nullopt: the grid's env
  // the cell's settings (physics mode, reuse); `kind` is taken from the grid or env_override
  env::EnvironmentOptions world;
  vlm::ClientOptions client;  // cassette, record mode, request dumps
  // Set from another thread or a signal handler to stop after the episodes in progress.
  const std::atomic<bool>* stop = nullptr;
};

// One finished episode, for progress output.
struct Progress {
  int done = 0;   // episodes finished or skipped so far (this shard)
  int total = 0;  // episodes of this shard
  int steps_done = 0;
  int steps_total = 0;
  double elapsed_s = 0;
  double eta_s = 0;  // remaining, extrapolated from the steps played this session
  const WorkUnit* unit = nullptr;
  const Grid* grid = nullptr;  // the grid the unit belongs to
  std::string outcome;         // store::OutcomeName of the episode, or "skipped"
  int steps = 0;               // judged steps of the episode
  int steps_success = 0;
};

struct AblateSummary {
  int grid_units = 0;   // episodes in the whole grid
  int shard_units = 0;  // episodes of this shard
  int played = 0;
  int skipped = 0;           // complete in an earlier session (resume)
  int discarded = 0;         // incomplete episodes replayed from their first step
  int continued = 0;         // incomplete episodes continued from their first open step
  int replayed_changed = 0;  // complete episodes replayed because their inputs changed
  int infra_errors = 0;      // episodes that ended in an infrastructure error (not results)
  std::map<std::string, int> infra_reasons;  // error text -> episodes
  int steps = 0;
  int steps_success = 0;
  double wall_s = 0;
  // CPU seconds of this grid's episodes on the worker threads (with several grids in one
  // process: what this grid adds to the others, given what the memo has from them)
  double cpu_s = 0;
  bool interrupted = false;
  std::string run_id;
  long executions_run = 0;     // mujoco: executions played (and kept for reuse)
  long executions_reused = 0;  // mujoco: executions taken over (same key)
  long captures_made = 0;      // mujoco: captures rendered (and kept for reuse)
  long captures_reused = 0;    // mujoco: captures taken over (same key)
};

// Plays the grid. Without `resume` an existing database in `out` is an InputError; with it,
// the grid must be the one the run was made with (grid hash), complete episodes are skipped,
// incomplete ones (interrupted, or ended in an infrastructure error) continue from their first
// unfinished step, and episodes whose inputs changed are refused unless `replay_changed`
// (loop::PlanResume). A second writer on `out` is refused (store::WriterLock). `progress` is called
// under a lock after each episode.
AblateSummary RunAblation(const Grid& grid, const ScenarioLibrary& library,
                          const AblateOptions& options,
                          const std::function<void(const Progress&)>& progress = {});

// One grid of RunAblations and the run directory it is played into.
struct GridJob {
  const Grid* grid = nullptr;
  const ScenarioLibrary* library = nullptr;
  std::filesystem::path out;
};

// Plays several grids in one process, each into its own database (`jobs[i].out`;
// `options.out` is not used), as RunAblation would play each alone: the rows of every run are
// the same. The grids share one environment factory per world backend, and a trial group takes
// every grid's episodes of one (seed, scenario), so what they share (the same execution from
// the same state under configurations of several grids) is played once (env/memo.h). The
// groups come in the first grid's order, the ones it lacks after them. Two grids with one run
// directory are an InputError. Returns one summary per grid; the execution and capture counts
// and the wall time are the whole process's, in each.
std::vector<AblateSummary> RunAblations(const std::vector<GridJob>& jobs,
                                        const AblateOptions& options,
                                        const std::function<void(const Progress&)>& progress = {});

// Formats seconds as "1:05:09" / "4:07".
std::string FormatDuration(double seconds);

}  // namespace replanbench::ablate
