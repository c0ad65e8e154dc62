// The paper's tables, the comparison with its published values, and the report files.
//
// `replanbench report --db PATH --out DIR` calls WriteReport: for each table below it writes
// DIR/<id>.md, .csv, .tex (booktabs) and .json, plus DIR/report.md (every table), and
// DIR/report.html (one self-contained file: tables, PLplot bar charts with interval whiskers,
// and a per-episode timeline with before/after images inlined as data URLs).
//
// Threads: BuildTables is pure; PLplot is process-global, so plotting is serialised by a lock.
// Errors: a report folder or file that cannot be written, and a bad paper-values file, are
// InputErrors naming the file.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "replanbench/report/funnel.h"
#include "replanbench/report/metrics.h"
#include "replanbench/report/table.h"
#include "replanbench/store/store.h"

namespace replanbench::report {

// One number the paper prints.
struct PaperValue {
  std::string table;       // "Table 1", "Table 3", "adversarial"
  std::string vlm_column;  // PaperColumn() name; "" for Table 1 / adversarial
  store::CorrectionMode corrections = store::CorrectionMode::kFull;
  std::string metric;  // "task", "selection", "latency", a Table 1 category,
                       // "internal", "external"
  double value = 0;    // a fraction in [0, 1], or seconds for "latency"
  int successes = -1;  // k of k/n where the paper gives counts, else -1
  int n = -1;
  int sample_n = -1;  // the paper's denominator where it gives no counts (Table 3: 100 steps)
};
// The data file of the paper's published values, relative to the source root (DataPath).
inline constexpr const char* kPaperValuesFile = "configs/paper_values.json";
// Reads a paper-values file strictly: {"description": "...", "values": [{"table", "vlm_column"
// (Table 3), "corrections", "metric", and either "value" (with "steps", the paper's
// denominator, where it states one) or "successes" and "n"}]}. An unknown
// key, table, column, metric or correction name, or a fraction outside [0, 1], is an
// InputError naming the file and the path inside it. Values keep the file's order.
std::vector<PaperValue> LoadPaperValues(const std::filesystem::path& file);
// The paper's simulation results from kPaperValuesFile, loaded on first use: Table 1 (20/20,
// 10/10, 9/10), Table 3 (three VLM configurations x four correction configurations, Task /
// Selection Success, selection latency), and the adversarial tests (10/10 internal, 10/10
// external).
const std::vector<PaperValue>& PaperValues();
// The paper's funnel from kPaperValuesFile's "funnel": {"samples", "mean", "sd", "min", "max"}
// (strict: a missing or unknown key, or min > max, is an InputError naming the file).
PaperFunnel LoadPaperFunnel(const std::filesystem::path& file);
const PaperFunnel& PaperFunnelValue();

// Table 3's row label for a correction configuration ("w/o Both (Baseline)", ...).
const char* Table3RowLabel(store::CorrectionMode mode);

struct ReportTables {
  Table table1;           // success by task and instruction category
  Table table3;           // correction modules x VLM configurations
  Table table3_scoring;   // Table 3's cells under both scoring conventions
  Table adversarial;      // detection rates of the isolated checker tests
  Table comparison;       // the paper's values beside ours, with the difference
  Table findings;         // the paper's qualitative findings on our Table 3 cells
  Table metrics;          // every cell: success, outcomes, attempts per step
  Table failure_causes;   // the root cause of every failed step per cell (causes.h)
  Table external_fn;      // each External Correction cell's ExecutionFailures by what it rejected
  Table confusion;        // checker confusion matrices against ground truth
  Table confusion_turns;  // FN / FP per turn 1..5
  Table latency;          // per role, measured vs modelled
  Table tokens;           // tokens and cost
  Table paired;           // clustered paired tests between correction configurations
  Table harness_checks;   // physics warnings and infeasible steps per cell (checks.h)
  Table funnel;           // the fixation task's candidate funnel per arm (funnel.h)
  Table sweep;            // sensitivity sweeps of a synthetic-profile parameter (sweep.h)
  Table grip;             // the grip task by instruction class (grip.h)
  Table grip_figures;     // the grip task's slip and pad force per step (grip.h)
  Table visual;           // External verdicts against the judge per view level (visual.cc)
  Table visual_observability;  // the image evidence of the External calls per view level
  // Every table, in the registry's order.
  std::vector<const Table*> All() const;
};

// One table of the report: its id (the files' stem, the HTML anchor) and its member of
// ReportTables. The registry lists every table once, in report order; report.html's table list,
// WriteReport's files and the tests' expected ids derive from it.
struct TableEntry {
  const char* id;
  Table ReportTables::*table;
};
const std::vector<TableEntry>& TableRegistry();

// `continue_run`, when given, is a second run of the Table 3 grid played with
// loop.after_failure = "continue" (grids/table3_continue.json): table3_scoring's Episode
// continues column comes from its cells (else from this run's continue cells, if any), and the
// table says in how many cells that run, cut at each episode's first failure, equals this one.
ReportTables BuildTables(const RunData& run, const RunData* continue_run = nullptr);

// The motion of one executed attempt beside its report (video::ReplayEpisode makes them):
// files relative to the report folder.
struct AttemptMedia {
  std::string video;  // WebM, played in report.html's timeline
  std::string strip;  // PNG motion strip: report.md, and where the video cannot play
};

struct ReportOptions {
  int max_timeline_episodes = 24;  // the timeline shows failures first, then successes
  int thumbnail_width = 240;       // pixels; images are downscaled before inlining
  // by AttemptMediaKey; attempts without an entry show their before/after images only
  std::map<std::string, AttemptMedia> media;
  // a run of the Table 3 grid under loop.after_failure = "continue" for table3_scoring
  // (BuildTables' continue_run); empty: none
  std::filesystem::path scoring_run;
};

// "<episode key>|<step>|<attempt>" (1-based), the key of ReportOptions::media.
std::string AttemptMediaKey(const std::string& episode, int step, int attempt);

// The keys of the episodes the HTML timeline shows, in its order (failures and corrections
// first, at most max_timeline_episodes).
std::vector<std::string> TimelineEpisodes(const RunData& run, const ReportOptions& options);

// Writes every table in every format plus report.md and report.html into `out_dir`; returns
// the files written.
std::vector<std::filesystem::path> WriteReport(store::Store& store,
                                               const std::filesystem::path& out_dir,
                                               const ReportOptions& options = {});

// The HTML report as a string (WriteReport writes it to report.html).
std::string RenderHtml(const RunData& run, const ReportTables& tables,
                       const ReportOptions& options);

// A grouped bar chart with interval whiskers, drawn by PLplot's svg device. Values and
// whiskers are percentages in [0, 100].
struct BarSeries {
  std::string name;
  std::vector<double> value, lo, hi;  // one per group; NaN value = no bar
};
struct BarChart {
  std::string title, y_label;
  std::vector<std::string> groups;
  std::vector<BarSeries> series;
};
// SVG text of the chart.
std::string RenderBarChartSvg(const BarChart& chart, int width_px = 760, int height_px = 360);

}  // namespace replanbench::report
