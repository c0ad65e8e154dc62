// Resuming a run: each episode's input hashes (store::EpisodeRecord::inputs: "scenario:<file>",
// the parsed JSON; "prompt:<template>"; "profile:<name>" or "vlm:<name>", the JSON entry; the
// environment's inputs), which stored episodes a resume skips, continues, replays or drops, and
// the models that answer a continued episode's recorded steps (docs/ARCHITECTURE.md, loop).
//
// Threads: PlanResume writes the store (which locks itself); ReplayModels belong to one episode.
// Errors: changed inputs, removed scenarios or a database that does not match the run are
// InputErrors; a database that cannot be read while planning the resume is a StoreError; a
// recorded step the replay does not reproduce is ReplayDiverged.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/store/records.h"
#include "replanbench/store/store.h"

namespace replanbench::loop {

// SHA-256 of a file's bytes; an InputError naming the file when it cannot be read.
std::string FileSha256(const std::filesystem::path& file);
// "scenario:<file relative to the source root>" of the scenario's file.
InputHashes ScenarioInputs(const Scenario& scenario);
// "profile:<name>" (synthetic) or "vlm:<name>" (a named configuration) of a --vlm name: the
// hash of its JSON entry in the profiles / configuration file, so editing another entry
// changes nothing.
InputHashes VlmInputs(const std::string& vlm, const std::filesystem::path& vlm_config = {});
// "prompt:<template>" of ModelFactory::PromptHashes().
InputHashes PromptInputs(const std::map<std::string, std::string>& prompt_hashes);

// The names whose hash differs between `stored` and `now`, or that only one of them has.
std::vector<std::string> ChangedInputs(const InputHashes& stored, const InputHashes& now);

// What a resume does with the episodes of the run it continues.
struct ResumePlan {
  std::set<std::string> completed;       // complete, inputs unchanged: skipped
  std::map<std::string, int> continued;  // incomplete: reopened, steps kept (continue after)
  int retried = 0;                       // of those, episodes that had ended in InfraError
  int replayed_changed = 0;              // discarded for changed inputs (--replay-changed)
  int discarded = 0;                     // incomplete with no step kept: played from the start
  int dropped = 0;  // stored episodes this run no longer plays, dropped (--replay-changed)
  std::vector<std::string> notes;  // one line per changed episode replayed
};

// Compares every stored episode that `episodes` (the rows the run will play) names: complete
// ones with unchanged inputs are skipped; incomplete ones ("running", or "failed" after an
// infrastructure error) are reopened for a step-level resume (store::Store::ReopenEpisode);
// ones whose inputs changed are an InputError naming `dir`, the changed inputs and how many
// episodes each affects, unless `replay_changed`, which discards exactly those episodes. Stored
// episodes that `episodes` does not name (a scenario removed or renamed) are an InputError
// listing them, unless `replay_changed`, which drops them.
// Nothing is written before the check passes.
ResumePlan PlanResume(store::Store& db, const std::vector<store::EpisodeRecord>& episodes,
                      bool replay_changed, const std::filesystem::path& dir);

// The kept steps of a continued episode (ResumePlan::continued names it), read from the store;
// nullopt for an episode that starts afresh.
std::optional<std::vector<store::StepRecord>> ContinuationOf(
    store::Store& db, const std::map<std::string, int>& continued, const std::string& key);

// A recorded step that the replay does not reproduce.
class ReplayDiverged : public std::runtime_error {
 public:
  ReplayDiverged(int step_index, const std::string& why)
      : std::runtime_error("step " + std::to_string(step_index) + ": " + why),
        step_index_(step_index) {}
  int step_index() const { return step_index_; }  // 1-based

 private:
  int step_index_;
};

// Models that answer the attempts of `recorded` (steps 1..n, as Store::ReadSteps returns them)
// from the stored answers and pass every later call to `live`. The recorded steps must outlive
// the models. A call the record does not hold throws ReplayDiverged.
struct ReplayedModels {
  std::unique_ptr<Selector> selector;
  std::unique_ptr<InternalChecker> internal;
  std::unique_ptr<ExternalChecker> external;
};
ReplayedModels ReplayModels(Selector* live_selector, InternalChecker* live_internal,
                            ExternalChecker* live_external,
                            const std::vector<store::StepRecord>* recorded);

// Compares a replayed step with the stored one (outcome, attempts, selections, verdicts, the
// judge, the context entries); "" when equal, else what differs.
std::string StepDifference(const store::StepRecord& stored, const store::StepRecord& replayed);

}  // namespace replanbench::loop
