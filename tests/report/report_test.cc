// `report` on a small fixture database built here through the store API. Expected numbers are
// computed independently with SQL on the same database.
#include "replanbench/report/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include "chromium.h"
#include "replanbench/common/image.h"
#include "replanbench/common/provenance.h"
#include "replanbench/store/store.h"

namespace replanbench::report {
namespace {

namespace fs = std::filesystem;
using store::CorrectionMode;
using store::Outcome;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A small scene-like image: a coloured square whose position encodes the frame.
Image Frame(int index) {
  Image img(96, 72, 3);
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      std::uint8_t* p = img.At(x, y);
      p[0] = 230;
      p[1] = 232;
      p[2] = 235;
      const int cx = 10 + (index * 7) % 70;
      if (x >= cx && x < cx + 16 && y >= 28 && y < 44) {
        p[0] = 200;
        p[1] = static_cast<std::uint8_t>(40 + index * 13);
        p[2] = 40;
      }
    }
  }
  return img;
}

store::ModelCallRecord Call(int index, const std::string& role, const std::string& vlm,
                            double latency) {
  store::ModelCallRecord c;
  c.call_index = index;
  c.role = role;
  c.backend = "synthetic";
  c.model_id = "synthetic/" + vlm.substr(vlm.find(':') + 1);
  c.request_hash = "req";
  c.prompt_template_hash = "tmpl";
  c.latency_s = latency;
  c.latency_modelled = true;
  c.prompt_tokens = 1000;
  c.completion_tokens = 200;
  c.reasoning_tokens = 150;
  c.raw_answer = "{\"ids\": [1, 2, 3]}";
  c.parsed_json = R"({"ids":[1,2,3]})";
  return c;
}

class Fixture {
 public:
  explicit Fixture(const fs::path& dir) : store_(store::Store::Create(dir, Run())) {}

  static store::RunRecord Run() {
    store::RunRecord r;
    r.run_id = "fixture";
    r.git_revision = "abc123";
    r.grid_hash = "g";
    r.provenance_json = R"({"seed":7})";
    r.config_json =
        R"({"pricing":{"synthetic/o4-mini":{"input_usd_per_mtok":1.1,"output_usd_per_mtok":4.4}}})";
    return r;
  }

  store::EpisodeRecord Episode(const std::string& vlm, CorrectionMode mode, const std::string& set,
                               const std::string& scenario, int steps,
                               const std::string& task = "fixation",
                               const std::string& options_json = "{}") {
    store::EpisodeRecord e;
    e.config.vlm_config = vlm;
    e.config.corrections = mode;
    e.config.scenario_set = set;
    e.config.seed = 7;
    e.config.synthetic = true;
    e.config.options_json = options_json;
    e.scenario_id = set + "/" + scenario;
    e.scenario_file = "scenarios/" + e.scenario_id + ".json";
    e.task = task;
    e.arm = "left";
    e.num_steps = steps;
    EXPECT_TRUE(store_.BeginEpisode(e));
    return e;
  }

  // An attempt with images and calls; `executed` adds the after image and external call.
  store::AttemptRecord Attempt(const store::EpisodeRecord& e, int index, bool executed) {
    store::AttemptRecord a;
    a.attempt_index = index;
    a.selection = {"3", "8", "12"};
    a.selection_reason = "candidate 3 moves the gripper left by 4 cm";
    a.format_valid = true;
    a.before_image = *store_.PutImage(Frame(frame_), "before");
    const bool internal = e.config.corrections == CorrectionMode::kInternal ||
                          e.config.corrections == CorrectionMode::kFull;
    const bool external = e.config.corrections == CorrectionMode::kExternal ||
                          e.config.corrections == CorrectionMode::kFull;
    const double sel_latency = e.config.vlm_config.find("o4") != std::string::npos ? 17.0 : 3.5;
    a.calls.push_back(Call(0, "selection", e.config.vlm_config, sel_latency));
    if (internal) {
      a.internal_verdict = store::InternalVerdict::kAccept;
      a.calls.push_back(Call(1, "internal", e.config.vlm_config, 12.0));
    }
    a.truth_selection_consistent = true;
    if (executed) {
      a.executed = true;
      a.execution_ok = true;
      a.after_image = *store_.PutImage(Frame(++frame_), "after");
      if (external) {
        a.external_verdict = store::ExternalVerdict::kYes;
        a.calls.push_back(Call(2, "external", e.config.vlm_config, 8.0));
      }
    }
    return a;
  }

  // kinds: 'S' success, 'W' executed but wrong (judge no), 'I' SelectionFailure (3 internal
  // rejections), 'E' ExecutionFailure (3 external NOs of a correct execution), 'R' success after
  // one internal rejection, 'X' infrastructure error.
  void Step(const store::EpisodeRecord& e, int index, char kind,
            const std::string& category = "position_adjustment") {
    store::StepRecord s;
    s.episode_key = e.Key();
    s.step_index = index;
    s.instruction = "move a little more to the left";
    s.category = category;
    s.started_utc = s.finished_utc = store::NowUtcIso();
    s.valid_candidates = next_valid_;
    next_valid_ = 6;
    if (e.task == "fixation") {
      // a funnel per step that differs between steps (the funnel table recounts it)
      const int plannable = 10 + (++funnels_ % 7);
      s.funnel = {100, plannable + 9, plannable + 1, plannable};
    }
    switch (kind) {
      case 'S':
      case 'W': {
        auto a = Attempt(e, 1, true);
        a.judge_task_success = a.judge_selection_valid = kind == 'S';
        a.truth_execution_succeeded = kind == 'S';
        a.truth_selection_consistent = kind == 'S';
        s.attempts.push_back(a);
        s.outcome = Outcome::kSuccess;
        s.judge_task_success = s.judge_selection_valid = kind == 'S';
        break;
      }
      case 'R': {
        auto bad = Attempt(e, 1, false);
        bad.internal_verdict = store::InternalVerdict::kRejectConsistency;
        bad.internal_reason = "candidate 3 moves right";
        bad.truth_selection_consistent = false;
        s.attempts.push_back(bad);
        auto good = Attempt(e, 2, true);
        good.judge_task_success = good.judge_selection_valid = true;
        good.truth_execution_succeeded = true;
        s.attempts.push_back(good);
        s.internal_rejections = 1;
        s.outcome = Outcome::kSuccess;
        s.judge_task_success = s.judge_selection_valid = true;
        break;
      }
      case 'I':
        for (int i = 1; i <= 3; ++i) {
          auto a = Attempt(e, i, false);
          a.internal_verdict = store::InternalVerdict::kRejectConsistency;
          a.internal_reason = "opposite direction";
          a.truth_selection_consistent = false;
          s.attempts.push_back(a);
        }
        s.internal_rejections = 3;
        s.outcome = Outcome::kSelectionFailure;
        break;
      case 'E':
        for (int i = 1; i <= 3; ++i) {
          auto a = Attempt(e, i, true);
          a.external_verdict = store::ExternalVerdict::kNo;
          a.external_reason = "no visible change";
          a.judge_task_success = a.judge_selection_valid = true;
          a.truth_execution_succeeded = true;
          s.attempts.push_back(a);
        }
        s.external_rejections = 3;
        s.outcome = Outcome::kExecutionFailure;
        s.judge_task_success = s.judge_selection_valid = true;
        break;
      case 'X':
        s.outcome = Outcome::kInfraError;
        s.error = "http_status: 503 after 4 attempts";
        break;
    }
    for (auto& a : s.attempts) {
      if (a.executed) a.physics_warnings = next_warnings_;
    }
    next_warnings_.clear();
    auto r = store_.CommitStep(s);
    ASSERT_TRUE(r) << r.error().ToString();
  }

  void Finish(const store::EpisodeRecord& e, Outcome o, const std::string& error = "") {
    ASSERT_TRUE(store_.FinishEpisode(e.Key(), o, "", 1.0, error));
  }

  // Plays the pattern: one char per step; the episode ends at the first I/E/X.
  void Play(const std::string& vlm, CorrectionMode mode, const std::string& scenario,
            const std::string& pattern) {
    const auto e = Episode(vlm, mode, "table3", scenario, 5);
    Outcome end = Outcome::kSuccess;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
      Step(e, static_cast<int>(i) + 1, pattern[i]);
      if (pattern[i] == 'I') end = Outcome::kSelectionFailure;
      if (pattern[i] == 'E') end = Outcome::kExecutionFailure;
      if (pattern[i] == 'X') end = Outcome::kInfraError;
      if (end != Outcome::kSuccess) break;
    }
    Finish(e, end);
  }

  store::Store& store() { return store_; }

  // The next Step's valid_candidates (then back to 6), and its executed attempts' physics
  // warnings (then none).
  void NextValid(int n) { next_valid_ = n; }
  void NextWarnings(std::vector<std::string> w) { next_warnings_ = std::move(w); }

 private:
  store::Store store_;
  int funnels_ = 0;
  int frame_ = 0;
  int next_valid_ = 6;
  std::vector<std::string> next_warnings_;
};

// The fixture run: Table 3 for two VLMs x four corrections x four trials, Table 1, adversarial.
void BuildFixture(Fixture& f) {
  const std::string vlms[] = {"synthetic:o4-mini", "synthetic:5.4-mini-none"};
  for (const std::string& vlm : vlms) {
    const bool o4 = vlm.find("o4") != std::string::npos;
    f.Play(vlm, CorrectionMode::kNone, "trial_01", "SSWSS");
    f.Play(vlm, CorrectionMode::kNone, "trial_02", o4 ? "SSSSS" : "SWSWS");
    f.Play(vlm, CorrectionMode::kNone, "trial_03", "SSSSW");
    f.Play(vlm, CorrectionMode::kNone, "trial_04", "SSSSS");
    f.Play(vlm, CorrectionMode::kInternal, "trial_01", "SSRSS");
    f.Play(vlm, CorrectionMode::kInternal, "trial_02", o4 ? "SSSSS" : "SRSI");
    f.Play(vlm, CorrectionMode::kInternal, "trial_03", "SSSSR");
    f.Play(vlm, CorrectionMode::kInternal, "trial_04", "SSSSS");
    f.Play(vlm, CorrectionMode::kExternal, "trial_01", o4 ? "SSE" : "SSWSS");
    f.Play(vlm, CorrectionMode::kExternal, "trial_02", "SSSSS");
    f.Play(vlm, CorrectionMode::kExternal, "trial_03", "SSSSW");
    f.Play(vlm, CorrectionMode::kExternal, "trial_04", "SSSSS");
    f.Play(vlm, CorrectionMode::kFull, "trial_01", o4 ? "SSE" : "SSRSS");
    f.Play(vlm, CorrectionMode::kFull, "trial_02", "SSSSS");
    f.Play(vlm, CorrectionMode::kFull, "trial_03", "SSRSS");
    f.Play(vlm, CorrectionMode::kFull, "trial_04", o4 ? "SSX" : "SSSSS");  // one infra error
  }
  // Table 1: four fixation trials, three tool trials (initial, then corrective)
  const std::string vlm = "synthetic:o4-mini";
  for (int t = 0; t < 4; ++t) {
    auto e = f.Episode(vlm, CorrectionMode::kFull, "table1", "fix_" + std::to_string(t), 1);
    if (t == 3) {  // the harness checks: a warned attempt on an infeasible (yet passed) step
      f.NextWarnings({"mjWARN_BADQACC x3 (info 7)", "mjWARN_CONTACTFULL x1 (info 100)"});
      f.NextValid(2);
    }
    f.Step(e, 1, 'S', "position_adjustment");
    f.Finish(e, Outcome::kSuccess);
  }
  for (int t = 0; t < 3; ++t) {
    auto e =
        f.Episode(vlm, CorrectionMode::kFull, "table1", "tool_" + std::to_string(t), 2, "tools");
    f.Step(e, 1, 'S', "initial_selection");
    if (t == 1) f.NextValid(0);  // no tool satisfies the instruction
    f.Step(e, 2, t == 2 ? 'W' : 'S', "corrective_selection");
    f.Finish(e, Outcome::kSuccess);
  }
  // adversarial: three internal cases (all caught), three external cases (two caught)
  for (int t = 0; t < 3; ++t) {
    auto e = f.Episode(vlm, CorrectionMode::kFull, "adversarial", "int_" + std::to_string(t), 1);
    f.Step(e, 1, 'R', "adversarial_internal");
    f.Finish(e, Outcome::kSuccess);
  }
  for (int t = 0; t < 3; ++t) {
    auto e = f.Episode(vlm, CorrectionMode::kFull, "adversarial", "ext_" + std::to_string(t), 1);
    store::StepRecord s;
    s.episode_key = e.Key();
    s.step_index = 1;
    s.instruction = "move left";
    s.category = "adversarial_external";
    auto a = f.Attempt(e, 1, true);
    a.truth_execution_succeeded = false;  // the instruction was not executed
    a.judge_task_success = false;
    a.external_verdict = t < 2 ? store::ExternalVerdict::kNo : store::ExternalVerdict::kYes;
    a.external_reason = t < 2 ? "the gripper did not move" : "";
    s.attempts.push_back(a);
    s.outcome = t < 2 ? Outcome::kExecutionFailure : Outcome::kSuccess;
    s.judge_task_success = false;
    ASSERT_TRUE(f.store().CommitStep(s));
    f.Finish(e, s.outcome);
  }
  // an incomplete episode: left out of every metric
  f.Episode(vlm, CorrectionMode::kNone, "table3", "trial_09", 5);
}

// Independent SQL count of task successes / counted steps of a Table 3 cell.
std::pair<int, int> SqlTaskSuccess(store::Store& s, const std::string& vlm,
                                   const std::string& mode) {
  const std::string cell = "c.vlm_config = '" + vlm + "' AND c.corrections = '" + mode +
                           "' AND c.scenario_set = 'table3' AND e.status = 'complete'";
  const auto ok = s.db().QueryInt(
      "SELECT count(*) FROM steps st JOIN episodes e USING (episode_key) JOIN configs c USING "
      "(config_key) WHERE " +
      cell + " AND st.outcome = 'Success' AND st.judge_task_success = 1");
  // counted steps: num_steps of episodes that did not end in InfraError
  const auto n = s.db().QueryInt(
      "SELECT coalesce(sum(e.num_steps), 0) FROM episodes e JOIN configs c USING (config_key) "
      "WHERE " +
      cell + " AND e.outcome <> 'InfraError'");
  const auto infra_recorded = s.db().QueryInt(
      "SELECT count(*) FROM steps st JOIN episodes e USING (episode_key) JOIN configs c USING "
      "(config_key) WHERE " +
      cell +
      " AND e.outcome = 'InfraError' AND st.outcome <> "
      "'InfraError'");
  EXPECT_TRUE(ok && n && infra_recorded);
  return {static_cast<int>(*ok), static_cast<int>(*n + *infra_recorded)};
}

class ReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // one folder per process: ctest runs each test in its own process, possibly in parallel
    dir_ = new fs::path(fs::temp_directory_path() / "rb_report_tests" /
                        ("fixture_run." + std::to_string(::getpid())));
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    Fixture f(*dir_ / "run");
    BuildFixture(f);
    out_ = new fs::path(*dir_ / "report");
    files_ = new std::vector<fs::path>(WriteReport(f.store(), *out_));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    if (!std::getenv("RB_KEEP_TEST_OUTPUT")) fs::remove_all(*dir_, ec);
    delete dir_;
    delete out_;
    delete files_;
  }
  static store::Store Open() { return store::Store::OpenReadOnly(*dir_ / "run"); }
  static fs::path* dir_;
  static fs::path* out_;
  static std::vector<fs::path>* files_;
};
fs::path* ReportTest::dir_ = nullptr;
fs::path* ReportTest::out_ = nullptr;
std::vector<fs::path>* ReportTest::files_ = nullptr;

TEST_F(ReportTest, VisualVerificationScoresExternalVerdictsAgainstTheJudge) {
  const nlohmann::json j = nlohmann::json::parse(ReadFile(*out_ / "visual_verification.json"));
  ASSERT_FALSE(j["rows"].empty());
  const std::string text = j.dump();
  EXPECT_NE(text.find("FN rate (after successful executions)"), std::string::npos);
  EXPECT_NE(text.find("FP rate (after failed executions)"), std::string::npos);
  const nlohmann::json o = nlohmann::json::parse(ReadFile(*out_ / "visual_observability.json"));
  ASSERT_FALSE(o["rows"].empty());
}

TEST_F(ReportTest, WritesEveryTableInEveryFormat) {
  ASSERT_EQ(TableRegistry().size(), 21u);
  for (const TableEntry& entry : TableRegistry()) {
    const std::string id = entry.id;
    for (const char* ext : {".md", ".csv", ".tex", ".json"}) {
      const fs::path f = *out_ / (std::string(id) + ext);
      EXPECT_TRUE(fs::exists(f)) << f;
      EXPECT_GT(fs::file_size(f), 20u) << f;
    }
  }
  EXPECT_TRUE(fs::exists(*out_ / "report.html"));
  EXPECT_TRUE(fs::exists(*out_ / "report.md"));
  EXPECT_TRUE(fs::exists(*out_ / "summary.json"));
  const std::string tex = ReadFile(*out_ / "table3.tex");
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("\\multicolumn{2}{c}{\\textbf{o4-mini [synthetic]}}"), std::string::npos);
}

TEST_F(ReportTest, FunnelMatchesAnIndependentSqlCount) {
  store::Store s = Open();
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "funnel.json"));
  const std::string where =
      " FROM steps st JOIN episodes e USING (episode_key) WHERE e.status = 'complete' AND "
      "e.task = 'fixation' AND e.arm = 'left' AND st.funnel_plannable IS NOT NULL";
  int checked = 0;
  for (const char* stage : {"sampled", "collision_free", "reachable", "plannable"}) {
    const std::string col = std::string("st.funnel_") + stage;
    const auto n = s.db().QueryInt("SELECT count(*)" + where);
    const auto lo = s.db().QueryInt("SELECT min(" + col + ")" + where);
    const auto hi = s.db().QueryInt("SELECT max(" + col + ")" + where);
    const auto sum = s.db().QueryInt("SELECT sum(" + col + ")" + where);
    ASSERT_TRUE(n && lo && hi && sum);
    ASSERT_GT(*n, 0);
    for (const auto& row : j["rows"]) {
      if (row["Arm"] != "left" || row["Stage"] != stage) continue;
      ++checked;
      EXPECT_EQ(row["Steps"], std::to_string(*n)) << stage;
      EXPECT_EQ(row["Min"], std::to_string(*lo)) << stage;
      EXPECT_EQ(row["Max"], std::to_string(*hi)) << stage;
      char mean[32];
      std::snprintf(mean, sizeof(mean), "%.1f", double(*sum) / double(*n));
      EXPECT_EQ(row["Mean"], mean) << stage;
    }
  }
  EXPECT_EQ(checked, 4);  // every stage of the left arm has its row
}

TEST_F(ReportTest, Table3CellsMatchAnIndependentSqlCount) {
  store::Store s = Open();
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "table3.json"));
  ASSERT_EQ(j["rows"].size(), 5u);  // four correction rows and the latency row
  const std::map<std::string, std::string> rows = {{"none", "w/o Both (Baseline)"},
                                                   {"external", "w/o Internal"},
                                                   {"internal", "w/o External"},
                                                   {"full", "Full (Internal + External)"}};
  int checked = 0;
  for (const auto& row : j["rows"]) {
    for (const auto& [mode, label] : rows) {
      if (row["Correction Modules"] != label) continue;
      for (const std::string vlm : {"synthetic:o4-mini", "synthetic:5.4-mini-none"}) {
        const std::string column = vlm.substr(10) + " [synthetic] / Task Succ.";
        const auto [ok, n] = SqlTaskSuccess(s, vlm, mode);
        ASSERT_GT(n, 0);
        const int pct = static_cast<int>(std::lround(100.0 * ok / n));
        const std::string cell = row[column];
        EXPECT_EQ(cell.rfind(std::to_string(pct) + "% [", 0), 0u)
            << vlm << " " << mode << ": " << cell << " vs " << ok << "/" << n;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 8);
  // the paper prints "-" for Sel. Succ. without internal correction
  EXPECT_EQ(j["rows"][1]["o4-mini [synthetic] / Sel. Succ."], "-");
  // latency row: modelled, labelled, one value spanning both columns
  const std::string latency = j["rows"][4]["o4-mini [synthetic] / Task Succ."];
  EXPECT_EQ(latency, "17 s (modelled)");
  EXPECT_EQ(j["rows"][4]["5.4-mini-none [synthetic] / Task Succ."], "3.5 s (modelled)");
  bool synthetic_note = false, scoring_note = false, reached_note = false;
  for (const auto& note : j["notes"]) {
    const std::string n = note.get<std::string>();
    synthetic_note = synthetic_note || n.find("synthetic") != std::string::npos;
    scoring_note = scoring_note || n.find("paper layout's default") != std::string::npos;
    reached_note = reached_note || n.find("the steps the episode reached") != std::string::npos;
  }
  EXPECT_TRUE(synthetic_note);
  EXPECT_TRUE(scoring_note);
  EXPECT_TRUE(reached_note);
  // Sel. Succ. shows its denominator: o4-mini full "SSE.. SSSSS SSRSS" (the episode that ended
  // in an infrastructure error is missing) reached 13 of its 15 counted steps, all valid
  const std::string sel = j["rows"][3]["o4-mini [synthetic] / Sel. Succ."];
  EXPECT_NE(sel.find("(13/13)"), std::string::npos) << sel;
}

TEST_F(ReportTest, ScoringTableSaysWhatAnEndEpisodeRunCannotGive) {
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "table3_scoring.json"));
  ASSERT_EQ(j["rows"].size(), 8u);  // two VLMs x four correction configurations
  int found = 0;
  for (const auto& row : j["rows"]) {
    EXPECT_EQ(row["Episode continues / Task Succ."], "n/a");
    if (row["VLM"] == "o4-mini [synthetic]" && row["Corrections"] == "Full (Internal + External)") {
      ++found;
      // "SSE.. SSSSS SSRSS": 15 steps (the episode that ended in an infrastructure error is
      // missing), the two after the ExecutionFailure not reached
      EXPECT_EQ(row["Episode ends (default) / Steps"], "15");
      EXPECT_EQ(row["Episode ends (default) / NotReached"], "2");
    }
  }
  EXPECT_EQ(found, 1) << "the o4-mini Full row is missing";
}

TEST(ScoringTest, BothReadingsFromARunThatContinued) {
  const fs::path dir =
      fs::temp_directory_path() / "rb_report_tests" / ("scoring." + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  {
    Fixture f(dir / "run");
    const std::string continued = R"({"after_failure":"continue"})";
    const std::string vlm = "synthetic:o4-mini";
    const std::string patterns[] = {"SESSS", "SSSSS"};
    for (int t = 0; t < 2; ++t) {
      const auto e = f.Episode(vlm, CorrectionMode::kFull, "table3",
                               "trial_0" + std::to_string(t + 1), 5, "fixation", continued);
      for (int i = 0; i < 5; ++i) f.Step(e, i + 1, patterns[t][i]);
      f.Finish(e, t == 0 ? Outcome::kExecutionFailure : Outcome::kSuccess);
    }
  }
  store::Store s = store::Store::OpenReadOnly(dir / "run");
  const RunData run = LoadRun(s);
  ASSERT_EQ(run.configs.size(), 1u);
  EXPECT_TRUE(run.configs.begin()->second.continues_after_failure);
  // episode ends: "SE..." + "SSSSS" = 6/10 with 3 unreached; continues: 9/10, none unreached
  const auto ends = ComputeCellMetrics(Rescore(run, Scoring::kEpisodeEnds));
  const auto continues = ComputeCellMetrics(Rescore(run, Scoring::kEpisodeContinues));
  ASSERT_EQ(ends.size(), 1u);
  ASSERT_EQ(continues.size(), 1u);
  EXPECT_EQ(ends[0].task.successes, 6);
  EXPECT_EQ(ends[0].task.n, 10);
  EXPECT_EQ(ends[0].outcomes.at(Outcome::kNotReached), 3);
  EXPECT_EQ(ends[0].selection.n, 7);
  EXPECT_EQ(continues[0].task.successes, 9);
  EXPECT_EQ(continues[0].task.n, 10);
  EXPECT_EQ(continues[0].outcomes.count(Outcome::kNotReached), 0u);
  // the tables: Table 3 takes the default reading, table3_scoring shows both
  const ReportTables tables = BuildTables(run);
  const auto t3 = ToJson(tables.table3);
  EXPECT_EQ(t3["rows"][3]["o4-mini [synthetic] / Task Succ."].get<std::string>().rfind("60% [", 0),
            0u);
  const auto scoring = ToJson(tables.table3_scoring);
  bool found = false;
  for (const auto& row : scoring["rows"]) {
    if (row["Corrections"] != "Full (Internal + External)") continue;
    found = true;
    EXPECT_EQ(row["Episode ends (default) / NotReached"], "3");
    EXPECT_EQ(row["Episode continues / NotReached"], "0");
    EXPECT_EQ(row["Episode continues / Task Succ."].get<std::string>().rfind("90% [", 0), 0u);
    EXPECT_NE(row["Episode continues / Task Succ."].get<std::string>().find("(9/10)"),
              std::string::npos);
  }
  EXPECT_TRUE(found);
  // the steps after the cut are unreached, not failures of their own
  const auto causes = ToJson(tables.failure_causes);
  std::map<std::string, int> by_cause;
  for (const auto& row : causes["rows"]) {
    by_cause[row["cause"]] += std::stoi(row["steps"].get<std::string>());
  }
  EXPECT_EQ(by_cause["external_false_negative"], 1);
  EXPECT_EQ(by_cause["not_reached"], 3);
  fs::remove_all(dir, ec);
}

TEST(ScoringTest, EpisodeContinuesFromASecondRun) {
  const fs::path dir =
      fs::temp_directory_path() / "rb_report_tests" / ("scoring2." + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  const std::string vlm = "synthetic:o4-mini";
  // the same two trials: ended at the failure ("SE" of 5 steps), and continued after it
  for (const bool continued : {false, true}) {
    Fixture f(dir / (continued ? "continue" : "ends"));
    const std::string options = continued ? R"({"after_failure":"continue"})" : "{}";
    const std::string patterns[] = {continued ? "SESSS" : "SE", "SSSSS"};
    for (int t = 0; t < 2; ++t) {
      const auto e = f.Episode(vlm, CorrectionMode::kFull, "table3",
                               "trial_0" + std::to_string(t + 1), 5, "fixation", options);
      for (std::size_t i = 0; i < patterns[t].size(); ++i) {
        f.Step(e, static_cast<int>(i) + 1, patterns[t][i]);
      }
      f.Finish(e, t == 0 ? Outcome::kExecutionFailure : Outcome::kSuccess);
    }
  }
  store::Store ends_db = store::Store::OpenReadOnly(dir / "ends");
  store::Store continue_db = store::Store::OpenReadOnly(dir / "continue");
  const RunData ends = LoadRun(ends_db);
  const RunData continued = LoadRun(continue_db);
  // without the second run the column is n/a; with it, it is the continued run's reading
  EXPECT_EQ(ToJson(BuildTables(ends).table3_scoring)["rows"][3]["Episode continues / Steps"],
            "n/a");
  const auto scoring = ToJson(BuildTables(ends, &continued).table3_scoring);
  bool found = false;
  for (const auto& row : scoring["rows"]) {
    if (row["Corrections"] != "Full (Internal + External)") continue;
    found = true;
    EXPECT_EQ(row["Episode ends (default) / NotReached"], "3");
    EXPECT_EQ(row["Episode continues / NotReached"], "0");
    EXPECT_NE(row["Episode continues / Task Succ."].get<std::string>().find("(9/10)"),
              std::string::npos);
  }
  EXPECT_TRUE(found);
  // cut at its first failure, the continued run is the ended one: the note says so
  bool noted = false;
  for (const auto& note : scoring["notes"]) {
    const std::string text = note.get<std::string>();
    noted = noted || (text.find("run fixture (variant paper)") != std::string::npos &&
                      text.find("in 1 of 1 cells.") != std::string::npos);
  }
  EXPECT_TRUE(noted) << scoring["notes"].dump();
  fs::remove_all(dir, ec);
}

TEST(ExternalFalseNegativesTest, SplitsExecutionFailuresByWhatWasRejected) {
  const fs::path dir =
      fs::temp_directory_path() / "rb_report_tests" / ("extfn." + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  {
    Fixture f(dir / "run");
    // "E": three NOs on a successful execution; "W": a wrong execution accepted; none: no row
    const std::string options = R"({"before_image":"keep_initial"})";
    const auto a = f.Episode("synthetic:o4-mini", CorrectionMode::kFull, "table3", "trial_01", 5,
                             "fixation", options);
    f.Step(a, 1, 'S');
    f.Step(a, 2, 'E');
    f.Finish(a, Outcome::kExecutionFailure);
    const auto b = f.Episode("synthetic:o4-mini", CorrectionMode::kNone, "table3", "trial_01", 5);
    f.Step(b, 1, 'W');
    f.Finish(b, Outcome::kSuccess);
  }
  store::Store s = store::Store::OpenReadOnly(dir / "run");
  const auto j = ToJson(BuildTables(LoadRun(s)).external_fn);
  ASSERT_EQ(j["rows"].size(), 1u) << j.dump();  // the cell without External Correction is left out
  const auto& row = j["rows"][0];
  EXPECT_EQ(row["Before image"], "keep_initial");
  EXPECT_EQ(row["Corrections"], "full");
  EXPECT_EQ(row["ExecutionFailures"], "1");
  EXPECT_EQ(row["With a false negative"], "1");
  EXPECT_EQ(row["of which final state successful"], "1");
  EXPECT_EQ(row["of which every rejected move successful"], "1");
  EXPECT_EQ(row["Without (real failures)"], "0");
  EXPECT_EQ(row["False negatives"], "3");
  fs::remove_all(dir, ec);
}

TEST_F(ReportTest, MetricsSeparateInfrastructureErrorsAndCountUnreachedSteps) {
  store::Store s = Open();
  const RunData run = LoadRun(s);
  // the fixture's running episode, and "SSX" of full o4-mini: an episode that ended in an
  // infrastructure error is not a result (status failed), so it is missing, not counted
  EXPECT_EQ(run.incomplete_episodes, 2);
  const auto cells = ComputeCellMetrics(run);
  const CellMetrics* full_o4 = nullptr;
  const CellMetrics* ext_o4 = nullptr;
  for (const auto& m : cells) {
    if (m.key.vlm_config != "synthetic:o4-mini" || m.key.scenario_set != "table3") continue;
    if (m.key.corrections == CorrectionMode::kFull) full_o4 = &m;
    if (m.key.corrections == CorrectionMode::kExternal) ext_o4 = &m;
  }
  ASSERT_TRUE(full_o4 && ext_o4);
  // full: "SSE" + 5 + "SSRSS"; "SSX" is left out with all its steps
  EXPECT_EQ(full_o4->episodes, 3);
  EXPECT_EQ(full_o4->infra_steps, 0);
  EXPECT_EQ(full_o4->task.n, 15);
  EXPECT_EQ(full_o4->task.successes, 2 + 5 + 5);
  EXPECT_EQ(full_o4->task.clusters, 3);
  EXPECT_EQ(full_o4->outcomes.at(Outcome::kNotReached), 2);
  EXPECT_EQ(full_o4->outcomes.count(Outcome::kInfraError), 0u);
  // selection success counts reached steps; the ExecutionFailure step had a valid selection
  EXPECT_EQ(full_o4->selection.n, 3 + 5 + 5);
  EXPECT_EQ(full_o4->selection.successes, 13);
  // the external checker's three false negatives on the ExecutionFailure step, all at turn 3
  EXPECT_EQ(full_o4->external.fn, 3);
  EXPECT_EQ(full_o4->external_by_turn.at(3).fn, 3);
  EXPECT_EQ(full_o4->internal.tn, 1);  // the rejected attempt of "SSRSS"
  EXPECT_EQ(ext_o4->internal.Total(), 0);
  // the o4-mini selection latency is the fixture's 17 s, modelled
  EXPECT_NEAR(full_o4->selection_latency_mean_s, 17.0, 1e-12);
  EXPECT_TRUE(full_o4->selection_latency_modelled);
}

TEST_F(ReportTest, Table1AndAdversarialCounts) {
  const auto t1 = nlohmann::json::parse(ReadFile(*out_ / "table1.json"));
  ASSERT_EQ(t1["rows"].size(), 3u);
  const std::string col = "Success Rate: o4-mini [synthetic], full";
  EXPECT_EQ(t1["rows"][0][col].get<std::string>().rfind("4/4 (100.0%)", 0), 0u);
  EXPECT_EQ(t1["rows"][1][col].get<std::string>().rfind("3/3 (100.0%)", 0), 0u);
  EXPECT_EQ(t1["rows"][2][col].get<std::string>().rfind("2/3 (66.7%)", 0), 0u);
  const auto adv = nlohmann::json::parse(ReadFile(*out_ / "adversarial.json"));
  ASSERT_EQ(adv["rows"].size(), 2u);
  EXPECT_EQ(adv["rows"][0]["Detected: o4-mini [synthetic]"].get<std::string>().rfind("3/3", 0), 0u);
  EXPECT_EQ(adv["rows"][1]["Detected: o4-mini [synthetic]"].get<std::string>().rfind("2/3", 0), 0u);
}

TEST_F(ReportTest, PaperComparisonHasEveryPublishedValue) {
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "paper_comparison.json"));
  // Table 3: 12 task + 9 selection + 3 latency; Table 1: 3; adversarial: 2
  ASSERT_EQ(j["rows"].size(), 29u);
  int with_ours = 0, found = 0;
  for (const auto& row : j["rows"]) {
    if (row["This run"] != "n/a") ++with_ours;
    if (row["Quantity"] == "o4-mini, w/o Both (Baseline), Task Succ.") {
      ++found;
      EXPECT_EQ(row["Paper"], "94% of 100");
      EXPECT_EQ(row["Data"], "synthetic");
      // 18/20 vs the paper's 94 of 100: Newcombe's interval of the difference covers 0
      EXPECT_EQ(row["This run"], "18/20 (90%)");
      EXPECT_EQ(row["Consistent"], "yes");
      EXPECT_NE(row["Difference"].get<std::string>().find(" pp"), std::string::npos);
      EXPECT_EQ(row["Difference 95% CI"].get<std::string>().rfind("[-", 0), 0u);
    }
    if (row["Quantity"] == "o4-mini, Full (Internal + External), selection time") {
      ++found;
      EXPECT_EQ(row["Paper"], "17.7 s");
      EXPECT_EQ(row["Difference"], "-0.7 s");
    }
  }
  EXPECT_EQ(found, 2) << "a checked row of the comparison is missing";
  // the 5.4-mini (medium) column has no data in the fixture: 7 of its values stay n/a
  EXPECT_EQ(with_ours, 29 - 8);
}

// The paper's qualitative findings (configs/calibration.json) on the fixture's Table 3 cells: a
// finding whose cells the run lacks says so; the others hold or miss on the point estimates.
TEST_F(ReportTest, PaperFindingsSayWhichHold) {
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "paper_findings.json"));
  ASSERT_EQ(j["rows"].size(), 28u);
  std::map<std::string, std::string> holds;
  for (const auto& row : j["rows"]) {
    const std::string h = row["Holds"];
    EXPECT_TRUE(h == "holds" || h.rfind("MISSES", 0) == 0 || h == "not in this run") << h;
    holds[row["Finding"]] = h;
  }
  // the fixture has no 5.4-mini (medium) cells
  EXPECT_EQ(holds.at("5.4-mini medium: internal correction filters out every invalid candidate, "
                     "Sel. Succ. 100 % (w/o External)"),
            "not in this run");
  // the counts the README quotes: only predictions are evidence
  EXPECT_EQ(j["summary"]["findings"], 28);
}

// The Basis column reads configs/calibration.json: the declared targets are fitted, the cells
// read to choose a hand-set parameter are set from the paper (with the reason), the rest
// predicted.
TEST_F(ReportTest, PaperComparisonSaysEachCellsBasis) {
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "paper_comparison.json"));
  std::map<std::string, std::string> basis;
  for (const auto& row : j["rows"]) basis[row["Quantity"]] = row["Basis"];
  EXPECT_EQ(basis.at("o4-mini, w/o Both (Baseline), Task Succ."),
            "fitted (selection.first_choice_error)");
  EXPECT_EQ(basis.at("o4-mini, w/o Both (Baseline), Sel. Succ."),
            "fitted (selection.p_fallback_invalid)");
  EXPECT_EQ(basis.at("o4-mini, Full (Internal + External), Task Succ."),
            "fitted (external.fn_logit_base)");
  // o4-mini's internal priors were chosen reading its 100 % rows
  EXPECT_EQ(
      basis.at("o4-mini, Full (Internal + External), Sel. Succ.").rfind("set from the paper", 0),
      0u);
  EXPECT_EQ(basis.at("o4-mini, w/o Internal, Task Succ."), "predicted");
  EXPECT_EQ(basis.at("o4-mini, w/o External, Sel. Succ.").rfind("set from the paper", 0), 0u);
  EXPECT_EQ(basis.at("o4-mini, Full (Internal + External), selection time")
                .rfind("set from the paper: the modelled selection latency is the paper's", 0),
            0u);
  EXPECT_EQ(basis.at("5.4-mini (none), w/o External, Task Succ."), "fitted (internal.detection)");
  EXPECT_EQ(basis.at("5.4-mini (none), Full (Internal + External), Task Succ.")
                .rfind("set from the paper: chosen by reading the Full row", 0),
            0u);
  // the fixture has no 5.4-mini (medium) data: no basis to state
  EXPECT_EQ(basis.at("5.4-mini (medium), w/o Internal, Task Succ."), "");
  int predicted = 0;
  for (const auto& row : j["rows"]) {
    if (row["Table"] != "Table 3") {
      EXPECT_EQ(row["Basis"], "predicted") << row["Quantity"];
      ++predicted;
    }
  }
  EXPECT_EQ(predicted, 5);  // Table 1 (3) and the adversarial checks (2)
}

TEST_F(ReportTest, FailureCausesSumToEachCellsFailedSteps) {
  store::Store s = Open();
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "failure_causes.json"));
  const std::vector<std::string> columns = {"vlm", "corrections", "scenario_set", "cause", "steps"};
  EXPECT_EQ(j["columns"], columns);
  // (vlm, corrections, set) -> cause -> steps, from the table
  std::map<std::tuple<std::string, std::string, std::string>, std::map<std::string, int>> table;
  for (const auto& row : j["rows"]) {
    table[{row["vlm"], row["corrections"], row["scenario_set"]}][row["cause"]] +=
        std::stoi(row["steps"].get<std::string>());
  }
  int cells = 0;
  for (const std::string vlm : {"synthetic:o4-mini", "synthetic:5.4-mini-none"}) {
    for (const std::string mode : {"none", "internal", "external", "full"}) {
      // recomputed from the database: failed = counted steps - successes
      const auto [ok, n] = SqlTaskSuccess(s, vlm, mode);
      const auto& causes = table[{vlm.substr(10) + " [synthetic]", mode, "table3"}];
      int failed = 0, infrastructure = 0;
      for (const auto& [cause, steps] : causes) {
        (cause == "infrastructure" ? infrastructure : failed) += steps;
      }
      EXPECT_EQ(failed, n - ok) << vlm << " " << mode;
      ++cells;
      if (vlm == "synthetic:o4-mini" && mode == "full") {
        // "SSE..": the ExecutionFailure of correct executions, then two unreached steps;
        // "SS(X)": the episode that ended in an infrastructure error is missing, not a result
        // (it stays incomplete and --resume plays it again), so no cause counts its steps
        EXPECT_EQ(causes.at("external_false_negative"), 1);
        EXPECT_EQ(causes.at("not_reached"), 2);
        EXPECT_EQ(infrastructure, 0);
      }
      if (vlm == "synthetic:o4-mini" && mode == "none") {
        // "SSWSS", "SSSSW": a wrong selection executed, no check to catch it
        EXPECT_EQ(causes.at("wrong_selection_executed"), 2);
        EXPECT_EQ(causes.size(), 1u);
      }
      if (vlm == "synthetic:5.4-mini-none" && mode == "external") {
        // "SSWSS", "SSSSW" with the external checker's YES on the wrong executions
        EXPECT_EQ(causes.at("external_false_positive"), 2);
      }
      if (vlm == "synthetic:5.4-mini-none" && mode == "internal") {
        // "SRSI": three rejections of invalid selections, then the unreached step 5
        EXPECT_EQ(causes.at("selection_failure_invalid_rejected"), 1);
        EXPECT_EQ(causes.at("not_reached"), 1);
      }
    }
  }
  EXPECT_EQ(cells, 8);
  // Table 1's cell: the one wrong corrective selection
  EXPECT_EQ((table[{"o4-mini [synthetic]", "full", "table1"}]),
            (std::map<std::string, int>{{"external_false_positive", 1}}));
}

// The harness checks: warned attempts and infeasible steps per cell, against SQL.
TEST_F(ReportTest, HarnessChecksMatchAnIndependentSqlCount) {
  store::Store s = Open();
  const auto j = nlohmann::json::parse(ReadFile(*out_ / "harness_checks.json"));
  const std::string complete =
      " JOIN episodes e USING (episode_key) JOIN configs c USING (config_key) WHERE "
      "e.status = 'complete' AND c.vlm_config = 'synthetic:o4-mini' AND c.corrections = ";
  int checked = 0;
  for (const auto& row : j["rows"]) {
    if (row["VLM"] != "o4-mini [synthetic]") continue;
    const std::string cell = complete + "'" + row["Corrections"].get<std::string>() +
                             "' AND c.scenario_set = '" + row["Set"].get<std::string>() + "'";
    const auto attempts = s.db().QueryInt("SELECT count(*) FROM attempts" + cell);
    const auto warned = s.db().QueryInt("SELECT count(*) FROM attempts" + cell +
                                        " AND physics_warnings_json <> '[]'");
    const auto warnings = s.db().QueryInt(
        "SELECT coalesce(sum(json_array_length(physics_warnings_json)), 0) FROM attempts" + cell);
    const auto infeasible = s.db().QueryInt(
        "SELECT count(*) FROM steps" + cell +
        " AND ((e.task = 'fixation' AND valid_candidates < 3) OR (e.task = 'tools' AND "
        "valid_candidates = 0))");
    ASSERT_TRUE(attempts && warned && warnings && infeasible);
    EXPECT_EQ(row["Attempts"], std::to_string(*attempts)) << cell;
    EXPECT_EQ(row["Attempts with physics warnings"], std::to_string(*warned)) << cell;
    EXPECT_EQ(row["Physics warnings"], std::to_string(*warnings)) << cell;
    EXPECT_EQ(row["Infeasible steps"], std::to_string(*infeasible)) << cell;
    if (row["Set"] == "table1") {
      EXPECT_EQ(*warned, 1);
      EXPECT_EQ(*infeasible, 2);
      EXPECT_EQ(row["Warning kinds"], "mjWARN_BADQACC x1, mjWARN_CONTACTFULL x1");
      EXPECT_EQ(row["Fixation: < 3 valid"], "1");
      EXPECT_EQ(row["Tools: no such tool"], "1");
    }
    ++checked;
  }
  EXPECT_EQ(checked, 4 + 1 + 1);  // Table 3's four cells, Table 1's, the adversarial one
  // where a reader sees it: the paper tables' notes, the HTML banner and the summary
  const std::string t1 = ReadFile(*out_ / "table1.md");
  EXPECT_NE(t1.find("MuJoCo's physics warned in 1 of 10 attempts (o4-mini [synthetic] table1 "
                    "full 1); 2 of 10 played steps were infeasible"),
            std::string::npos)
      << t1;
  const auto t3 = nlohmann::json::parse(ReadFile(*out_ / "table3.json"));
  bool t3_note = false;
  for (const auto& note : t3["notes"]) {
    t3_note =
        t3_note || note.get<std::string>().find("physics warned in 0 of") != std::string::npos;
  }
  EXPECT_TRUE(t3_note);
  EXPECT_NE(ReadFile(*out_ / "report.html").find("id=\"physics-banner\""), std::string::npos);
  const auto summary = nlohmann::json::parse(ReadFile(*out_ / "summary.json"));
  int warned_total = 0;
  for (const auto& c : summary["harness_checks"]) warned_total += c["warned_attempts"].get<int>();
  EXPECT_EQ(warned_total, 1);
  // a passed infeasible step has no cause: the Table 1 causes are unchanged
}

const PaperValue* FindPaperValue(const std::vector<PaperValue>& values, const std::string& table,
                                 const std::string& column, CorrectionMode mode,
                                 const std::string& metric) {
  for (const PaperValue& v : values) {
    if (v.table == table && v.vlm_column == column && v.corrections == mode && v.metric == metric)
      return &v;
  }
  return nullptr;
}

TEST(PaperValuesTest, TheDataFileHoldsThePublishedValues) {
  const std::vector<PaperValue> values = LoadPaperValues(DataPath(kPaperValuesFile));
  // Table 3: 12 task + 9 selection + 3 latency; Table 1: 3; adversarial: 2
  ASSERT_EQ(values.size(), 29u);
  EXPECT_EQ(PaperValues().size(), values.size());
  // spot checks against the paper's text (Table 3, Section 4)
  const PaperValue* full_o4 =
      FindPaperValue(values, "Table 3", "o4-mini", CorrectionMode::kFull, "task");
  ASSERT_NE(full_o4, nullptr);
  EXPECT_DOUBLE_EQ(full_o4->value, 0.72);
  EXPECT_EQ(full_o4->n, -1);
  const PaperValue* none_sel =
      FindPaperValue(values, "Table 3", "5.4-mini (none)", CorrectionMode::kNone, "selection");
  ASSERT_NE(none_sel, nullptr);
  EXPECT_DOUBLE_EQ(none_sel->value, 0.85);
  EXPECT_EQ(FindPaperValue(values, "Table 3", "o4-mini", CorrectionMode::kExternal, "selection"),
            nullptr);  // the paper prints "-"
  const PaperValue* latency =
      FindPaperValue(values, "Table 3", "5.4-mini (none)", CorrectionMode::kFull, "latency");
  ASSERT_NE(latency, nullptr);
  EXPECT_DOUBLE_EQ(latency->value, 3.59);
  const PaperValue* corrective =
      FindPaperValue(values, "Table 1", "", CorrectionMode::kFull, "corrective_selection");
  ASSERT_NE(corrective, nullptr);
  EXPECT_EQ(corrective->successes, 9);
  EXPECT_EQ(corrective->n, 10);
  EXPECT_DOUBLE_EQ(corrective->value, 0.9);
}

TEST(PaperValuesTest, AnUnknownMetricNamesThePath) {
  const fs::path file =
      fs::temp_directory_path() / ("rb_paper_values." + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(file);
    out << R"({"values": [{"table": "Table 3", "vlm_column": "o4-mini", "corrections": "full",)"
        << R"( "metric": "speed", "value": 0.5}]})";
  }
  try {
    LoadPaperValues(file);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("$.values[0].metric"), std::string::npos) << e.what();
  }
  std::error_code ec;
  fs::remove(file, ec);
}

TEST_F(ReportTest, PairedTestsAndCost) {
  const auto paired = nlohmann::json::parse(ReadFile(*out_ / "paired_tests.json"));
  // per VLM, the 6 pairs of the four correction configurations
  EXPECT_EQ(paired["rows"].size(), 12u);
  int found = 0;
  for (const auto& row : paired["rows"]) {
    if (row["VLM"] == "o4-mini [synthetic]" && row["A"] == "none" && row["B"] == "full") {
      ++found;
      // none "SSWSS SSSSS SSSSW SSSSS" vs full "SSE.. SSSSS SSRSS SS(X)": trial 4 of full ended
      // in an infrastructure error, so it is missing and its five steps drop out (3 trials, 15
      // steps); none only: trial 1 steps 4, 5 (full stopped at E); full only: trial 3 step 5.
      // Per trial: +2, 0, -1; the four sign patterns of {2, 1} give |sums| 3 1 1 3, all >= 1:
      // p = 1.
      EXPECT_EQ(row["Trials"], "3");
      EXPECT_EQ(row["Steps"], "15");
      EXPECT_EQ(row["A only"], "2");
      EXPECT_EQ(row["B only"], "1");
      EXPECT_EQ(row["A - B (pp)"], "+6.7");
      EXPECT_EQ(row["Sign-flip p"], "1");
      EXPECT_EQ(row["Test"], "exact");
    }
    if (row["VLM"] == "5.4-mini-none [synthetic]" && row["A"] == "none" && row["B"] == "internal") {
      ++found;
      // none "SSWSS SWSWS SSSSW SSSSS" vs internal "SSRSS SRSI. SSSSR SSSSS": per trial
      // -1, 0, -1, 0; of the patterns of {1, 1}, two reach |2|: p = 0.5
      EXPECT_EQ(row["Steps"], "20");
      EXPECT_EQ(row["A only"], "1");
      EXPECT_EQ(row["B only"], "3");
      EXPECT_EQ(row["A - B (pp)"], "-10.0");
      EXPECT_EQ(row["Sign-flip p"], "0.5");
      EXPECT_GE(std::stod(row["Holm p"].get<std::string>()), 0.5);
    }
  }
  EXPECT_EQ(found, 2) << "a checked pair of the paired tests is missing";
  bool holm_note = false;
  for (const auto& note : paired["notes"]) {
    holm_note = holm_note || note.get<std::string>().find(
                                 "Holm's step-down adjustment over "
                                 "the 12 tests") != std::string::npos;
  }
  EXPECT_TRUE(holm_note);
  const std::string tokens = ReadFile(*out_ / "tokens.md");
  EXPECT_NE(tokens.find("Cost (USD)"), std::string::npos);
  const std::string latency = ReadFile(*out_ / "latency.md");
  EXPECT_NE(latency.find("modelled (synthetic)"), std::string::npos);
}

TEST_F(ReportTest, HtmlIsSelfContained) {
  const std::string html = ReadFile(*out_ / "report.html");
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  // every <img> is a data URL (std::regex would recurse too deep on the base64 payloads)
  int n = 0;
  for (auto at = html.find("<img "); at != std::string::npos; at = html.find("<img ", at + 1)) {
    const std::string tag = html.substr(at, html.find('>', at) - at);
    EXPECT_TRUE(tag.find("src=\"data:image/png;base64,") != std::string::npos ||
                tag.find("src=\"data:image/svg+xml;base64,") != std::string::npos)
        << tag.substr(0, 120);
    ++n;
  }
  EXPECT_GE(n, 4 + 20);  // charts plus timeline images
  EXPECT_NE(html.find("id=\"synthetic-banner\""), std::string::npos);
  EXPECT_NE(html.find("id=\"tbl-table3\""), std::string::npos);
  EXPECT_NE(html.find("no visible change"), std::string::npos);  // an external reason
}

TEST_F(ReportTest, ChartIsPlplotSvg) {
  BarChart chart;
  chart.title = "t";
  chart.y_label = "y";
  chart.groups = {"a", "b"};
  chart.series = {{"s1", {50, 80}, {40, 70}, {60, 90}}, {"s2", {20, NAN}, {10, NAN}, {30, NAN}}};
  const std::string svg = RenderBarChartSvg(chart);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  // PLplot's svg device: polylines for the axes and whiskers, text elements for the labels
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_NE(svg.find("<text"), std::string::npos);
  EXPECT_NE(svg.find("&#x73;&#x32;"), std::string::npos);  // the legend "s2", as entities
}

// Opens report.html in headless Chromium and checks that the tables and images render.
TEST_F(ReportTest, RendersInHeadlessChromium) {
  RB_REQUIRE_CHROMIUM();
  const fs::path shot = *dir_ / "report.png";
  const std::string flags = testing::ChromiumFlags(*dir_ / "chromium-profile");
  const std::string url = "file://" + fs::absolute(*out_ / "report.html").string();
  const auto dom = testing::DumpDom(*out_ / "report.html", *dir_);
  ASSERT_TRUE(dom.has_value()) << "chromium --dump-dom failed on " << url;
  const std::string& out = *dom;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("data-images-total=\"(\\d+)\"")))
      << out.substr(0, 500);
  const int total = std::stoi(m[1]);
  ASSERT_TRUE(std::regex_search(out, m, std::regex("data-images-rendered=\"(\\d+)\"")));
  const int rendered = std::stoi(m[1]);
  EXPECT_GE(total, 24);
  EXPECT_EQ(rendered, total) << "some images did not decode";
  ASSERT_TRUE(std::regex_search(out, m, std::regex("data-tables=\"(\\d+)\"")));
  EXPECT_EQ(std::stoi(m[1]), static_cast<int>(TableRegistry().size()));  // every table
  ASSERT_TRUE(std::regex_search(out, m, std::regex("data-table-rows=\"(\\d+)\"")));
  EXPECT_GT(std::stoi(m[1]), 40);
  // the fixture has no sweep: no sensitivity section
  ASSERT_TRUE(std::regex_search(out, m, std::regex("data-sweep-charts=\"(\\d+)\"")));
  EXPECT_EQ(std::stoi(m[1]), 0);
  // with RB_KEEP_TEST_OUTPUT set, a screenshot for people to look at (not compared)
  if (std::getenv("RB_KEEP_TEST_OUTPUT")) {
    const std::string screenshot = "chromium " + flags + " --window-size=1400,2400 --screenshot='" +
                                   shot.string() + "' '" + url + "' >/dev/null 2>&1";
    EXPECT_EQ(std::system(screenshot.c_str()), 0);
    EXPECT_TRUE(fs::exists(shot));
  }
}

}  // namespace
}  // namespace replanbench::report
