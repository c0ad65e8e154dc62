// The recorder: turns the loop's records of one episode (algorithm.h) into the results
// database's rows (store/records.h) and writes them, one transaction per step, with the images
// the step references. Private to the loop module; the episode runner owns one per episode.
//
// Every store::StepRecord of an episode is built by StepRow, whether the step was played
// (OnStep) or not (RecordUnplayedSteps: the episode ended before anything could be played). A
// failed store write throws StoreError (common/error.h), which the runner turns into the
// episode's InfraError; a SimError from the environment's judge propagates the same way. Steps
// rebuilt from the database (a step-level resume, `recorded`) are compared with their record
// instead of written: ReplayDiverged when they differ. One Recorder per episode, on the
// episode's thread; the Store locks itself.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/environment.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/store/records.h"
#include "replanbench/store/store.h"

namespace replanbench::loop {

// The episode's outcome: the first failed step's outcome, else Success.
store::Outcome EpisodeOutcome(const std::vector<store::Outcome>& steps);

class Recorder : public EpisodeListener {
 public:
  // `environment` (the judge of the truth columns and the funnel counts) may be null when
  // nothing will be played (RecordUnplayedSteps only); `store` may be null (nothing written).
  // Everything referenced outlives the recorder. `recorded`: the finished steps of a continued
  // episode (steps 1..n), or null.
  Recorder(const Scenario& scenario, const LoopOptions& options, const Environment* environment,
           CallLog& calls, store::Store* store, std::string episode_key,
           const std::function<void(const AttemptLine&)>& printer, EpisodeResult* result,
           const std::vector<store::StepRecord>* recorded = nullptr);

  void OnAttempt(const AttemptRecord& a) override;
  void OnStep(const StepRecord& s, const ReasoningContext& context) override;

  // Records every judged step of the scenario as InfraError with `error` (nothing was played:
  // an empty candidate set, or a world that could not be made) and `funnel`.
  void RecordUnplayedSteps(const Funnel& funnel, const std::string& error);

 private:
  using Clock = std::chrono::steady_clock;
  // the one place a step row starts: key, index, instruction, category, expectation
  store::StepRecord StepRow(int step) const;
  // counts the step into the result and commits it
  void Commit(const store::StepRecord& r, bool task_success);
  std::optional<store::ImageRef> Put(const Frame& f, const char* kind);
  // the step (0-based) is one of the recorded ones being rebuilt
  bool Replayed(int step) const { return recorded_ && step < static_cast<int>(recorded_->size()); }

  const Scenario& scenario_;
  const LoopOptions& options_;
  const Environment* env_;
  CallLog& calls_;
  store::Store* store_;
  std::string episode_key_;
  const std::function<void(const AttemptLine&)>& printer_;
  EpisodeResult* result_;
  const std::vector<store::StepRecord>* recorded_;
  std::string mark_utc_;
  Clock::time_point mark_;
  std::vector<store::AttemptRecord> attempts_;
  std::map<int, store::ImageRef> images_;
};

}  // namespace replanbench::loop
