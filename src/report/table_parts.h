// The pieces the report's table builders share (tables.cc, paper_tables.cc, comparison.cc,
// diagnostics.cc): cell formats, notes, the paper's column order and the builders themselves.
// Private to src/report. Pure functions: thread-safe; no errors.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "replanbench/common/profile_label.h"
#include "replanbench/report/metrics.h"
#include "replanbench/report/report.h"
#include "replanbench/report/table.h"

namespace replanbench::report::internal {

using store::CorrectionMode;
using store::Outcome;

inline constexpr CorrectionMode kTable3Rows[] = {CorrectionMode::kNone, CorrectionMode::kExternal,
                                                 CorrectionMode::kInternal, CorrectionMode::kFull};

// The position of a correction configuration among Table 3's rows.
inline int Table3RowIndex(CorrectionMode mode) {
  for (int i = 0; i < 4; ++i) {
    if (kTable3Rows[i] == mode) return i;
  }
  return 4;
}

inline constexpr const char* kSyntheticNote =
    "[synthetic] marks results of synthetic model profiles (configs/synthetic_profiles.json): "
    "simulated model behaviour calibrated to the paper, not measurements of a real model.";
inline constexpr const char* kIntervalNote =
    "Intervals: Wilson 95 % at the effective sample size n / deff, deff = 1 + (m - 1) ICC with "
    "the intra-scenario correlation of the steps of one scenario (a cluster: its steps under "
    "every seed, since every seed replays the same scenarios), over every scenario of the "
    "cell; see docs/ARCHITECTURE.md.";
inline constexpr const char* kScoringNote =
    "Scoring: an episode ends at its first failed step (SelectionFailure, ExecutionFailure, "
    "Unexecutable; Algorithm 1 returns) and its unreached steps count as failed. The paper does "
    "not say; this is the paper layout's default, and table3_scoring sets it beside the other "
    "reading (the episode continues with the next instruction), with NotReached counts.";

inline std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

inline std::string Pct(double p) { return Fmt("%.0f%%", 100 * p); }

inline std::string CiText(const Interval& ci) {
  std::string out = "[";  // appended, not "[" + ...: GCC 12's -Wrestrict misfires on that
  out += Fmt("%.0f", 100 * ci.lo) + ", " + Fmt("%.0f", 100 * ci.hi) + "]";
  return out;
}

inline std::string PropCell(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  return Pct(cp.p) + " " + CiText(cp.ci);
}

// A percentage with its interval and its counts: "88% [80, 93] (53/60)".
inline std::string PropCountCell(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  return PropCell(cp) + " (" + std::to_string(cp.successes) + "/" + std::to_string(cp.n) + ")";
}

inline std::string CountCell(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  return std::to_string(cp.successes) + "/" + std::to_string(cp.n) + " (" +
         Fmt("%.1f%%", 100 * cp.p) + ") " + CiText(cp.ci);
}

inline std::string VlmName(const std::string& vlm, bool synthetic) {
  const VlmSpecName spec = SplitVlmSpec(vlm);
  // the built-in perfect model: the ceiling
  if (spec.kind == VlmSpecKind::kOracle) return "oracle [oracle]";
  // the built-in pixel agent: a classical perception baseline, not a model
  if (spec.kind == VlmSpecKind::kPixel) return "pixel [pixel]";
  const std::string& name = spec.profile;
  return synthetic ? name + " [synthetic]" : name;
}

inline int PaperOrder(const std::string& vlm) {
  const std::string col = PaperColumn(vlm);
  if (col == "o4-mini") return 0;
  if (col == "5.4-mini (medium)") return 1;
  if (col == "5.4-mini (none)") return 2;
  return 3;
}

inline std::vector<std::string> OrderedVlms(std::set<std::string> vlms) {
  std::vector<std::string> out(vlms.begin(), vlms.end());
  std::stable_sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return PaperOrder(a) < PaperOrder(b);
  });
  return out;
}

inline Table EmptyTable(const std::string& id, const std::string& title, const std::string& why) {
  Table t;
  t.id = id;
  t.title = title;
  t.header = {{{"Note"}}};
  t.rows = {{{why}}};
  t.align = "l";
  return t;
}

// The variant the paper tables use: "paper" when present, else the first one.
inline std::string PaperVariant(const RunData& run, const std::string& set) {
  std::set<std::string> variants;
  for (const auto& [key, c] : run.configs) {
    if (c.scenario_set == set) variants.insert(c.variant);
  }
  if (variants.empty() || variants.count("paper")) return "paper";
  return *variants.begin();
}

inline bool AnySynthetic(const RunData& run) {
  for (const auto& [key, c] : run.configs) {
    if (c.synthetic) return true;
  }
  return false;
}

// Task success of the steps of one category, clustered by episode, for episodes matching.
template <class Pred>
ClusteredProportion CategoryProportion(const RunData& run, const std::string& category,
                                       Pred match) {
  ClusterSet clusters;  // by scenario, over seeds
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (!match(c)) continue;
    Cluster cl;
    for (const StepRow& s : e.steps) {
      if (e.InfraStep(s)) continue;
      if (s.category != category) continue;
      ++cl.size;
      cl.successes += StepTaskSuccess(s);
    }
    if (cl.size) clusters.Add(e.scenario_id, cl);
  }
  return ClusteredWilson(clusters.Clusters());
}

struct Table1Row {
  const char* category;
  const char* task;
  const char* label;
};
inline constexpr Table1Row kTable1Rows[] = {
    {"position_adjustment", "Object Fixation", "Position adjustment (Left / Right)"},
    {"initial_selection", "Tool Preparation", "Initial selection"},
    {"corrective_selection", "Tool Preparation", "Corrective selection (Replanning)"},
};

inline const CellMetrics* FindCell(const std::vector<CellMetrics>& cells, const std::string& vlm,
                                   const std::string& set, const std::string& variant,
                                   CorrectionMode mode) {
  for (const CellMetrics& m : cells) {
    if (m.key.vlm_config == vlm && m.key.scenario_set == set && m.key.variant == variant &&
        m.key.corrections == mode) {
      return &m;
    }
  }
  return nullptr;
}

// Selection latency over the table3 steps of one VLM configuration.
inline const LatencyRow* SelectionLatency(const std::vector<LatencyRow>& rows,
                                          const std::string& vlm) {
  const LatencyRow* best = nullptr;
  for (const LatencyRow& r : rows) {
    if (r.vlm_config == vlm && r.role == "selection" && (!best || r.calls > best->calls)) {
      best = &r;
    }
  }
  return best;
}

inline std::string LatencyText(const LatencyRow* r) {
  if (!r) return "n/a";
  return Fmt("%.3g s", r->mean_s) + (r->modelled ? " (modelled)" : " (measured)");
}

// Which Table 1 cell the paper comparison uses: full correction, o4-mini when present.
inline std::optional<ConfigRow> Table1Reference(const RunData& run) {
  std::optional<ConfigRow> best;
  int best_score = -1;
  for (const auto& [key, c] : run.configs) {
    if (c.scenario_set != "table1") continue;
    const int score =
        (c.corrections == CorrectionMode::kFull) * 2 + (PaperColumn(c.vlm_config) == "o4-mini");
    if (score > best_score) {
      best = c;
      best_score = score;
    }
  }
  return best;
}

// the paper's tables (paper_tables.cc)
Table BuildTable1(const RunData& run);
Table BuildTable3(const RunData& run, const std::vector<CellMetrics>& cells);
// Table 3's cells under the episode-continues convention: the continue cells of the run itself,
// or those of a second run of the Table 3 grid (ReportOptions::scoring_run).
struct ContinuedCells {
  std::vector<CellMetrics> cells;  // scored under Scoring::kEpisodeContinues
  std::string variant;             // the variant they are found under
  std::string run_id;              // the second run's id; "" when they are this run's
  std::vector<CellMetrics> cut;    // the second run's cells under Scoring::kEpisodeEnds
};
Table BuildTable3Scoring(const RunData& ends_run, const std::vector<CellMetrics>& ends,
                         const ContinuedCells& continues);
Table BuildAdversarial(const RunData& run);
// the external checker's false negatives per cell with External Correction (external_fn.cc)
Table BuildExternalFalseNegatives(const RunData& run, bool any_synthetic);
// the comparison with the paper's values and its findings (comparison.cc)
Table BuildFindings(const RunData& run, const std::vector<CellMetrics>& cells);
Table BuildComparison(const RunData& run, const std::vector<CellMetrics>& cells);
// diagnostics (diagnostics.cc)
Table BuildMetrics(const std::vector<CellMetrics>& cells, bool any_synthetic);
Table BuildConfusion(const std::vector<CellMetrics>& cells, bool any_synthetic);
Table BuildConfusionTurns(const std::vector<CellMetrics>& cells, bool any_synthetic);
Table BuildLatency(const RunData& run, bool any_synthetic);
Table BuildTokens(const RunData& run, bool any_synthetic);
Table BuildPaired(const RunData& run, bool any_synthetic);
Table BuildFailureCauses(const RunData& run, bool any_synthetic);
Table BuildVisualVerification(const RunData& run);
Table BuildVisualObservability(const RunData& run);

}  // namespace replanbench::report::internal
