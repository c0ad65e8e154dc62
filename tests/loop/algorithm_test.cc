// Algorithm 1 driven by a scripted model: every branch, with the reasoning context checked
// against the expected sequence of entries after each.
#include "replanbench/loop/algorithm.h"

#include <gtest/gtest.h>

#include <deque>

namespace replanbench::loop {
namespace {

Selection Sel(std::vector<std::string> ids, std::string reason = "closest to the left") {
  Selection s;
  s.ids = std::move(ids);
  s.reason = std::move(reason);
  s.raw = "raw";
  return s;
}

Selection Unparsable(std::string raw) {
  Selection s;
  s.parsed = false;
  s.raw = std::move(raw);
  s.parse_error = "no grasp ids found";
  return s;
}

Verdict Yes() { return Verdict{true, "ok", "YES", true}; }
Verdict No(std::string reason) { return Verdict{false, std::move(reason), "NO", true}; }

// The entries of a context written compactly: "I:text", "L:text", "T:text", "P:text", "S".
std::vector<std::string> Compact(const ReasoningContext& c) {
  std::vector<std::string> out;
  for (const ContextEntry& e : c.entries()) {
    switch (e.kind) {
      case EntryKind::kInstruction:
        out.push_back("I:" + e.text);
        break;
      case EntryKind::kLogicFeedback:
        out.push_back("L:" + e.text);
        break;
      case EntryKind::kTarget:
        out.push_back("T:" + e.text);
        break;
      case EntryKind::kPhysicalFeedback:
        out.push_back("P:" + e.text);
        break;
      case EntryKind::kSuccess:
        out.push_back("S");
        break;
    }
  }
  return out;
}

struct SelectCall {
  int step, attempt, image_index;
  std::vector<std::string> context;
};

class ScriptedSelector : public Selector {
 public:
  std::deque<Result<Selection>> answers;
  std::vector<SelectCall> calls;
  Result<Selection> Select(const SelectionRequest& r) override {
    calls.push_back({r.step, r.attempt, r.image->index, Compact(*r.context)});
    if (answers.empty()) {
      ADD_FAILURE() << "selection model called more often than scripted";
      return MakeError(ErrorCode::kNotFound, "script exhausted");
    }
    Result<Selection> a = answers.front();
    answers.pop_front();
    return a;
  }
};

class ScriptedInternal : public InternalChecker {
 public:
  std::deque<Result<Verdict>> answers;
  std::vector<std::vector<std::string>> ids_seen;
  Result<Verdict> Check(const InternalRequest& r) override {
    ids_seen.push_back(r.selection->ids);
    if (answers.empty()) {
      ADD_FAILURE() << "internal model called more often than scripted";
      return MakeError(ErrorCode::kNotFound, "script exhausted");
    }
    Result<Verdict> a = answers.front();
    answers.pop_front();
    return a;
  }
};

struct ExternalCall {
  std::vector<int> before;
  int after;
  bool history;
};

class ScriptedExternal : public ExternalChecker {
 public:
  std::deque<Result<Verdict>> answers;
  std::vector<ExternalCall> calls;
  Result<Verdict> Check(const ExternalRequest& r) override {
    ExternalCall c{{}, r.after->index, r.history != nullptr};
    for (const Frame* f : r.before) c.before.push_back(f->index);
    calls.push_back(c);
    if (answers.empty()) {
      ADD_FAILURE() << "external model called more often than scripted";
      return MakeError(ErrorCode::kNotFound, "script exhausted");
    }
    Result<Verdict> a = answers.front();
    answers.pop_front();
    return a;
  }
};

class FakeExecutor : public Executor {
 public:
  std::vector<std::string> executed;
  ExecutionResult Execute(const ExecuteRequest& r) override {
    executed.push_back(r.selection->ids.front());
    return ExecutionResult{true, r.selection->ids.front(), "regrasp ok"};
  }
};

class FakeImages : public ImageSource {
 public:
  std::vector<int> indices;
  Frame Capture(int index, const std::string& label) override {
    indices.push_back(index);
    auto image = std::make_shared<Image>(1, 1, 1);
    image->pixels[0] = static_cast<std::uint8_t>(index);
    return Frame{index, label, image};
  }
};

class CountingListener : public EpisodeListener {
 public:
  int attempts = 0;
  std::vector<StepOutcome> steps;
  void OnAttempt(const AttemptRecord&) override { ++attempts; }
  void OnStep(const StepRecord& s, const ReasoningContext&) override { steps.push_back(s.outcome); }
};

std::vector<Candidate> Grasps(int n) {
  std::vector<Candidate> out;
  for (int i = 0; i < n; ++i) out.push_back({std::to_string(i), "grasp " + std::to_string(i)});
  return out;
}

class Algorithm1Test : public ::testing::Test {
 protected:
  EpisodeRecord Run(std::vector<std::string> instructions, Corrections corrections) {
    options.corrections = corrections;
    spec.task = TaskKind::kFixation;
    spec.selection_size = 3;
    spec.instructions = std::move(instructions);
    spec.candidates = Grasps(12);
    EpisodeDeps deps{&selector, &internal, &executor, &images, &external, nullptr, &listener};
    EpisodeRecord r = RunAlgorithm1(spec, options, deps);
    // every scripted answer was used
    EXPECT_TRUE(selector.answers.empty());
    EXPECT_TRUE(internal.answers.empty());
    EXPECT_TRUE(external.answers.empty());
    return r;
  }

  LoopOptions options;
  EpisodeSpec spec;
  ScriptedSelector selector;
  ScriptedInternal internal;
  ScriptedExternal external;
  FakeExecutor executor;
  FakeImages images;
  CountingListener listener;
};

using V = std::vector<std::string>;

TEST_F(Algorithm1Test, AcceptedAtOnce) {
  selector.answers = {Sel({"1", "2", "3"})};
  internal.answers = {Yes()};
  external.answers = {Yes()};
  EpisodeRecord r = Run({"Move a little more to the left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move a little more to the left", "T:1, 2, 3", "S"}));
  ASSERT_EQ(r.steps.size(), 1u);
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(r.steps[0].attempts.size(), 1u);
  EXPECT_EQ(r.steps[0].attempts[0].end, AttemptEnd::kAccepted);
  EXPECT_EQ(r.end, EpisodeEnd::kTaskDone);
  EXPECT_EQ(executor.executed, V{"1"});
  EXPECT_EQ(r.frames_captured, 2);
  ASSERT_EQ(external.calls.size(), 1u);
  EXPECT_EQ(external.calls[0].before, std::vector<int>{0});
  EXPECT_EQ(external.calls[0].after, 1);
  EXPECT_FALSE(external.calls[0].history);
  EXPECT_EQ(listener.attempts, 1);
}

TEST_F(Algorithm1Test, InternalRejectionOnce) {
  selector.answers = {Sel({"7", "8", "9"}), Sel({"1", "2", "3"})};
  internal.answers = {No("Grasp 7 is to the right."), Yes()};
  external.answers = {Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "L:Grasp 7 is to the right.", "T:1, 2, 3", "S"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(r.steps[0].attempts[0].end, AttemptEnd::kInternalRejected);
  EXPECT_EQ(r.steps[0].attempts[1].n_int, 1);
  // the rejected selection was never executed; the reselection saw the feedback
  EXPECT_EQ(executor.executed, V{"1"});
  ASSERT_EQ(selector.calls.size(), 2u);
  EXPECT_EQ(selector.calls[1].context, (V{"I:Move left", "L:Grasp 7 is to the right."}));
  // no image was taken for a rejected attempt: the reselection sees the same x_t
  EXPECT_EQ(selector.calls[1].image_index, 0);
}

TEST_F(Algorithm1Test, InternalRejectionTwice) {
  selector.answers = {Sel({"7", "8", "9"}), Sel({"4", "5", "6"}), Sel({"1", "2", "3"})};
  internal.answers = {No("r1"), No("r2"), Yes()};
  external.answers = {Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "L:r1", "L:r2", "T:1, 2, 3", "S"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(r.steps[0].attempts.size(), 3u);
}

TEST_F(Algorithm1Test, InternalRejectionThreeTimesIsSelectionFailure) {
  selector.answers = {Sel({"7", "8", "9"}), Sel({"4", "5", "6"}), Sel({"1", "2", "3"})};
  internal.answers = {No("r1"), No("r2"), No("r3")};
  EpisodeRecord r = Run({"Move left", "Move right"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "L:r1", "L:r2", "L:r3"}));
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSelectionFailure);
  EXPECT_EQ(r.steps[1].outcome, StepOutcome::kNotReached);
  EXPECT_EQ(r.end, EpisodeEnd::kSelectionFailure);
  EXPECT_TRUE(executor.executed.empty());
  EXPECT_TRUE(external.calls.empty());
  EXPECT_EQ(listener.steps,
            (std::vector<StepOutcome>{StepOutcome::kSelectionFailure, StepOutcome::kNotReached}));
  EXPECT_FALSE(r.steps[1].task_success());
}

TEST_F(Algorithm1Test, ExternalNoOnce) {
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"})};
  internal.answers = {Yes(), Yes()};
  external.answers = {No("The gripper did not move."), Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context),
            (V{"I:Move left", "T:1, 2, 3", "P:The gripper did not move.", "T:4, 5, 6", "S"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(executor.executed, (V{"1", "4"}));
  // x_{t+1} <- x_new: the retry selects on and is verified against the failed attempt's image
  ASSERT_EQ(selector.calls.size(), 2u);
  EXPECT_EQ(selector.calls[1].image_index, 1);
  ASSERT_EQ(external.calls.size(), 2u);
  EXPECT_EQ(external.calls[1].before, std::vector<int>{1});
  EXPECT_EQ(external.calls[1].after, 2);
  EXPECT_EQ(r.frames_captured, 3);
}

TEST_F(Algorithm1Test, ExternalNoTwice) {
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"}), Sel({"7", "8", "9"})};
  internal.answers = {Yes(), Yes(), Yes()};
  external.answers = {No("p1"), No("p2"), Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context),
            (V{"I:Move left", "T:1, 2, 3", "P:p1", "T:4, 5, 6", "P:p2", "T:7, 8, 9", "S"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(r.steps[0].attempts[2].n_ext, 2);
}

TEST_F(Algorithm1Test, ExternalNoThreeTimesIsExecutionFailure) {
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"}), Sel({"7", "8", "9"})};
  internal.answers = {Yes(), Yes(), Yes()};
  external.answers = {No("p1"), No("p2"), No("p3")};
  EpisodeRecord r = Run({"Move left", "A touch lower"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context),
            (V{"I:Move left", "T:1, 2, 3", "P:p1", "T:4, 5, 6", "P:p2", "T:7, 8, 9", "P:p3"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kExecutionFailure);
  EXPECT_EQ(r.steps[1].outcome, StepOutcome::kNotReached);
  EXPECT_EQ(r.end, EpisodeEnd::kExecutionFailure);
  EXPECT_EQ(executor.executed.size(), 3u);
}

TEST_F(Algorithm1Test, InternalRejectionsAccumulateAcrossExternalRetries) {
  // n_int and n_ext are reset per instruction only
  selector.answers = {Sel({"7", "8", "9"}), Sel({"1", "2", "3"}), Sel({"4", "5", "6"}),
                      Sel({"9", "10", "11"})};
  internal.answers = {No("r1"), Yes(), No("r2"), No("r3")};
  external.answers = {No("p1")};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "L:r1", "T:1, 2, 3", "P:p1", "L:r2", "L:r3"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSelectionFailure);
}

TEST_F(Algorithm1Test, CountersResetPerInstruction) {
  selector.answers = {Sel({"7", "8", "9"}), Sel({"4", "5", "6"}), Sel({"1", "2", "3"}),
                      Sel({"7", "8", "9"}), Sel({"4", "5", "6"}), Sel({"0", "2", "3"})};
  internal.answers = {No("a1"), No("a2"), Yes(), No("b1"), No("b2"), Yes()};
  external.answers = {Yes(), Yes()};
  EpisodeRecord r = Run({"Move left", "Raise the left a bit higher"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context),
            (V{"I:Move left", "L:a1", "L:a2", "T:1, 2, 3", "S", "I:Raise the left a bit higher",
               "L:b1", "L:b2", "T:0, 2, 3", "S"}));
  EXPECT_EQ(r.steps[1].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(r.steps[1].context_begin, 5u);
  EXPECT_EQ(r.steps[1].context_end, 10u);
  // the second step's first selection sees the whole first step as history
  ASSERT_EQ(selector.calls.size(), 6u);
  EXPECT_EQ(selector.calls[3].context.size(), 6u);
  EXPECT_EQ(selector.calls[3].image_index, 1);
}

TEST_F(Algorithm1Test, InvalidSelectionWithInternalOnIsRejectedByFormatValidation) {
  // an id outside O, then an unparsable answer, then a valid one; the consistency model is
  // called only for the valid one
  selector.answers = {Sel({"99", "1", "2"}), Unparsable("I would pick the left one"),
                      Sel({"1", "2", "3"})};
  internal.answers = {Yes()};
  external.answers = {Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  const V got = Compact(r.context);
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[0], "I:Move left");
  EXPECT_EQ(got[1],
            "L:The selected Action Target \"99\" is not in the candidate list. Select only "
            "listed candidates.");
  EXPECT_EQ(got[2],
            "L:The answer does not follow the output format (no grasp ids found). Answer in the "
            "required format.");
  EXPECT_EQ(got[3], "T:1, 2, 3");
  EXPECT_EQ(got[4], "S");
  EXPECT_EQ(internal.ids_seen.size(), 1u);
  EXPECT_FALSE(r.steps[0].attempts[0].internal.has_value());
  EXPECT_FALSE(r.steps[0].attempts[0].format->ok);
}

TEST_F(Algorithm1Test, InvalidSelectionWithInternalOnCountsTowardsSelectionFailure) {
  selector.answers = {Sel({"1", "1", "2"}), Sel({"1", "2"}), Sel({"40", "41", "42"})};
  EpisodeRecord r = Run({"Move left"}, Corrections::kInternal);
  const V got = Compact(r.context);
  EXPECT_EQ(got.size(), 4u);
  EXPECT_EQ(got[1], "L:The Action Target \"1\" is selected more than once.");
  EXPECT_EQ(got[2], "L:The answer selects 2 Action Target(s); exactly 3 are required.");
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSelectionFailure);
}

TEST_F(Algorithm1Test, InvalidSelectionWithInternalOffIsANoOpByDefault) {
  // external correction sees the unchanged scene and says NO; the reselection is executed
  selector.answers = {Sel({"99", "1", "2"}), Sel({"1", "2", "3"})};
  external.answers = {No("Nothing moved."), Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kExternal);
  EXPECT_EQ(Compact(r.context),
            (V{"I:Move left", "T:99, 1, 2", "P:Nothing moved.", "T:1, 2, 3", "S"}));
  EXPECT_EQ(executor.executed, V{"1"});
  EXPECT_FALSE(r.steps[0].attempts[0].execution.has_value());
  EXPECT_TRUE(r.steps[0].attempts[0].after.has_value());
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
}

TEST_F(Algorithm1Test, InvalidSelectionWithNoCorrectionsReadsAsSuccess) {
  selector.answers = {Unparsable("left")};
  EpisodeRecord r = Run({"Move left"}, Corrections::kNone);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "T:(unparsable answer: left)", "S"}));
  EXPECT_TRUE(executor.executed.empty());
  // Algorithm 1 reports Success; only the judge can tell (none here, so no task success)
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSuccess);
  EXPECT_FALSE(r.steps[0].task_success());
}

TEST_F(Algorithm1Test, InvalidSelectionWithInternalOffCanFailTheStep) {
  options.unexecutable = Unexecutable::kFailStep;
  selector.answers = {Sel({"99", "1", "2"})};
  EpisodeRecord r = Run({"Move left", "Move right"}, Corrections::kExternal);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "T:99, 1, 2"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kUnexecutable);
  EXPECT_EQ(r.steps[1].outcome, StepOutcome::kNotReached);
  EXPECT_EQ(r.end, EpisodeEnd::kUnexecutable);
  EXPECT_TRUE(external.calls.empty());
}

TEST_F(Algorithm1Test, TaskDoneEndsTheEpisode) {
  selector.answers = {Sel({"1", "2", "3"})};
  internal.answers = {Yes()};
  external.answers = {Yes()};
  EpisodeRecord r = Run({"Move left", "task done.", "Move right"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left", "T:1, 2, 3", "S"}));
  EXPECT_EQ(r.steps.size(), 1u);
  EXPECT_EQ(r.end, EpisodeEnd::kTaskDone);
}

TEST_F(Algorithm1Test, TaskDoneFirstRunsNothing) {
  EpisodeRecord r = Run({"Task Done"}, Corrections::kFull);
  EXPECT_TRUE(r.context.entries().empty());
  EXPECT_TRUE(r.steps.empty());
  EXPECT_EQ(images.indices, std::vector<int>{0});
}

TEST_F(Algorithm1Test, NoCorrectionsCallsNoChecker) {
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"})};
  EpisodeRecord r = Run({"Move left", "Move right"}, Corrections::kNone);
  EXPECT_EQ(Compact(r.context),
            (V{"I:Move left", "T:1, 2, 3", "S", "I:Move right", "T:4, 5, 6", "S"}));
  EXPECT_TRUE(internal.ids_seen.empty());
  EXPECT_TRUE(external.calls.empty());
}

TEST_F(Algorithm1Test, ContinueAfterFailureRunsTheNextInstruction) {
  options.after_failure = AfterFailure::kContinue;
  selector.answers = {Sel({"40", "8", "9"}), Sel({"41", "5", "6"}), Sel({"42", "2", "3"}),
                      Sel({"1", "2", "3"})};
  internal.answers = {Yes()};
  EpisodeRecord r = Run({"Move left", "Move right"}, Corrections::kInternal);
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kSelectionFailure);
  EXPECT_EQ(r.steps[1].outcome, StepOutcome::kSuccess);
  EXPECT_EQ(r.end, EpisodeEnd::kTaskDone);
  const V got = Compact(r.context);
  ASSERT_EQ(got.size(), 7u);
  EXPECT_EQ(got[4], "I:Move right");
}

TEST_F(Algorithm1Test, ModelErrorEndsTheStep) {
  selector.answers = {Sel({"1", "2", "3"})};
  internal.answers = {MakeError(ErrorCode::kTimeout, "HTTP timeout after 3 tries")};
  EpisodeRecord r = Run({"Move left", "Move right"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context), (V{"I:Move left"}));
  EXPECT_EQ(r.steps[0].outcome, StepOutcome::kInfraError);
  EXPECT_EQ(r.steps[0].attempts[0].end, AttemptEnd::kModelError);
  EXPECT_NE(r.steps[0].attempts[0].error.find("timeout"), std::string::npos);
  EXPECT_EQ(r.end, EpisodeEnd::kModelError);
}

TEST_F(Algorithm1Test, UnparsableVerdictIsAFailedCheck) {
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"})};
  Verdict garbled{false, "", "maybe?", false};
  internal.answers = {garbled, Yes()};
  external.answers = {Yes()};
  EpisodeRecord r = Run({"Move left"}, Corrections::kFull);
  EXPECT_EQ(Compact(r.context)[1],
            "L:The verification answer could not be parsed; treat the check as failed.");
}

TEST_F(Algorithm1Test, BeforeImageKeepInitial) {
  options.before_image = BeforeImage::kKeepInitial;
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"})};
  external.answers = {No("p1"), Yes()};
  Run({"Move left"}, Corrections::kExternal);
  ASSERT_EQ(external.calls.size(), 2u);
  EXPECT_EQ(external.calls[0].before, std::vector<int>{0});
  EXPECT_EQ(external.calls[1].before, (std::vector<int>{0, 1}));
  EXPECT_EQ(external.calls[1].after, 2);
}

TEST_F(Algorithm1Test, BeforeImageInitialOnlyAndHistory) {
  options.before_image = BeforeImage::kInitialOnly;
  options.external_sees_history = true;
  selector.answers = {Sel({"1", "2", "3"}), Sel({"4", "5", "6"})};
  external.answers = {No("p1"), Yes()};
  Run({"Move left"}, Corrections::kExternal);
  ASSERT_EQ(external.calls.size(), 2u);
  EXPECT_EQ(external.calls[1].before, std::vector<int>{0});
  EXPECT_TRUE(external.calls[1].history);
}

TEST(OptionsTest, NamesRoundTripAndJsonEchoesEverything) {
  for (const char* n : {"none", "internal", "external", "full"}) {
    const std::optional<Corrections> c = ParseCorrections(n);
    ASSERT_TRUE(c.has_value()) << n;
    EXPECT_STREQ(CorrectionsName(*c), n);
  }
  EXPECT_EQ(ParseCorrections("both"), std::nullopt);
  const nlohmann::json j = ToJson(LoopOptions{});
  EXPECT_EQ(j.at("corrections"), "full");
  EXPECT_EQ(j.at("after_failure"), "end_episode");
  EXPECT_EQ(j.at("unexecutable"), "no_op");
  EXPECT_EQ(j.at("before_image"), "replace");
  EXPECT_EQ(j.at("external_sees_history"), false);
  EXPECT_EQ(j.size(), 10u);
}

}  // namespace
}  // namespace replanbench::loop
