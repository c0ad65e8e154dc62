// ReadRun gives back, typed, exactly the records the store was given.
#include "replanbench/store/reader.h"

#include <gtest/gtest.h>

#include "store_fixture.h"

namespace replanbench::store {
namespace {

using testing::FreshDir;
using testing::MakeEpisode;
using testing::MakeRun;
using testing::MakeStep;

void ExpectSameImage(const std::optional<ImageRef>& a, const std::optional<ImageRef>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (!a) return;
  EXPECT_EQ(a->sha256, b->sha256);
  EXPECT_EQ(a->width, b->width);
  EXPECT_EQ(a->height, b->height);
  EXPECT_EQ(a->kind, b->kind);
}

void ExpectSameStep(const StepRecord& w, const StepRecord& r) {
  EXPECT_EQ(r.episode_key, w.episode_key);
  EXPECT_EQ(r.step_index, w.step_index);
  EXPECT_EQ(r.instruction, w.instruction);
  EXPECT_EQ(r.category, w.category);
  EXPECT_EQ(r.expectation_json, w.expectation_json);
  EXPECT_EQ(r.outcome, w.outcome);
  EXPECT_EQ(r.internal_rejections, w.internal_rejections);
  EXPECT_EQ(r.external_rejections, w.external_rejections);
  EXPECT_EQ(r.final_selection, w.final_selection);
  EXPECT_EQ(r.judge_task_success, w.judge_task_success);
  EXPECT_EQ(r.judge_selection_valid, w.judge_selection_valid);
  EXPECT_EQ(r.funnel.sampled, w.funnel.sampled);
  EXPECT_EQ(r.funnel.collision_free, w.funnel.collision_free);
  EXPECT_EQ(r.funnel.reachable, w.funnel.reachable);
  EXPECT_EQ(r.funnel.plannable, w.funnel.plannable);
  EXPECT_EQ(r.context_json, w.context_json);
  EXPECT_EQ(r.error, w.error);
  EXPECT_EQ(r.wall_s, w.wall_s);
  ASSERT_EQ(r.attempts.size(), w.attempts.size());
  for (std::size_t i = 0; i < w.attempts.size(); ++i) {
    const AttemptRecord& a = w.attempts[i];
    const AttemptRecord& b = r.attempts[i];
    EXPECT_EQ(b.attempt_index, a.attempt_index);
    EXPECT_EQ(b.selection, a.selection);
    EXPECT_EQ(b.selection_reason, a.selection_reason);
    EXPECT_EQ(b.format_valid, a.format_valid);
    EXPECT_EQ(b.internal_verdict, a.internal_verdict);
    EXPECT_EQ(b.internal_reason, a.internal_reason);
    EXPECT_EQ(b.executed, a.executed);
    EXPECT_EQ(b.execution_ok, a.execution_ok);
    EXPECT_EQ(b.external_verdict, a.external_verdict);
    EXPECT_EQ(b.judge_task_success, a.judge_task_success);
    EXPECT_EQ(b.judge_selection_valid, a.judge_selection_valid);
    EXPECT_EQ(b.judge_detail_json, a.judge_detail_json);
    EXPECT_EQ(b.truth_selection_consistent, a.truth_selection_consistent);
    EXPECT_EQ(b.truth_execution_succeeded, a.truth_execution_succeeded);
    ExpectSameImage(b.before_image, a.before_image);
    ExpectSameImage(b.after_image, a.after_image);
    ExpectSameImage(b.initial_image, a.initial_image);
    ASSERT_EQ(b.calls.size(), a.calls.size());
    for (std::size_t c = 0; c < a.calls.size(); ++c) {
      EXPECT_EQ(b.calls[c].call_index, a.calls[c].call_index);
      EXPECT_EQ(b.calls[c].role, a.calls[c].role);
      EXPECT_EQ(b.calls[c].model_id, a.calls[c].model_id);
      EXPECT_EQ(b.calls[c].request_hash, a.calls[c].request_hash);
      EXPECT_EQ(b.calls[c].latency_s, a.calls[c].latency_s);
      EXPECT_EQ(b.calls[c].latency_modelled, a.calls[c].latency_modelled);
      EXPECT_EQ(b.calls[c].prompt_tokens, a.calls[c].prompt_tokens);
      EXPECT_EQ(b.calls[c].completion_tokens, a.calls[c].completion_tokens);
      EXPECT_EQ(b.calls[c].reasoning_tokens, a.calls[c].reasoning_tokens);
      EXPECT_EQ(b.calls[c].raw_answer, a.calls[c].raw_answer);
      EXPECT_EQ(b.calls[c].parsed_json, a.calls[c].parsed_json);
      EXPECT_EQ(b.calls[c].outcome_class, a.calls[c].outcome_class);
    }
  }
}

TEST(ReaderTest, ReadsBackWhatWasWritten) {
  const auto dir = FreshDir("run");
  std::vector<StepRecord> written;
  std::string key;
  {
    Store s = Store::Create(dir, MakeRun());
    const EpisodeRecord e =
        MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0, 3);
    key = e.Key();
    ASSERT_TRUE(s.BeginEpisode(e));
    for (int i = 1; i <= 3; ++i) {
      written.push_back(MakeStep(e, i, 1 + (i % 2), i != 2));
      ASSERT_TRUE(s.CommitStep(written.back()));
    }
    ASSERT_TRUE(s.FinishEpisode(key, Outcome::kSuccess, "", 2.5));
    // a second, incomplete episode
    ASSERT_TRUE(s.BeginEpisode(
        MakeEpisode("synthetic:o4-mini", CorrectionMode::kNone, "table3", "trial_02", 0, 3)));
  }
  Store s = Store::OpenReadOnly(dir);
  const StoredRun run = ReadRun(s);
  ASSERT_EQ(run.runs.size(), 1u);
  EXPECT_EQ(run.runs[0].run_id, "test-run");
  EXPECT_EQ(run.incomplete_episodes, 1);
  ASSERT_EQ(run.configs.size(), 2u);
  ASSERT_EQ(run.episodes.size(), 1u);
  const StoredEpisode& e = run.episodes[0];
  EXPECT_EQ(e.key, key);
  EXPECT_TRUE(e.complete);
  EXPECT_EQ(e.outcome, Outcome::kSuccess);
  EXPECT_EQ(e.wall_s, 2.5);
  EXPECT_EQ(e.record.Key(), key);
  EXPECT_EQ(e.record.seed, 0xfedcba9876543210ull);  // bit-cast back to unsigned
  EXPECT_EQ(e.record.config.corrections, CorrectionMode::kFull);
  EXPECT_TRUE(e.record.config.synthetic);
  EXPECT_EQ(run.configs.at(e.config_key).record.Key(), e.config_key);
  ASSERT_EQ(e.steps.size(), 3u);
  for (int i = 0; i < 3; ++i) ExpectSameStep(written[i], e.steps[i]);
  // the typed pricing of the run's configuration echo
  ASSERT_EQ(run.pricing.count("o4-mini"), 1u);
  EXPECT_EQ(run.pricing.at("o4-mini").input_usd_per_mtok, 1.1);
  EXPECT_EQ(run.pricing.at("o4-mini").output_usd_per_mtok, 4.4);

  ReadOptions all;
  all.complete_only = false;
  const StoredRun everything = ReadRun(s, all);
  ASSERT_EQ(everything.episodes.size(), 2u);
  EXPECT_FALSE(everything.episodes[1].complete);
}

TEST(ReaderTest, AValueThatDoesNotParseNamesTheColumn) {
  const auto dir = FreshDir("run");
  {
    Store s = Store::Create(dir, MakeRun());
    const EpisodeRecord e =
        MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0, 1);
    ASSERT_TRUE(s.BeginEpisode(e));
    ASSERT_TRUE(s.CommitStep(MakeStep(e, 1, 1, true)));
    ASSERT_TRUE(s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 1.0));
    // the schema's CHECKs keep enum names valid; a selection that is JSON but no id array is not
    ASSERT_TRUE(s.db().Exec("UPDATE attempts SET selection_json = '{\"ids\": [1]}';"));
  }
  Store s = Store::OpenReadOnly(dir);
  const std::string row =
      "table attempts, row (episode_key=" +
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0, 1).Key() +
      ", step_index=1, attempt_index=1), column selection_json";
  try {
    ReadRun(s);
    FAIL() << "expected a StoreError";
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(row), std::string::npos) << what;
    EXPECT_NE(what.find("a JSON array of strings"), std::string::npos) << what;
  }
  // resume reads the same rows through the same decoder
  try {
    (void)s.ReadSteps(
        MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0, 1).Key());
    FAIL() << "expected a StoreError";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find(row), std::string::npos) << e.what();
  }
}

TEST(ReaderTest, AFailureKindOutsideTheNamesIsAnErrorNotADefault) {
  const auto dir = FreshDir("run");
  const EpisodeRecord e =
      MakeEpisode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 0, 1);
  {
    Store s = Store::Create(dir, MakeRun());
    ASSERT_TRUE(s.BeginEpisode(e));
    StepRecord step = MakeStep(e, 1, 1, true);
    step.attempts[0].failure_kind = FailureKind::kNoPlan;
    ASSERT_TRUE(s.CommitStep(step));
    ASSERT_TRUE(s.FinishEpisode(e.Key(), Outcome::kSuccess, "", 1.0));
  }
  {
    Store s = Store::OpenReadOnly(dir);
    EXPECT_EQ(ReadRun(s).episodes.at(0).steps.at(0).attempts.at(0).failure_kind,
              FailureKind::kNoPlan);
    EXPECT_EQ(s.ReadSteps(e.Key()).at(0).attempts.at(0).failure_kind, FailureKind::kNoPlan);
  }
  {
    // past the schema's CHECK, as a damaged or hand-edited database would be
    Store s = Store::Open(dir);
    ASSERT_TRUE(s.db().Exec("PRAGMA ignore_check_constraints = ON;"));
    ASSERT_TRUE(s.db().Exec("UPDATE attempts SET failure_kind = 'gremlins';"));
  }
  Store s = Store::OpenReadOnly(dir);
  try {
    ReadRun(s);
    FAIL() << "expected a StoreError";
  } catch (const StoreError& err) {
    EXPECT_NE(std::string(err.what()).find("column failure_kind"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("\"gremlins\""), std::string::npos) << err.what();
  }
}

TEST(ReaderTest, PricingIsReadStrictly) {
  const nlohmann::json ok = nlohmann::json::parse(
      R"({"o4-mini": {"input_usd_per_mtok": 1.1, "output_usd_per_mtok": 4.4}})");
  JsonReader r(ok, "grid.json", "$.pricing");
  const Pricing p = ReadPricing(r);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p.at("o4-mini").output_usd_per_mtok, 4.4);
  EXPECT_EQ(PricingJson(p), ok);

  const nlohmann::json extra = nlohmann::json::parse(
      R"({"o4-mini": {"input_usd_per_mtok": 1.1, "output_usd_per_mtok": 4.4, "cached": 0.3}})");
  JsonReader bad(extra, "grid.json", "$.pricing");
  try {
    ReadPricing(bad);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cached"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace replanbench::store
