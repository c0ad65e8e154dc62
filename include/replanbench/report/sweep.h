// Sensitivity sweeps: Task and Selection Success per correction configuration against one
// synthetic-profile parameter ("when does External Correction pay off").
//
// A sweep point is a VLM configuration whose name sets exactly one profile parameter,
// "synthetic:o4-mini{fn_logit_base=-1.5}" (common/profile_label.h; a grid's "sweep" makes them,
// grids/README.md). Points are grouped into series by (base configuration, parameter, scenario
// set, variant); each series has one point per (correction configuration, value). Names that
// set several parameters are not sweep points. Every sweep point of the shipped profiles is
// synthetic and labelled so.
#pragma once

#include <string>
#include <vector>

#include "replanbench/report/metrics.h"
#include "replanbench/report/table.h"

namespace replanbench::report {

struct SweepPoint {
  store::CorrectionMode corrections = store::CorrectionMode::kFull;
  double value = 0;  // the parameter's value
  int episodes = 0;
  ClusteredProportion task;       // over counted steps (metrics.h)
  ClusteredProportion selection;  // over reached steps
};

struct SweepSeries {
  std::string base;       // "synthetic:o4-mini"
  std::string parameter;  // "fn_logit_base"
  std::string scenario_set, variant;
  bool synthetic = false;
  std::vector<SweepPoint> points;  // by Table 3's row order, then by value
};

// The sweeps of `run` as scored by Rescore(run, Scoring::kEpisodeEnds), ordered by (base,
// parameter, set, variant).
std::vector<SweepSeries> ComputeSweeps(const RunData& run);

// The table `sweep`: one row per point, with counts, percentages and intervals as numbers.
Table BuildSweepTable(const RunData& run);

// report.html's sensitivity section: per series two line charts (Task and Selection Success
// against the parameter, one line per correction configuration, clustered Wilson whiskers) as
// <img class="chart sweep-chart"> data URLs; "" when the run has no sweep.
std::string SweepSectionHtml(const RunData& run);

// A line chart with interval whiskers, drawn by PLplot's svg device. x is the parameter's
// value; y values and whiskers are percentages in [0, 100]; NaN = no point.
struct LineSeries {
  std::string name;
  std::vector<double> x, y, lo, hi;
};
struct LineChart {
  std::string title, x_label, y_label;
  std::vector<LineSeries> series;
};
// SVG text of the chart.
std::string RenderLineChartSvg(const LineChart& chart, int width_px = 760, int height_px = 360);

}  // namespace replanbench::report
