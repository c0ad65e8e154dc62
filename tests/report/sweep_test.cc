// Sensitivity sweeps on an in-memory run: the points, the table, and the plot in Chromium.
#include "replanbench/report/sweep.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <regex>

#include "chromium.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

namespace fs = std::filesystem;
using store::CorrectionMode;
using store::Outcome;

StepRow Passed(int index, bool ok) {
  store::StepRecord r;
  r.step_index = index;
  r.outcome = ok ? Outcome::kSuccess : Outcome::kExecutionFailure;
  r.judge_task_success = ok;
  r.judge_selection_valid = true;
  store::AttemptRecord a;
  a.executed = true;
  a.format_valid = true;
  r.attempts = {a};
  return StepRow(std::move(r));
}

// Sweep points of o4-mini's fn_logit_base at -3, -2, -1 under none and full, four one-step
// trials each: full passes 4, 3, 1 trials (more false negatives as the base rate rises), none
// passes 2 at every value; plus a plain configuration, which is no sweep point.
RunData SweepRun() {
  RunData run;
  const std::pair<const char*, double> vlms[] = {{"synthetic:o4-mini{fn_logit_base=-3}", -3},
                                                 {"synthetic:o4-mini{fn_logit_base=-2}", -2},
                                                 {"synthetic:o4-mini{fn_logit_base=-1}", -1},
                                                 {"synthetic:o4-mini", 0}};
  for (const auto& [vlm, value] : vlms) {
    for (CorrectionMode mode : {CorrectionMode::kNone, CorrectionMode::kFull}) {
      ConfigRow c;
      c.vlm_config = vlm;
      c.corrections = mode;
      c.scenario_set = "table3";
      c.variant = "paper";
      c.synthetic = true;
      c.key = std::string(vlm) + "|" + store::CorrectionModeName(mode);
      run.configs[c.key] = c;
      const int passes = mode == CorrectionMode::kNone ? 2 : value == -3 ? 4 : value == -2 ? 3 : 1;
      for (int t = 0; t < 4; ++t) {
        EpisodeRow e;
        e.key = c.key + "/trial#" + std::to_string(t);
        e.config_key = c.key;
        e.scenario_id = "table3/trial_0" + std::to_string(t + 1);
        e.task = "fixation";
        e.num_steps = 1;
        e.steps = {Passed(1, t < passes)};
        e.outcome = e.steps[0].outcome;
        run.episodes.push_back(e);
      }
    }
  }
  return run;
}

TEST(SweepTest, PointsPerCorrectionConfigurationAndValue) {
  const auto sweeps = ComputeSweeps(SweepRun());
  ASSERT_EQ(sweeps.size(), 1u);
  const SweepSeries& s = sweeps[0];
  EXPECT_EQ(s.base, "synthetic:o4-mini");
  EXPECT_EQ(s.parameter, "fn_logit_base");
  EXPECT_EQ(s.scenario_set, "table3");
  EXPECT_TRUE(s.synthetic);
  ASSERT_EQ(s.points.size(), 6u);
  // Table 3's row order (none first), then by value
  EXPECT_EQ(s.points[0].corrections, CorrectionMode::kNone);
  EXPECT_EQ(s.points[0].value, -3);
  EXPECT_EQ(s.points[3].corrections, CorrectionMode::kFull);
  const int full_successes[] = {4, 3, 1};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.points[i].task.successes, 2);
    EXPECT_EQ(s.points[3 + i].value, -3 + i);
    EXPECT_EQ(s.points[3 + i].task.successes, full_successes[i]);
    EXPECT_EQ(s.points[3 + i].task.n, 4);
    EXPECT_EQ(s.points[3 + i].selection.n, 4);
    EXPECT_EQ(s.points[3 + i].episodes, 4);
  }
}

TEST(SweepTest, TableHasOneRowPerPointWithNumbers) {
  const auto j = ToJson(BuildSweepTable(SweepRun()));
  ASSERT_EQ(j["rows"].size(), 6u);
  const auto& row = j["rows"][4];
  EXPECT_EQ(row["VLM"], "o4-mini [synthetic]");
  EXPECT_EQ(row["Parameter"], "fn_logit_base");
  EXPECT_EQ(row["Value"], "-2");
  EXPECT_EQ(row["Corrections"], "full");
  EXPECT_EQ(row["Configuration"], "synthetic:o4-mini{fn_logit_base=-2}");
  EXPECT_EQ(row["Task successes"], "3");
  EXPECT_EQ(row["Steps"], "4");
  EXPECT_EQ(row["Task Succ. (%)"], "75.0");
  EXPECT_EQ(row["Sel. Succ. (%)"], "100.0");
  // no sweep: one row saying so
  const auto none = ToJson(BuildSweepTable(RunData{}));
  ASSERT_EQ(none["rows"].size(), 1u);
  EXPECT_NE(none["rows"][0]["VLM"].get<std::string>().find("no sweep"), std::string::npos);
}

TEST(SweepTest, SweepPointsAreNoPaperColumns) {
  EXPECT_EQ(PaperColumn("synthetic:o4-mini{fn_logit_base=-2}"), "");
  EXPECT_EQ(PaperColumn("synthetic:o4-mini"), "o4-mini");
}

TEST(SweepTest, LineChartIsPlplotSvg) {
  LineChart chart;
  chart.title = "t";
  chart.x_label = "fn_logit_base";
  chart.y_label = "y";
  chart.series = {{"full", {-3, -2, -1}, {100, 75, 25}, {60, 40, 5}, {100, 95, 60}},
                  {"none", {-3, -2, -1}, {50, NAN, 50}, {20, NAN, 20}, {80, NAN, 80}}};
  const std::string svg = RenderLineChartSvg(chart);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
}

// The sensitivity section of report.html: two charts (Task, Selection) that Chromium decodes.
TEST(SweepTest, PlotRendersInHeadlessChromium) {
  const RunData run = SweepRun();
  const std::string html = RenderHtml(run, BuildTables(run), ReportOptions{});
  EXPECT_NE(html.find("<section id=\"sweep\">"), std::string::npos);
  EXPECT_NE(html.find("Task Success vs fn_logit_base: o4-mini [synthetic], table3"),
            std::string::npos);
  RB_REQUIRE_CHROMIUM();
  const fs::path dir =
      fs::temp_directory_path() / "rb_report_tests" / ("sweep." + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "report.html", std::ios::binary);
    out << html;
  }
  const auto dom = testing::DumpDom(dir / "report.html", dir);
  ASSERT_TRUE(dom.has_value());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(*dom, m, std::regex("data-sweep-charts=\"(\\d+)\"")))
      << dom->substr(0, 400);
  EXPECT_EQ(std::stoi(m[1]), 2);
  ASSERT_TRUE(std::regex_search(*dom, m, std::regex("data-images-total=\"(\\d+)\"")));
  const int total = std::stoi(m[1]);
  ASSERT_TRUE(std::regex_search(*dom, m, std::regex("data-images-rendered=\"(\\d+)\"")));
  EXPECT_EQ(std::stoi(m[1]), total) << "some charts did not decode";
  if (!std::getenv("RB_KEEP_TEST_OUTPUT")) fs::remove_all(dir, ec);
}

}  // namespace
}  // namespace replanbench::report
