#include "replanbench/report/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/report/report.h"

namespace replanbench::report {

namespace {

using store::CorrectionMode;

constexpr CorrectionMode kRows[] = {CorrectionMode::kNone, CorrectionMode::kExternal,
                                    CorrectionMode::kInternal, CorrectionMode::kFull};

int RowIndex(CorrectionMode mode) {
  for (int i = 0; i < 4; ++i) {
    if (kRows[i] == mode) return i;
  }
  return 4;
}

// the single parameter a configuration name sets, or nullopt
std::optional<std::pair<std::string, std::pair<std::string, double>>> SweepOf(
    const std::string& vlm) {
  // a name with braces that is no label is not a sweep point either
  const Result<std::optional<ProfileLabel>> label = ReadProfileLabel(vlm);
  if (!label || !*label || (*label)->overrides.size() != 1) return std::nullopt;
  return std::make_pair((*label)->base, (*label)->overrides.front());
}

std::string Label(const std::string& vlm, bool synthetic) {
  const std::string name = SplitVlmSpec(vlm).profile;
  return synthetic ? name + " [synthetic]" : name;
}

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string Ci(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  std::string text = "[";  // built in steps: GCC 12 warns (-Wrestrict) on "[" + std::string
  text += Fmt("%.1f", 100 * cp.ci.lo) + ", " + Fmt("%.1f", 100 * cp.ci.hi) + "]";
  return text;
}

std::string Percent(const ClusteredProportion& cp) {
  return cp.n ? Fmt("%.1f", 100 * cp.p) : "n/a";
}

std::string DataUrl(const std::string& svg) {
  return "data:image/svg+xml;base64," +
         Base64Encode(std::vector<std::uint8_t>(svg.begin(), svg.end()));
}

}  // namespace

std::vector<SweepSeries> ComputeSweeps(const RunData& recorded) {
  const RunData run = Rescore(recorded, Scoring::kEpisodeEnds);
  std::map<std::tuple<std::string, std::string, std::string, std::string>, SweepSeries> series;
  for (const CellMetrics& m : ComputeCellMetrics(run)) {
    const auto sweep = SweepOf(m.key.vlm_config);
    if (!sweep) continue;
    const auto& [base, parameter_value] = *sweep;
    SweepSeries& s = series[{base, parameter_value.first, m.key.scenario_set, m.key.variant}];
    s.base = base;
    s.parameter = parameter_value.first;
    s.scenario_set = m.key.scenario_set;
    s.variant = m.key.variant;
    s.synthetic = s.synthetic || m.synthetic;
    SweepPoint p;
    p.corrections = m.key.corrections;
    p.value = parameter_value.second;
    p.episodes = m.episodes;
    p.task = m.task;
    p.selection = m.selection;
    s.points.push_back(p);
  }
  std::vector<SweepSeries> out;
  for (auto& [key, s] : series) {
    std::sort(s.points.begin(), s.points.end(), [](const SweepPoint& a, const SweepPoint& b) {
      return std::make_pair(RowIndex(a.corrections), a.value) <
             std::make_pair(RowIndex(b.corrections), b.value);
    });
    out.push_back(std::move(s));
  }
  return out;
}

Table BuildSweepTable(const RunData& run) {
  Table t;
  t.id = "sweep";
  t.title = "Sensitivity: Task and Selection Success against one synthetic-profile parameter.";
  t.header = {{{"VLM"},
               {"Parameter"},
               {"Value"},
               {"Set"},
               {"Variant"},
               {"Corrections"},
               {"Configuration"},
               {"Episodes"},
               {"Steps"},
               {"Task successes"},
               {"Task Succ. (%)"},
               {"Task 95% CI (%)"},
               {"Reached steps"},
               {"Selection successes"},
               {"Sel. Succ. (%)"},
               {"Sel. 95% CI (%)"}}};
  t.align = "ll" + std::string(1, 'c') + "llll" + std::string(9, 'c');
  bool synthetic = false;
  for (const SweepSeries& s : ComputeSweeps(run)) {
    synthetic = synthetic || s.synthetic;
    for (const SweepPoint& p : s.points) {
      t.rows.push_back({{Label(s.base, s.synthetic)},
                        {s.parameter},
                        {FormatNumber(p.value)},
                        {s.scenario_set},
                        {s.variant},
                        {store::CorrectionModeName(p.corrections)},
                        {FormatProfileLabel({s.base, {{s.parameter, p.value}}})},
                        {std::to_string(p.episodes)},
                        {std::to_string(p.task.n)},
                        {std::to_string(p.task.successes)},
                        {Percent(p.task)},
                        {Ci(p.task)},
                        {std::to_string(p.selection.n)},
                        {std::to_string(p.selection.successes)},
                        {Percent(p.selection)},
                        {Ci(p.selection)}});
    }
  }
  if (t.rows.empty()) {
    t.rows.push_back({{"no sweep in this run (a grid's \"sweep\", grids/README.md)", 16}});
  }
  t.notes.push_back(
      "Each value is its own VLM configuration, named BASE{PARAMETER=VALUE}: the base profile "
      "with that one parameter set (configs/synthetic_profiles.json, vlm/synthetic.h). The "
      "episodes of every value share their seeds, so the points differ by the parameter only.");
  t.notes.push_back(
      "Task Succ. over the counted steps, Sel. Succ. over the reached steps (the episode ends "
      "at its first failed step); 95% clustered Wilson intervals, clusters = scenarios.");
  if (synthetic) {
    t.notes.push_back(
        "[synthetic] marks results of synthetic model profiles: simulated model behaviour, "
        "not measurements of a real model.");
  }
  return t;
}

std::string SweepSectionHtml(const RunData& run) {
  const std::vector<SweepSeries> sweeps = ComputeSweeps(run);
  if (sweeps.empty()) return "";
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::ostringstream out;
  out << "<section id=\"sweep\"><h2>Sensitivity</h2>\n";
  for (const SweepSeries& s : sweeps) {
    for (int metric = 0; metric < 2; ++metric) {
      LineChart chart;
      chart.title = std::string(metric == 0 ? "Task Success" : "Selection Success") + " vs " +
                    s.parameter + ": " + Label(s.base, s.synthetic) + ", " + s.scenario_set;
      chart.x_label = s.parameter;
      chart.y_label = "success (%), 95% CI";
      for (CorrectionMode mode : kRows) {
        LineSeries line;
        line.name = Table3RowLabel(mode);
        for (const SweepPoint& p : s.points) {
          if (p.corrections != mode) continue;
          const ClusteredProportion& cp = metric == 0 ? p.task : p.selection;
          line.x.push_back(p.value);
          line.y.push_back(cp.n ? 100 * cp.p : kNaN);
          line.lo.push_back(cp.n ? 100 * cp.ci.lo : kNaN);
          line.hi.push_back(cp.n ? 100 * cp.ci.hi : kNaN);
        }
        if (!line.x.empty()) chart.series.push_back(line);
      }
      const std::string caption = chart.title +
                                  " per correction configuration; whiskers: clustered Wilson "
                                  "95% intervals (the sweep table has the numbers).";
      out << "<figure><img class=\"chart sweep-chart\" alt=\"" << EscapeHtml(chart.title)
          << "\" src=\"" << DataUrl(RenderLineChartSvg(chart)) << "\"><figcaption>"
          << EscapeHtml(caption) << "</figcaption></figure>\n";
    }
  }
  out << "</section>\n";
  return out.str();
}

}  // namespace replanbench::report
