// Options of Algorithm 1: the correction configuration, the choices where the paper is loose and
// the ablatable options beyond the paper. Every run records them all in its provenance (ToJson).
//
// Plain values: thread-safe to read. Errors: the Parse* functions return nullopt for a name that
// does not exist (the CLI and the grid loader report it as an InputError).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "replanbench/store/records.h"

namespace replanbench::loop {

// Which correction modules are on (Table 3's rows): the store's enum, one name table.
using Corrections = store::CorrectionMode;
// "none", "internal", "external", "full".
inline const char* CorrectionsName(Corrections c) { return store::CorrectionModeName(c); }
inline std::optional<Corrections> ParseCorrections(std::string_view s) {
  return store::ParseCorrectionMode(s);
}
inline bool InternalOn(Corrections c) {
  return c == Corrections::kInternal || c == Corrections::kFull;
}
inline bool ExternalOn(Corrections c) {
  return c == Corrections::kExternal || c == Corrections::kFull;
}

// What follows a SelectionFailure / ExecutionFailure (or any other failed step).
enum class AfterFailure {
  kEndEpisode,  // Algorithm 1 returns: the episode ends and its remaining steps count as failed
  kContinue,    // go on with the next instruction (context and counters as they are / reset)
};
const char* AfterFailureName(AfterFailure a);  // "end_episode", "continue"
std::optional<AfterFailure> ParseAfterFailure(std::string_view s);

// What an unexecutable selection (unparsable answer, wrong count, id outside O) does when
// internal correction is off (with it on, format validation rejects it and e_logic follows).
enum class Unexecutable {
  kNoOp,      // Algorithm 1 as written: o_target is stored, nothing moves, x_new is captured,
              // the external check (if on) judges the unchanged scene
  kFailStep,  // the step ends at once as failed (outcome kUnexecutable)
};
const char* UnexecutableName(Unexecutable u);  // "no_op", "fail_step"
std::optional<Unexecutable> ParseUnexecutable(std::string_view s);

// Which image the External Correction Model gets as "before" on a retry.
enum class BeforeImage {
  kReplace,      // the paper: x_{t+1} <- x_new, so a retry's before image is the last after image
  kKeepInitial,  // the paper's suggestion (Discussion): the step's initial image as well as x_t
  kInitialOnly,  // the step's initial image instead of x_t
};
const char* BeforeImageName(BeforeImage b);  // "replace", "keep_initial", "initial_only"
std::optional<BeforeImage> ParseBeforeImage(std::string_view s);

// A second view sent to the External Correction Model beside the webcam's images.
enum class SecondView {
  kNone,
  kHead,  // the robot's head camera (head_left): the same moments seen from above the bench
};
const char* SecondViewName(SecondView v);                       // "none", "head"
std::optional<SecondView> ParseSecondView(std::string_view s);  // nullopt: unknown

struct LoopOptions {
  Corrections corrections = Corrections::kFull;
  // Section 3.2/3.3: three rejections, three consecutive physical failures.
  int max_internal_rejections = 3;
  int max_external_failures = 3;
  AfterFailure after_failure = AfterFailure::kEndEpisode;
  Unexecutable unexecutable = Unexecutable::kNoOp;
  BeforeImage before_image = BeforeImage::kReplace;
  // The paper's external model gets the instruction only; true adds the rendered context.
  bool external_sees_history = false;
  // Beyond the paper (grip): the External Correction Model also reads the gripper's own
  // measurements of the execution (pad force, slip during the worker's action) as text.
  bool external_grip_measurements = false;

  // Beyond the paper. The loop core only records these; the episode runner applies them.
  bool annotate_images = false;        // labels on the end-effectors and the target
  bool shuffle_candidates = false;     // candidate order shuffled per episode seed
  bool occlusion_free_render = false;  // diagnostic render with the arms see-through
  SecondView second_view = SecondView::kNone;
};

// Every option by name, for provenance and the run configuration echo.
nlohmann::json ToJson(const LoopOptions& options);

}  // namespace replanbench::loop
