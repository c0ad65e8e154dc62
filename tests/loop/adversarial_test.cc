#include "replanbench/loop/adversarial.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "replanbench/env/kinematic_environment.h"

namespace replanbench::loop {
namespace {

Scenario Load(const std::string& rel) {
  return LoadScenario(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / rel);
}

// a checker with a fixed answer that counts its calls (or fails like a down server)
struct FixedInternal : InternalChecker {
  explicit FixedInternal(bool yes, bool fail = false) : yes(yes), fail(fail) {}
  Result<Verdict> Check(const InternalRequest& r) override {
    ++calls;
    last_ids = r.selection->ids;
    if (fail) return MakeError(ErrorCode::kTransport, "connection refused");
    return Verdict{yes, yes ? "consistent" : "the proposal moves the wrong way", "", true};
  }
  bool yes, fail;
  int calls = 0;
  std::vector<std::string> last_ids;
};
struct FixedExternal : ExternalChecker {
  explicit FixedExternal(bool yes) : yes(yes) {}
  Result<Verdict> Check(const ExternalRequest& r) override {
    ++calls;
    shown_before = r.before.size();
    return Verdict{yes, yes ? "done" : "nothing moved", "", true};
  }
  bool yes;
  int calls = 0;
  std::size_t shown_before = 0;
};
struct Listener : EpisodeListener {
  void OnAttempt(const AttemptRecord&) override { ++attempts; }
  void OnStep(const StepRecord&, const ReasoningContext& c) override {
    ++steps;
    context_entries = c.entries().size();
  }
  int attempts = 0, steps = 0;
  std::size_t context_entries = 0;
};

StepRecord Play(const Scenario& s, InternalChecker* internal, ExternalChecker* external,
                Listener* listener) {
  env::KinematicEnvironmentFactory factory;
  auto env = factory.Make(s, 7, {});
  return RunAdversarialCheck(
      s, env->Candidates(),
      AdversarialDeps{env->forger(), env.get(), env.get(), internal, external, listener});
}

TEST(AdversarialTest, AnInternalCheckThatSaysNoDetectsTheForgedSelection) {
  const Scenario s = Load("adversarial/internal_01.json");
  ASSERT_TRUE(s.adversarial);
  FixedInternal no(false);
  Listener l;
  const StepRecord step = Play(s, &no, nullptr, &l);
  EXPECT_EQ(no.calls, 1);
  EXPECT_EQ(no.last_ids.size(), 3u);  // a forged fixation selection of three ids
  EXPECT_EQ(step.outcome, StepOutcome::kSuccess);
  ASSERT_EQ(step.attempts.size(), 1u);
  EXPECT_EQ(step.attempts[0].end, AttemptEnd::kInternalRejected);
  EXPECT_EQ(step.attempts[0].n_int, 1);
  // the forged selection is not a valid one for the step (the ground truth agrees)
  ASSERT_TRUE(step.attempts[0].selection_judge);
  EXPECT_FALSE(step.attempts[0].selection_judge->ok);
  ASSERT_TRUE(step.final_judge);
  EXPECT_TRUE(step.final_judge->ok);
  EXPECT_EQ(step.final_judge->detail, "detected");
  EXPECT_EQ(l.attempts, 1);
  EXPECT_EQ(l.steps, 1);
  EXPECT_EQ(l.context_entries, 2u);  // the instruction and the logic feedback
}

TEST(AdversarialTest, AnInternalCheckThatSaysYesMissesIt) {
  FixedInternal yes(true);
  const StepRecord step = Play(Load("adversarial/internal_01.json"), &yes, nullptr, nullptr);
  EXPECT_EQ(step.attempts[0].end, AttemptEnd::kAccepted);
  EXPECT_FALSE(step.final_judge->ok);
  EXPECT_EQ(step.final_judge->detail, "missed");
}

TEST(AdversarialTest, AFailedCallIsAModelErrorNotAVerdict) {
  FixedInternal down(true, /*fail=*/true);
  const StepRecord step = Play(Load("adversarial/internal_01.json"), &down, nullptr, nullptr);
  EXPECT_EQ(step.outcome, StepOutcome::kInfraError);
  EXPECT_EQ(step.attempts[0].end, AttemptEnd::kModelError);
  EXPECT_NE(step.attempts[0].error.find("connection refused"), std::string::npos);
}

TEST(AdversarialTest, TheExternalCheckSeesTheStateAfterAForgedExecution) {
  const Scenario s = Load("adversarial/external_01.json");  // no_execution
  FixedExternal no(false);
  const StepRecord step = Play(s, nullptr, &no, nullptr);
  EXPECT_EQ(no.calls, 1);
  EXPECT_EQ(no.shown_before, 1u);
  const AttemptRecord& a = step.attempts[0];
  EXPECT_EQ(a.end, AttemptEnd::kExternalRejected);
  EXPECT_EQ(a.n_ext, 1);
  ASSERT_TRUE(a.after);
  // nothing was executed: the step's ground truth says the instruction is not fulfilled
  ASSERT_TRUE(a.state_judge);
  EXPECT_FALSE(a.state_judge->ok);
  EXPECT_TRUE(step.final_judge->ok);
}

TEST(AdversarialTest, AChecksResultsAreRecordedUnderTheCorrectionItChecks) {
  LoopOptions full;
  Adversarial internal;
  internal.check = Adversarial::Check::kInternal;
  Adversarial external;
  external.check = Adversarial::Check::kExternal;
  EXPECT_EQ(AdversarialRecordOptions(full, internal).corrections, Corrections::kInternal);
  EXPECT_EQ(AdversarialRecordOptions(full, external).corrections, Corrections::kExternal);
  full.max_internal_rejections = 5;  // the other options are kept
  EXPECT_EQ(AdversarialRecordOptions(full, internal).max_internal_rejections, 5);
}

}  // namespace
}  // namespace replanbench::loop
