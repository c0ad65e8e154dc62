// store_resume.cc: failed episodes stay incomplete, reopen at the failed step, truncate, read
// back as records; a resume discards partial episodes and equals an uninterrupted run.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "replanbench/store/store.h"
#include "store_fixture.h"

namespace replanbench::store {
namespace {

namespace fs = std::filesystem;
using testing::Count;
using testing::FreshDir;
using testing::MakeEpisode;
using testing::MakeRun;
using testing::MakeStep;
using testing::PlayEpisode;

TEST(StoreResumeTest, InfraErrorEpisodesStayIncompleteAndReopenAtTheFailedStep) {
  const fs::path dir = FreshDir("infra");
  Store s = Store::Create(dir, MakeRun());
  auto e = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0, 5);
  e.inputs = {{"scenario:scenarios/table3/t1.json", "aa"}, {"prompt:select", "bb"}};
  ASSERT_TRUE(s.BeginEpisode(e));
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(s.CommitStep(MakeStep(e, i, 2, true)));
  StepRecord failed = MakeStep(e, 4, 1, false);
  failed.outcome = Outcome::kInfraError;
  failed.error = "selection model call failed (transport): connection refused";
  ASSERT_TRUE(s.CommitStep(failed));
  ASSERT_TRUE(s.FinishEpisode(e.Key(), Outcome::kInfraError, "", 1.0, failed.error));
  EXPECT_TRUE(s.CompletedEpisodeKeys()->empty());
  auto stored = s.Episodes();
  ASSERT_TRUE(stored);
  ASSERT_EQ(stored->size(), 1u);
  EXPECT_EQ((*stored)[0].status, "failed");
  EXPECT_EQ((*stored)[0].outcome, "InfraError");
  EXPECT_EQ((*stored)[0].error, failed.error);
  EXPECT_EQ((*stored)[0].steps, 4);
  EXPECT_EQ((*stored)[0].inputs, e.inputs);
  // the steps read back as they were written
  const std::vector<StepRecord> steps = s.ReadSteps(e.Key());
  ASSERT_EQ(steps.size(), 4u);
  const StepRecord want = MakeStep(e, 2, 2, true);
  const StepRecord& got = steps[1];
  EXPECT_EQ(got.step_index, 2);
  EXPECT_EQ(got.context_json, want.context_json);
  EXPECT_EQ(got.final_selection, want.final_selection);
  EXPECT_EQ(got.judge_task_success, want.judge_task_success);
  ASSERT_EQ(got.attempts.size(), 2u);
  EXPECT_EQ(got.attempts[1].selection, want.attempts[1].selection);
  EXPECT_EQ(got.attempts[1].internal_verdict, want.attempts[1].internal_verdict);
  ASSERT_EQ(got.attempts[1].calls.size(), want.attempts[1].calls.size());
  EXPECT_EQ(got.attempts[1].calls[0].raw_answer, want.attempts[1].calls[0].raw_answer);
  EXPECT_EQ(got.attempts[1].calls[0].prompt_tokens, want.attempts[1].calls[0].prompt_tokens);
  // reopened: steps 1-3 stay, the failed step goes, the episode runs again
  auto kept = s.ReopenEpisode(e.Key());
  ASSERT_TRUE(kept) << kept.error().ToString();
  EXPECT_EQ(*kept, 3);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 3);
  EXPECT_EQ(*s.db().QueryText("SELECT status FROM episodes"), "running");
  EXPECT_FALSE(s.ReopenEpisode("no such episode"));
  ASSERT_TRUE(s.TruncateSteps(e.Key(), 2));  // a replay that diverged at step 3
  EXPECT_EQ(Count(s, "SELECT max(step_index) FROM steps"), 2);
  ASSERT_TRUE(s.CommitStep(MakeStep(e, 3, 2, true)));
  for (int i = 4; i <= 5; ++i) ASSERT_TRUE(s.CommitStep(MakeStep(e, i, 1, true)));
  ASSERT_TRUE(s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 1.0));
  EXPECT_EQ(s.CompletedEpisodeKeys()->size(), 1u);
  EXPECT_FALSE(s.ReopenEpisode(e.Key()));  // complete: nothing to reopen
  // discarding one episode takes its inputs and steps with it
  ASSERT_TRUE(s.DiscardEpisode(e.Key()));
  EXPECT_EQ(Count(s, "SELECT count(*) FROM episode_inputs"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM steps"), 0);
  EXPECT_EQ(Count(s, "SELECT count(*) FROM configs"), 0);
  EXPECT_FALSE(s.DiscardEpisode(e.Key()));
}

TEST(StoreResumeTest, ResumeDiscardsPartialEpisodesAndEqualsAnUninterruptedRun) {
  const auto a = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t1", 0);
  const auto b = MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "t2", 0);
  const auto c = MakeEpisode("synthetic:o4-mini", CorrectionMode::kNone, "table3", "t1", 0);
  const fs::path interrupted = FreshDir("interrupted");
  {
    Store s = Store::Create(interrupted, MakeRun());
    PlayEpisode(s, a);
    PlayEpisode(s, b);
    // c is cut off after two steps
    ASSERT_TRUE(s.BeginEpisode(c));
    ASSERT_TRUE(s.CommitStep(MakeStep(c, 1, 2, true)));
    ASSERT_TRUE(s.CommitStep(MakeStep(c, 2, 1, true)));
  }
  {
    Store s = Store::Open(interrupted);
    auto discarded = s.DiscardIncompleteEpisodes();
    ASSERT_TRUE(discarded);
    EXPECT_EQ(*discarded, 1);
    EXPECT_EQ(Count(s, "SELECT count(*) FROM steps WHERE episode_key LIKE '%|none|%'"), 0);
    EXPECT_EQ(Count(s, "SELECT count(*) FROM configs"), 1);  // c's config went with it
    auto done = s.CompletedEpisodeKeys();
    ASSERT_TRUE(done);
    EXPECT_EQ(*done, (std::set<std::string>{a.Key(), b.Key()}));
    for (const auto& e : {a, b, c}) {
      if (!done->count(e.Key())) PlayEpisode(s, e);
    }
  }
  const fs::path straight = FreshDir("straight");
  {
    Store s = Store::Create(straight, MakeRun());
    PlayEpisode(s, a);
    PlayEpisode(s, b);
    PlayEpisode(s, c);
  }
  Store r1 = Store::OpenReadOnly(interrupted);
  Store r2 = Store::OpenReadOnly(straight);
  auto d1 = CanonicalDump(r1.db(), true);
  auto d2 = CanonicalDump(r2.db(), true);
  ASSERT_TRUE(d1 && d2);
  EXPECT_EQ(*d1, *d2);
  EXPECT_NE(d1->find("## model_calls"), std::string::npos);
  // without ignoring volatile columns the step times differ
  EXPECT_NE(*CanonicalDump(r1.db(), false), *CanonicalDump(r2.db(), false));
}

}  // namespace
}  // namespace replanbench::store
