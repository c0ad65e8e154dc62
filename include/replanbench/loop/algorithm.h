// Algorithm 1 of the paper ("Replan Collaborative Task") over one episode, against small
// interfaces (Selector, InternalChecker, Executor, ImageSource, ExternalChecker, Judge,
// EpisodeListener) so that fakes, the simulator or anything else can drive it. RunAlgorithm1
// follows the paper's listing line by line (docs/ARCHITECTURE.md, loop, spells it out); a
// correction module that is off skips its block, and an unchecked execution counts as the
// step's Success marker.
//
// Threads: RunAlgorithm1 keeps its state in locals and the EpisodeRecord it returns; the
// interfaces passed in belong to that one episode. Errors: the model interfaces return a Result
// (a failed call ends the attempt as kModelError, the step's InfraError); a SimError or
// StoreError from the interfaces propagates to the episode runner. Nothing here catches.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/common/failure_kind.h"
#include "replanbench/common/grip.h"
#include "replanbench/common/image.h"
#include "replanbench/common/image_evidence.h"
#include "replanbench/loop/context.h"
#include "replanbench/loop/options.h"

namespace replanbench::loop {

enum class TaskKind { kFixation, kTools, kGrip };
const char* TaskKindName(TaskKind t);  // "fixation", "tools", "grip"

// One Action Target candidate o_i of O.
struct Candidate {
  std::string id;           // grasp candidate id ("7") or tool name
  std::string description;  // what the prompt lists for it
};

// A captured image. `index` is t at capture time for the x_t chain (0 = initial image).
struct Frame {
  int index = 0;
  std::string label;  // "initial", "step1.attempt0.after", ...
  std::shared_ptr<const Image> image;
  // What the pixels show (target, acting gripper), for the image evidence the harness measures
  // (common/image_evidence.h); null when the environment gives none.
  std::shared_ptr<const LabelMask> labels = nullptr;
  // The second view's picture of the same moment (loop option second_view); null without.
  std::shared_ptr<const Image> second_image = nullptr;
};

// The selection model's answer, o_target.
struct Selection {
  std::vector<std::string> ids;  // ranked, the first is executed first
  std::string reason;
  std::string raw;          // the model's raw answer text
  bool parsed = true;       // false: the answer could not be parsed into ids
  std::string parse_error;  // why, when !parsed
};

// A verification model's answer. An unparsable verdict counts as a failed check (not YES).
struct Verdict {
  bool yes = false;
  std::string reason;
  std::string raw;
  bool parsed = true;
};

struct FormatCheck {
  bool ok = true;
  std::string reason;  // the e_logic text when !ok
};

// Format validation of the Internal Correction Model (Section 3.2): the answer parsed, it holds
// exactly `count` distinct ids, and every id is inside O.
FormatCheck ValidateFormat(const Selection& selection, const std::vector<Candidate>& candidates,
                           int count);
// The grip task's format validation: the answer parsed, it holds exactly one id, the id is a grip
// setting (GripId) and the setting lies inside `limits` (CheckGripSetting's reason otherwise).
FormatCheck ValidateGripFormat(const Selection& selection, const GripLimits& limits);

// Ground-truth judgement from the simulator (never a model).
struct JudgeResult {
  bool ok = false;
  double measure = 0.0;  // e.g. fraction of travel along the instructed axis
  std::string detail;
};

struct SelectionRequest {
  TaskKind task = TaskKind::kFixation;
  int step = 0;
  int attempt = 0;
  const ReasoningContext* context = nullptr;  // l_current, current instruction included
  const std::vector<Candidate>* candidates = nullptr;
  const Frame* image = nullptr;  // x_t
};

struct InternalRequest {
  TaskKind task = TaskKind::kFixation;
  int step = 0;
  int attempt = 0;
  const std::string* instruction = nullptr;  // l
  const Selection* selection = nullptr;      // o_target
  const std::vector<Candidate>* candidates = nullptr;
  const Frame* image = nullptr;  // x_t
};

struct ExecuteRequest {
  TaskKind task = TaskKind::kFixation;
  int step = 0;
  int attempt = 0;
  const Selection* selection = nullptr;
  const std::vector<Candidate>* candidates = nullptr;
};

struct ExecutionResult {
  ExecutionResult() = default;
  // (a constructor, not an aggregate: the brace-initialised results leave physics_warnings out)
  ExecutionResult(bool e, std::string id, std::string d)
      : executed(e), executed_id(std::move(id)), detail(std::move(d)) {}
  bool executed = false;    // a motion ran to its end (it may still be wrong: faults, slips)
  std::string executed_id;  // the candidate that was executed (a fallback when the first failed)
  std::string detail;       // skill outcome, fault injected, planner status
  FailureKind failure_kind = FailureKind::kNone;  // why it did not do what was asked
  std::vector<std::string> physics_warnings;      // MuJoCo's warnings during the skills, in order
  // grip: what the played setting measured during the worker's action (unset for other tasks)
  std::optional<GripMeasurement> grip;
};

struct ExternalRequest {
  TaskKind task = TaskKind::kFixation;
  int step = 0;
  int attempt = 0;
  const std::string* instruction = nullptr;   // l
  std::vector<const Frame*> before;           // x_t (and/or the step's initial image)
  const Frame* after = nullptr;               // x_new
  const ReasoningContext* history = nullptr;  // set only with external_sees_history
  // grip: the gripper's measurements of the execution, set only with external_grip_measurements
  const GripMeasurement* grip = nullptr;
};

class Selector {
 public:
  virtual ~Selector() = default;
  // An error is a failed model call (transport, HTTP, timeout after retries); an answer that
  // cannot be parsed is a Selection with parsed = false.
  virtual Result<Selection> Select(const SelectionRequest& request) = 0;
};

class InternalChecker {
 public:
  virtual ~InternalChecker() = default;
  // The consistency check, a model call. Called only after format validation passed.
  virtual Result<Verdict> Check(const InternalRequest& request) = 0;
};

class Executor {
 public:
  virtual ~Executor() = default;
  // Executes a format-valid selection.
  virtual ExecutionResult Execute(const ExecuteRequest& request) = 0;
};

class ImageSource {
 public:
  virtual ~ImageSource() = default;
  virtual Frame Capture(int index, const std::string& label) = 0;
};

class ExternalChecker {
 public:
  virtual ~ExternalChecker() = default;
  virtual Result<Verdict> Check(const ExternalRequest& request) = 0;
};

// Optional ground truth, recorded beside the algorithm's own verdicts.
class Judge {
 public:
  virtual ~Judge() = default;
  // Called once per instruction before its first attempt (the state the step is judged from).
  virtual void BeginStep(int step) = 0;
  // Are the selected ids valid for the instruction (all of them, the paper's Sel. Succ.)?
  virtual JudgeResult JudgeSelection(int step, const Selection& selection) = 0;
  // Does the current state satisfy the instruction, relative to the BeginStep state?
  virtual JudgeResult JudgeState(int step) = 0;
};

// How one attempt (one pass of the inner loop) ended.
enum class AttemptEnd {
  kAccepted,          // Success appended (external YES, or external correction off)
  kInternalRejected,  // format or consistency rejection; e_logic appended
  kExternalRejected,  // external NO; e_phys appended
  kUnexecutable,      // unexecutable selection under Unexecutable::kFailStep
  kModelError,        // a model call failed
};
const char* AttemptEndName(AttemptEnd e);

struct AttemptRecord {
  int step = 0;
  int attempt = 0;
  Frame before;                              // x_t
  std::optional<Selection> selection;        // absent when the selection call failed
  std::optional<FormatCheck> format;         // the format check's result (always computed)
  std::optional<Verdict> internal;           // the consistency model's verdict, when called
  std::optional<ExecutionResult> execution;  // absent when nothing was executed
  std::optional<Frame> after;                // x_new
  std::vector<Frame> external_before;        // what the external check got as "before"
  std::optional<Verdict> external;
  std::optional<JudgeResult> selection_judge;
  std::optional<JudgeResult> state_judge;  // after execution
  AttemptEnd end = AttemptEnd::kAccepted;
  std::string error;  // the failed call's error, for kModelError
  int n_int = 0;      // counters after this attempt
  int n_ext = 0;
};

// A step's result is the store's Outcome (one enum): kSuccess, kSelectionFailure (n_int reached
// the limit), kExecutionFailure (n_ext reached the limit), kUnexecutable (Unexecutable::kFailStep),
// kInfraError (a model call failed), kNotReached (the episode ended before this instruction;
// counts as failed).
using StepOutcome = store::Outcome;

struct StepRecord {
  int step = 0;
  std::string instruction;
  StepOutcome outcome = StepOutcome::kNotReached;
  std::vector<AttemptRecord> attempts;
  std::optional<JudgeResult> final_judge;  // state judge at the end of the step
  std::size_t context_begin = 0;           // the step's entries in the episode context
  std::size_t context_end = 0;
  // The step's ground-truth success: Algorithm 1 reports Success and the judge agrees.
  bool task_success() const {
    return outcome == StepOutcome::kSuccess && final_judge.has_value() && final_judge->ok;
  }
};

enum class EpisodeEnd {
  kTaskDone,          // "Task Done" (or the end of the instruction list) was reached
  kSelectionFailure,  // Algorithm 1 returned SelectionFailure
  kExecutionFailure,  // Algorithm 1 returned ExecutionFailure
  kUnexecutable,
  kModelError,
};
const char* EpisodeEndName(EpisodeEnd e);

struct EpisodeRecord {
  std::vector<StepRecord> steps;  // one per instruction before "Task Done", run or not
  EpisodeEnd end = EpisodeEnd::kTaskDone;
  ReasoningContext context;
  int frames_captured = 0;  // final t + 1
};

// Receives the records as they complete (the runner commits one transaction per step).
class EpisodeListener {
 public:
  virtual ~EpisodeListener() = default;
  virtual void OnAttempt(const AttemptRecord& attempt) { (void)attempt; }
  // Also called for steps that were not run (kNotRun), in order.
  virtual void OnStep(const StepRecord& step, const ReasoningContext& context) {
    (void)step;
    (void)context;
  }
};

struct EpisodeSpec {
  TaskKind task = TaskKind::kFixation;
  int selection_size = 3;  // ids per selection: 3 grasps (fixation) or 1 tool or 1 grip setting
  std::vector<std::string> instructions;
  std::vector<Candidate> candidates;  // O, in prompt order (empty for grip: the model names values)
  std::optional<GripLimits> grip_limits;  // grip: the ranges the format check holds a setting to
};

struct EpisodeDeps {
  Selector* selector = nullptr;
  InternalChecker* internal = nullptr;  // needed when internal correction is on
  Executor* executor = nullptr;
  ImageSource* images = nullptr;
  ExternalChecker* external = nullptr;  // needed when external correction is on
  Judge* judge = nullptr;               // optional
  EpisodeListener* listener = nullptr;  // optional
};

// True when the instruction reads "Task Done" (case, surrounding blanks and a final period
// ignored).
bool IsTaskDone(std::string_view instruction);

// The text stored in l_current for o_target: "7, 3, 12"; for an unparsable answer
// "(unparsable answer: <first 80 characters>)".
std::string TargetText(const Selection& selection);

EpisodeRecord RunAlgorithm1(const EpisodeSpec& spec, const LoopOptions& options,
                            const EpisodeDeps& deps);

}  // namespace replanbench::loop
