// The motion of a stored attempt, replayed from the run's seeds and stored inputs.
//
// A run stores no motion: an attempt is an execution of the simulated cell that depends on
// seeds only (docs/ARCHITECTURE.md, determinism). ReplayEpisode plays the episode again, as a
// step-level resume rebuilds one (loop/resume.h): a fresh MuJoCo environment with the run's
// physics, camera and image size, reuse off, each recorded step answered from the database
// (no model is called; a call the record does not hold is a divergence), while a
// MotionRecorder (motion.h) keeps the cell's positions during each execution asked for. The
// replay must end where the run did: every replayed step must equal its record
// (loop::StepDifference: outcomes, attempts, selections, verdicts, judges, context) and every
// replayed after image must equal the stored picture pixel for pixel (the render of the whole
// simulator state). Otherwise the replay is refused with an error naming the step and attempt
// and what differs, never a different video. bench/RESULTS.md measures what a replay costs.
//
// Errors: an episode that cannot be replayed faithfully is the returned error: an unknown
// episode or a missing scenario file (kNotFound); a scenario changed since the run, an
// environment other than the simulated cell, an adversarial check, a divergence (kInvalid); an
// unreadable stored picture (kIo). A bad request (fps) and damaged options are InputErrors, a
// database read failure a StoreError, a simulator failure a SimError.
// Threads: one replay per thread at a time (its recorder observes the calling thread).
#pragma once

#include <string>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/image.h"
#include "replanbench/store/reader.h"
#include "replanbench/store/store.h"

namespace replanbench::video {

struct ReplayRequest {
  std::string episode;  // the episode key (store::EpisodeRecord::Key)
  int step = 0;         // 1-based; 0: every step
  int attempt = 0;      // 1-based; 0: every executed attempt of the step(s)
  std::string camera = "webcam";
  int width = 320;  // px of the frames drawn
  int height = 240;
  double fps = 10;  // frames per second of simulated time
};

// The frames of one executed attempt, from the state before the execution to the one after.
struct AttemptMotion {
  int step = 0;     // 1-based
  int attempt = 0;  // 1-based
  std::vector<Image> frames;
};

// Replays the episode of `db` and returns the motion of each executed attempt asked for, in
// order (steps, then attempts): empty when none of them executed (or moved anything). An
// isolated adversarial check (a forged input, loop/adversarial.h) is not replayed (an error).
Result<std::vector<AttemptMotion>> ReplayEpisode(store::Store& db, const ReplayRequest& request);
// The same with the run already read (store::ReadRun of `db`), for several episodes.
Result<std::vector<AttemptMotion>> ReplayEpisode(store::Store& db, const store::StoredRun& run,
                                                 const ReplayRequest& request);

}  // namespace replanbench::video
