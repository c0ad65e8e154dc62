#include "replanbench/loop/algorithm.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"

namespace replanbench::loop {
namespace {

// e_logic / e_phys = GetReason(): the verdict's reason, or a fixed text when there is none
std::string ReasonOf(const Verdict& v) {
  if (!v.parsed) return "The verification answer could not be parsed; treat the check as failed.";
  if (v.reason.empty()) return "(no reason given)";
  return v.reason;
}

std::string Trimmed(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

EpisodeEnd EndOf(StepOutcome o) {
  switch (o) {
    case StepOutcome::kSelectionFailure:
      return EpisodeEnd::kSelectionFailure;
    case StepOutcome::kExecutionFailure:
      return EpisodeEnd::kExecutionFailure;
    case StepOutcome::kUnexecutable:
      return EpisodeEnd::kUnexecutable;
    case StepOutcome::kInfraError:
      return EpisodeEnd::kModelError;
    case StepOutcome::kSuccess:
    case StepOutcome::kNotReached:
      break;
  }
  return EpisodeEnd::kTaskDone;
}

}  // namespace

constexpr auto kTaskKindNames = std::to_array<EnumName<TaskKind>>(
    {{TaskKind::kFixation, "fixation"}, {TaskKind::kTools, "tools"}, {TaskKind::kGrip, "grip"}});
static_assert(CoversEnum(kTaskKindNames));

const char* TaskKindName(TaskKind t) { return NameOf(kTaskKindNames, t); }

constexpr auto kAttemptEndNames =
    std::to_array<EnumName<AttemptEnd>>({{AttemptEnd::kAccepted, "accepted"},
                                         {AttemptEnd::kInternalRejected, "internal_rejected"},
                                         {AttemptEnd::kExternalRejected, "external_rejected"},
                                         {AttemptEnd::kUnexecutable, "unexecutable"},
                                         {AttemptEnd::kModelError, "model_error"}});
static_assert(CoversEnum(kAttemptEndNames));

const char* AttemptEndName(AttemptEnd e) { return NameOf(kAttemptEndNames, e); }

constexpr auto kEpisodeEndNames =
    std::to_array<EnumName<EpisodeEnd>>({{EpisodeEnd::kTaskDone, "task_done"},
                                         {EpisodeEnd::kSelectionFailure, "selection_failure"},
                                         {EpisodeEnd::kExecutionFailure, "execution_failure"},
                                         {EpisodeEnd::kUnexecutable, "unexecutable"},
                                         {EpisodeEnd::kModelError, "model_error"}});
static_assert(CoversEnum(kEpisodeEndNames));

const char* EpisodeEndName(EpisodeEnd e) { return NameOf(kEpisodeEndNames, e); }

FormatCheck ValidateFormat(const Selection& selection, const std::vector<Candidate>& candidates,
                           int count) {
  if (!selection.parsed) {
    return {false, "The answer does not follow the output format (" + selection.parse_error +
                       "). Answer in the required format."};
  }
  if (static_cast<int>(selection.ids.size()) != count) {
    return {false, "The answer selects " + std::to_string(selection.ids.size()) +
                       " Action Target(s); exactly " + std::to_string(count) + " are required."};
  }
  std::set<std::string> seen;
  for (const std::string& id : selection.ids) {
    const bool known = std::any_of(candidates.begin(), candidates.end(),
                                   [&](const Candidate& c) { return c.id == id; });
    if (!known) {
      return {false, "The selected Action Target \"" + id +
                         "\" is not in the candidate list. Select only listed candidates."};
    }
    if (!seen.insert(id).second) {
      return {false, "The Action Target \"" + id + "\" is selected more than once."};
    }
  }
  return {true, ""};
}

FormatCheck ValidateGripFormat(const Selection& selection, const GripLimits& limits) {
  if (!selection.parsed) return ValidateFormat(selection, {}, 1);
  if (selection.ids.size() != 1) {
    return {false, "The answer names " + std::to_string(selection.ids.size()) +
                       " grip settings; exactly one is required."};
  }
  const std::optional<GripSetting> setting = ParseGripId(selection.ids.front());
  if (!setting) {
    return {false, "The answer \"" + selection.ids.front() +
                       "\" is not a grip setting (an opening width in mm and a force in N)."};
  }
  const std::string why = CheckGripSetting(*setting, limits);
  if (!why.empty()) return {false, "The grip setting is out of range: " + why + "."};
  return {true, ""};
}

bool IsTaskDone(std::string_view instruction) {
  std::string s = Trimmed(instruction);
  if (!s.empty() && s.back() == '.') s.pop_back();
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s == "task done";
}

std::string TargetText(const Selection& selection) {
  if (!selection.parsed) {
    std::string raw = Trimmed(selection.raw);
    if (raw.size() > 80) raw = raw.substr(0, 80) + "...";
    return "(unparsable answer: " + raw + ")";
  }
  std::string out;
  for (const std::string& id : selection.ids) {
    if (!out.empty()) out += ", ";
    out += id;
  }
  return out.empty() ? "(no Action Target)" : out;
}

EpisodeRecord RunAlgorithm1(const EpisodeSpec& spec, const LoopOptions& options,
                            const EpisodeDeps& deps) {
  const bool internal_on = InternalOn(options.corrections);
  const bool external_on = ExternalOn(options.corrections);
  RB_CHECK(deps.selector != nullptr && deps.executor != nullptr && deps.images != nullptr);
  RB_CHECK(!internal_on || deps.internal != nullptr);
  RB_CHECK(!external_on || deps.external != nullptr);
  RB_CHECK(options.max_internal_rejections >= 1 && options.max_external_failures >= 1);

  EpisodeRecord episode;
  ReasoningContext& context = episode.context;
  const std::vector<Candidate>& O = spec.candidates;

  // initialize t <- 0, x_t, O (given), l_current <- {}
  int t = 0;
  Frame x_t = deps.images->Capture(0, "initial");

  // the instructions before "Task Done" (the end of the list reads as "Task Done" too)
  std::size_t n_steps = 0;
  while (n_steps < spec.instructions.size() && !IsTaskDone(spec.instructions[n_steps])) {
    ++n_steps;
  }

  bool ended = false;
  for (std::size_t s = 0; s < n_steps; ++s) {
    const int step_index = static_cast<int>(s);
    StepRecord step;
    step.step = step_index;
    step.instruction = spec.instructions[s];

    // after a returned failure the remaining instructions are not run
    if (ended) {
      step.outcome = StepOutcome::kNotReached;
      step.context_begin = step.context_end = context.entries().size();
      if (deps.listener) deps.listener->OnStep(step, context);
      episode.steps.push_back(std::move(step));
      continue;
    }

    // l_current <- l_current + l; retry counters reset per instruction
    step.context_begin = context.entries().size();
    context.AddInstruction(step.instruction);
    const std::string& l = step.instruction;
    if (deps.judge) deps.judge->BeginStep(step_index);
    const Frame x_step_initial = x_t;
    int n_int = 0;
    int n_ext = 0;

    auto emit = [&](AttemptRecord& a, AttemptEnd end) {
      a.end = end;
      a.n_int = n_int;
      a.n_ext = n_ext;
      if (deps.listener) deps.listener->OnAttempt(a);
      step.attempts.push_back(std::move(a));
    };

    for (int attempt = 0;; ++attempt) {
      AttemptRecord a;
      a.step = step_index;
      a.attempt = attempt;
      a.before = x_t;

      // o_target <- VLM_select(x_t, l_current, O)
      SelectionRequest select_request{spec.task, step_index, attempt, &context, &O, &x_t};
      Result<Selection> selected = deps.selector->Select(select_request);
      if (!selected) {
        a.error = selected.error().ToString();
        emit(a, AttemptEnd::kModelError);
        step.outcome = StepOutcome::kInfraError;
        break;
      }
      a.selection = *selected;
      const Selection& o_target = *a.selection;
      a.format = spec.task == TaskKind::kGrip && spec.grip_limits
                     ? ValidateGripFormat(o_target, *spec.grip_limits)
                     : ValidateFormat(o_target, O, spec.selection_size);
      if (deps.judge) a.selection_judge = deps.judge->JudgeSelection(step_index, o_target);

      // internal correction: format validation, then the consistency check (a model call)
      if (internal_on) {
        std::string e_logic;
        bool rejected = false;
        if (!a.format->ok) {
          rejected = true;
          e_logic = a.format->reason;
        } else {
          InternalRequest check{spec.task, step_index, attempt, &l, &o_target, &O, &x_t};
          Result<Verdict> verdict = deps.internal->Check(check);
          if (!verdict) {
            a.error = verdict.error().ToString();
            emit(a, AttemptEnd::kModelError);
            step.outcome = StepOutcome::kInfraError;
            break;
          }
          a.internal = *verdict;
          if (!verdict->yes) {
            rejected = true;
            e_logic = ReasonOf(*verdict);
          }
        }
        if (rejected) {
          context.AddLogicFeedback(std::move(e_logic));
          ++n_int;
          emit(a, AttemptEnd::kInternalRejected);
          if (n_int >= options.max_internal_rejections) {
            step.outcome = StepOutcome::kSelectionFailure;
            break;
          }
          continue;
        }
      }

      // l_current <- l_current + o_target; execute
      context.AddTarget(TargetText(o_target));
      if (a.format->ok) {
        ExecuteRequest execute{spec.task, step_index, attempt, &o_target, &O};
        a.execution = deps.executor->Execute(execute);
      } else if (options.unexecutable == Unexecutable::kFailStep) {
        emit(a, AttemptEnd::kUnexecutable);
        step.outcome = StepOutcome::kUnexecutable;
        break;
      }

      // x_new <- CaptureImage()
      const std::string label =
          "step" + std::to_string(step_index) + ".attempt" + std::to_string(attempt) + ".after";
      a.after = deps.images->Capture(t + 1, label);
      if (deps.judge) a.state_judge = deps.judge->JudgeState(step_index);

      // r_ext <- VLM_external(x_t, x_new, l)
      std::optional<Verdict> r_ext;
      Result<Verdict> external_result = Verdict{};
      if (external_on) {
        ExternalRequest check;
        check.task = spec.task;
        check.step = step_index;
        check.attempt = attempt;
        check.instruction = &l;
        switch (options.before_image) {
          case BeforeImage::kReplace:
            a.external_before = {x_t};
            break;
          case BeforeImage::kKeepInitial:
            a.external_before = {x_step_initial};
            if (x_t.index != x_step_initial.index) a.external_before.push_back(x_t);
            break;
          case BeforeImage::kInitialOnly:
            a.external_before = {x_step_initial};
            break;
        }
        for (const Frame& f : a.external_before) check.before.push_back(&f);
        check.after = &*a.after;
        if (options.external_sees_history) check.history = &context;
        if (options.external_grip_measurements && a.execution && a.execution->grip) {
          check.grip = &*a.execution->grip;
        }
        external_result = deps.external->Check(check);
        if (external_result) {
          r_ext = *external_result;
          a.external = *external_result;
        }
      }

      // x_{t+1} <- x_new, t <- t + 1
      x_t = *a.after;
      ++t;

      if (!external_result) {
        a.error = external_result.error().ToString();
        emit(a, AttemptEnd::kModelError);
        step.outcome = StepOutcome::kInfraError;
        break;
      }
      if (r_ext && !r_ext->yes) {
        context.AddPhysicalFeedback(ReasonOf(*r_ext));
        ++n_ext;
        emit(a, AttemptEnd::kExternalRejected);
        if (n_ext >= options.max_external_failures) {
          step.outcome = StepOutcome::kExecutionFailure;
          break;
        }
        continue;
      }

      // l_current <- l_current + Success
      context.AddSuccess();
      emit(a, AttemptEnd::kAccepted);
      step.outcome = StepOutcome::kSuccess;
      break;
    }

    step.context_end = context.entries().size();
    if (deps.judge) step.final_judge = deps.judge->JudgeState(step_index);
    if (step.outcome != StepOutcome::kSuccess) {
      if (options.after_failure == AfterFailure::kEndEpisode) {
        episode.end = EndOf(step.outcome);
        ended = true;
      }
    }
    if (deps.listener) deps.listener->OnStep(step, context);
    episode.steps.push_back(std::move(step));
  }
  episode.frames_captured = t + 1;
  return episode;
}

}  // namespace replanbench::loop
