#include "store_fixture.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

namespace replanbench::store::testing {

namespace fs = std::filesystem;

namespace {

fs::path TestRoot() {
  return fs::temp_directory_path() / ("rb_store_tests." + std::to_string(::getpid()));
}

// removes this process's test folders at exit (RB_KEEP_TEST_OUTPUT keeps them)
struct CleanupAtExit {
  ~CleanupAtExit() {
    std::error_code ec;
    if (!std::getenv("RB_KEEP_TEST_OUTPUT")) fs::remove_all(TestRoot(), ec);
  }
} cleanup_at_exit;

}  // namespace

fs::path FreshDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = TestRoot() /
                 (std::string(info ? info->test_suite_name() : "suite") + "." +
                  (info ? info->name() : "test")) /
                 name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

RunRecord MakeRun(const std::string& run_id, const std::string& grid) {
  RunRecord r;
  r.run_id = run_id;
  r.created_utc = "2026-12-15T00:00:00.000Z";
  r.git_revision = "abc123";
  r.grid_hash = grid;
  r.provenance_json = R"({"git_revision":"abc123","seed":7})";
  r.config_json = R"({"pricing":{"o4-mini":{"input_usd_per_mtok":1.1,"output_usd_per_mtok":4.4}}})";
  return r;
}

EpisodeRecord MakeEpisode(const std::string& vlm, CorrectionMode mode, const std::string& set,
                          const std::string& scenario, int trial, int num_steps) {
  EpisodeRecord e;
  e.config.vlm_config = vlm;
  e.config.corrections = mode;
  e.config.scenario_set = set;
  e.config.seed = 7;
  e.config.synthetic = vlm.rfind("synthetic:", 0) == 0;
  e.scenario_id = set + "/" + scenario;
  e.scenario_file = "scenarios/" + set + "/" + scenario + ".json";
  e.trial = trial;
  e.task = "fixation";
  e.arm = "left";
  e.num_steps = num_steps;
  e.seed = 0xfedcba9876543210ull;  // above 2^63: stored bit-cast
  e.started_utc = "2026-12-15T00:00:01.000Z";
  return e;
}

StepRecord MakeStep(const EpisodeRecord& e, int step_index, int attempts, bool success,
                    const std::string& category) {
  StepRecord s;
  s.episode_key = e.Key();
  s.step_index = step_index;
  s.instruction = "a little more to the left, please";
  s.category = category;
  s.expectation_json = R"({"axis":"x","sign":1,"min_fraction":0.3})";
  s.outcome = Outcome::kSuccess;
  s.internal_rejections = attempts - 1;
  s.final_selection = {"12", "40", "7"};
  s.judge_task_success = success;
  s.judge_selection_valid = success;
  s.funnel.sampled = 100;
  s.funnel.collision_free = 61;
  s.funnel.reachable = 40;
  s.funnel.plannable = 33;
  s.context_json = R"([{"kind":"instruction","text":"a little more to the left, please"},)"
                   R"({"kind":"target","text":"12, 40, 7"},{"kind":"success","text":"Success"}])";
  s.started_utc = NowUtcIso();
  s.finished_utc = NowUtcIso();
  s.wall_s = 1.25;
  for (int a = 1; a <= attempts; ++a) {
    AttemptRecord at;
    at.attempt_index = a;
    at.selection = {std::to_string(a), "40", "7"};
    at.selection_reason = "moves the gripper \"left\", i.e. +x, by 3 cm";
    at.format_valid = true;
    const bool last = a == attempts;
    at.internal_verdict = last ? InternalVerdict::kAccept : InternalVerdict::kRejectConsistency;
    at.internal_reason = last ? "" : "candidate 1 moves right, not left";
    at.truth_selection_consistent = last ? success : false;
    at.executed = last;
    if (last) {
      at.execution_ok = true;
      at.external_verdict = ExternalVerdict::kYes;
      at.judge_task_success = success;
      at.judge_selection_valid = success;
      at.truth_execution_succeeded = success;
      at.judge_detail_json = R"({"displacement_m":0.031})";
      at.before_image = ImageRef{"aa" + std::string(62, '0'), 64, 48, "before"};
      at.after_image = ImageRef{"bb" + std::string(62, '0'), 64, 48, "after"};
    }
    for (int c = 0; c < (last ? 3 : 2); ++c) {
      ModelCallRecord call;
      call.call_index = c;
      call.role = c == 0 ? "selection" : c == 1 ? "internal" : "external";
      call.backend = "synthetic";
      call.model_id = e.config.vlm_config;
      call.request_hash =
          "req-" + std::to_string(step_index) + "-" + std::to_string(a) + "-" + std::to_string(c);
      call.prompt_template_hash = "tmpl-" + call.role;
      call.latency_s = c == 0 ? 17.5 : 9.0;
      call.latency_modelled = true;
      call.prompt_tokens = 1200;
      call.completion_tokens = 300;
      call.reasoning_tokens = 200;
      call.raw_answer = "{\"ids\": [12, 40, 7],\n \"reason\": \"left, then up\"}";
      call.parsed_json = R"({"ids":[12,40,7]})";
      call.outcome_class = "ok";
      at.calls.push_back(call);
    }
    s.attempts.push_back(at);
  }
  return s;
}

void PlayEpisode(Store& store, const EpisodeRecord& e) {
  ASSERT_TRUE(store.BeginEpisode(e)) << e.Key();
  for (int i = 1; i <= e.num_steps; ++i) {
    auto r = store.CommitStep(MakeStep(e, i, 1 + (i % 2), i != 3));
    ASSERT_TRUE(r) << r.error().ToString();
  }
  auto r = store.FinishEpisode(e.Key(), Outcome::kSuccess, NowUtcIso(), 5.0);
  ASSERT_TRUE(r) << r.error().ToString();
}

std::int64_t Count(Store& s, const std::string& sql) {
  auto n = s.db().QueryInt(sql);
  EXPECT_TRUE(n) << sql;
  return n ? *n : -1;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace replanbench::store::testing
