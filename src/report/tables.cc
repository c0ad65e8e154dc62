// The paper's tables and the report's own tables, built from RunData.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "replanbench/common/enum_names.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"
#include "replanbench/report/calibration.h"
#include "replanbench/report/causes.h"
#include "replanbench/report/checks.h"
#include "replanbench/report/report.h"
#include "replanbench/report/sweep.h"

namespace replanbench::report {

namespace {

using store::CorrectionMode;
using store::Outcome;

constexpr CorrectionMode kTable3Rows[] = {CorrectionMode::kNone, CorrectionMode::kExternal,
                                          CorrectionMode::kInternal, CorrectionMode::kFull};

// The position of a correction configuration among Table 3's rows.
int Table3RowIndex(CorrectionMode mode) {
  for (int i = 0; i < 4; ++i) {
    if (kTable3Rows[i] == mode) return i;
  }
  return 4;
}

const char* kSyntheticNote =
    "[synthetic] marks results of synthetic model profiles (configs/synthetic_profiles.json): "
    "simulated model behaviour calibrated to the paper, not measurements of a real model.";
const char* kIntervalNote =
    "Intervals: Wilson 95 % at the effective sample size n / deff, deff = 1 + (m - 1) ICC with "
    "the intra-trial correlation of the steps of one trial (episode), over every trial of every "
    "seed of the cell; see docs/ARCHITECTURE.md.";
const char* kScoringNote =
    "Scoring: an episode ends at its first failed step (SelectionFailure, ExecutionFailure, "
    "Unexecutable; Algorithm 1 returns) and its unreached steps count as failed. The paper does "
    "not say; this is the paper layout's default, and table3_scoring sets it beside the other "
    "reading (the episode continues with the next instruction), with NotReached counts.";

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string Pct(double p) { return Fmt("%.0f%%", 100 * p); }

std::string CiText(const Interval& ci) {
  return "[" + Fmt("%.0f", 100 * ci.lo) + ", " + Fmt("%.0f", 100 * ci.hi) + "]";
}

std::string PropCell(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  return Pct(cp.p) + " " + CiText(cp.ci);
}

// A percentage with its interval and its counts: "88% [80, 93] (53/60)".
std::string PropCountCell(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  return PropCell(cp) + " (" + std::to_string(cp.successes) + "/" + std::to_string(cp.n) + ")";
}

std::string CountCell(const ClusteredProportion& cp) {
  if (cp.n == 0) return "n/a";
  return std::to_string(cp.successes) + "/" + std::to_string(cp.n) + " (" +
         Fmt("%.1f%%", 100 * cp.p) + ") " + CiText(cp.ci);
}

std::string VlmName(const std::string& vlm, bool synthetic) {
  const VlmSpecName spec = SplitVlmSpec(vlm);
  // the built-in perfect model: the ceiling
  if (spec.kind == VlmSpecKind::kOracle) return "oracle [oracle]";
  const std::string& name = spec.profile;
  return synthetic ? name + " [synthetic]" : name;
}

int PaperOrder(const std::string& vlm) {
  const std::string col = PaperColumn(vlm);
  if (col == "o4-mini") return 0;
  if (col == "5.4-mini (medium)") return 1;
  if (col == "5.4-mini (none)") return 2;
  return 3;
}

std::vector<std::string> OrderedVlms(std::set<std::string> vlms) {
  std::vector<std::string> out(vlms.begin(), vlms.end());
  std::stable_sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return PaperOrder(a) < PaperOrder(b);
  });
  return out;
}

Table EmptyTable(const std::string& id, const std::string& title, const std::string& why) {
  Table t;
  t.id = id;
  t.title = title;
  t.header = {{{"Note"}}};
  t.rows = {{{why}}};
  t.align = "l";
  return t;
}

// The variant the paper tables use: "paper" when present, else the first one.
std::string PaperVariant(const RunData& run, const std::string& set) {
  std::set<std::string> variants;
  for (const auto& [key, c] : run.configs) {
    if (c.scenario_set == set) variants.insert(c.variant);
  }
  if (variants.empty() || variants.count("paper")) return "paper";
  return *variants.begin();
}

bool AnySynthetic(const RunData& run) {
  for (const auto& [key, c] : run.configs) {
    if (c.synthetic) return true;
  }
  return false;
}

// Task success of the steps of one category, clustered by episode, for episodes matching.
template <class Pred>
ClusteredProportion CategoryProportion(const RunData& run, const std::string& category,
                                       Pred match) {
  std::vector<Cluster> clusters;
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
    if (cl.size) clusters.push_back(cl);
  }
  return ClusteredWilson(clusters);
}

struct Table1Row {
  const char* category;
  const char* task;
  const char* label;
};
constexpr Table1Row kTable1Rows[] = {
    {"position_adjustment", "Object Fixation", "Position adjustment (Left / Right)"},
    {"initial_selection", "Tool Preparation", "Initial selection"},
    {"corrective_selection", "Tool Preparation", "Corrective selection (Replanning)"},
};

const CellMetrics* FindCell(const std::vector<CellMetrics>& cells, const std::string& vlm,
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
const LatencyRow* SelectionLatency(const std::vector<LatencyRow>& rows, const std::string& vlm) {
  const LatencyRow* best = nullptr;
  for (const LatencyRow& r : rows) {
    if (r.vlm_config == vlm && r.role == "selection" && (!best || r.calls > best->calls)) {
      best = &r;
    }
  }
  return best;
}

std::string LatencyText(const LatencyRow* r) {
  if (!r) return "n/a";
  return Fmt("%.3g s", r->mean_s) + (r->modelled ? " (modelled)" : " (measured)");
}

// Which Table 1 cell the paper comparison uses: full correction, o4-mini when present.
std::optional<ConfigRow> Table1Reference(const RunData& run) {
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

Table BuildTable1(const RunData& run) {
  std::set<std::tuple<std::string, CorrectionMode, std::string>> cells;
  std::map<std::string, bool> synthetic;
  for (const auto& [key, c] : run.configs) {
    if (c.scenario_set != "table1") continue;
    cells.insert({c.vlm_config, c.corrections, c.variant});
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
  }
  const std::string title = "Success rates in simulation experiments (Table 1 layout).";
  if (cells.empty()) return EmptyTable("table1", title, "no table1 episodes in this run");
  Table t;
  t.id = "table1";
  t.title = title;
  std::vector<Cell> head = {{"Task"}, {"Instruction Category"}};
  for (const auto& [vlm, mode, variant] : cells) {
    std::string name =
        "Success Rate: " + VlmName(vlm, synthetic[vlm]) + ", " + store::CorrectionModeName(mode);
    if (variant != "paper") name += ", " + variant;
    head.push_back({name});
  }
  t.header = {head};
  t.align = "ll" + std::string(cells.size(), 'c');
  for (const Table1Row& row : kTable1Rows) {
    std::vector<Cell> r = {{row.task}, {row.label}};
    for (const auto& [vlm, mode, variant] : cells) {
      const std::string v = vlm, var = variant;
      const CorrectionMode m = mode;
      r.push_back({CountCell(CategoryProportion(run, row.category, [&](const ConfigRow& c) {
        return c.scenario_set == "table1" && c.vlm_config == v && c.corrections == m &&
               c.variant == var;
      }))});
    }
    t.rows.push_back(r);
  }
  t.notes.push_back("Cells: successful steps / steps of the category, 95 % interval in brackets.");
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildTable3(const RunData& run, const std::vector<CellMetrics>& cells) {
  const std::string variant = PaperVariant(run, "table3");
  std::set<std::string> vlm_set;
  std::map<std::string, bool> synthetic;
  for (const CellMetrics& m : cells) {
    if (m.key.scenario_set != "table3" || m.key.variant != variant) continue;
    vlm_set.insert(m.key.vlm_config);
    synthetic[m.key.vlm_config] = synthetic[m.key.vlm_config] || m.synthetic;
  }
  const std::string title =
      "Performance comparison across VLM configurations (Table 3 layout, variant " + variant + ").";
  if (vlm_set.empty()) return EmptyTable("table3", title, "no table3 episodes in this run");
  const auto vlms = OrderedVlms(vlm_set);
  Table t;
  t.id = "table3";
  t.title = title;
  std::vector<Cell> top = {{"Correction Modules"}}, sub = {{""}};
  for (const auto& vlm : vlms) {
    top.push_back({VlmName(vlm, synthetic[vlm]), 2});
    sub.push_back({"Task Succ."});
    sub.push_back({"Sel. Succ."});
  }
  t.header = {top, sub};
  t.align = "l" + std::string(2 * vlms.size(), 'c');
  int steps_min = -1, steps_max = -1;
  for (CorrectionMode mode : kTable3Rows) {
    std::vector<Cell> r = {{Table3RowLabel(mode)}};
    for (const auto& vlm : vlms) {
      const CellMetrics* m = FindCell(cells, vlm, "table3", variant, mode);
      if (!m) {
        r.push_back({"n/a"});
        r.push_back({"n/a"});
        continue;
      }
      steps_min = steps_min < 0 ? m->task.n : std::min(steps_min, m->task.n);
      steps_max = std::max(steps_max, m->task.n);
      r.push_back({PropCell(m->task)});
      // the paper prints "-" for Sel. Succ. without internal correction
      r.push_back({mode == CorrectionMode::kExternal ? "-" : PropCountCell(m->selection)});
    }
    t.rows.push_back(r);
  }
  const auto latency = ComputeLatency(run, "table3");
  std::vector<Cell> lat = {{"Avg. Inference Time (Selection)"}};
  for (const auto& vlm : vlms) lat.push_back({LatencyText(SelectionLatency(latency, vlm)), 2});
  t.rows.push_back(lat);
  t.rule_before = {4};
  const std::string steps = steps_min == steps_max
                                ? std::to_string(steps_max)
                                : std::to_string(steps_min) + "-" + std::to_string(steps_max);
  t.notes.push_back(
      "Task Succ.: percentage of the " + steps +
      " action steps per cell (infrastructure errors left out), 95 % interval in brackets. "
      "Sel. Succ.: percentage of the steps the episode reached, since an unreached step "
      "selected nothing; successes / reached steps in parentheses. Sel. Succ. is \"-\" where "
      "the paper prints \"-\" (w/o Internal); the metrics table has it.");
  t.notes.push_back(kScoringNote);
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

// Table 3's cells under both scoring conventions, side by side.
Table BuildTable3Scoring(const RunData& ends_run, const std::vector<CellMetrics>& ends,
                         const std::vector<CellMetrics>& continues) {
  const std::string variant = PaperVariant(ends_run, "table3");
  std::set<std::string> vlm_set;
  std::map<std::string, bool> synthetic;
  for (const CellMetrics& m : ends) {
    if (m.key.scenario_set != "table3" || m.key.variant != variant) continue;
    vlm_set.insert(m.key.vlm_config);
    synthetic[m.key.vlm_config] = synthetic[m.key.vlm_config] || m.synthetic;
  }
  const std::string title = "Table 3 under both scoring conventions (variant " + variant + ").";
  if (vlm_set.empty()) return EmptyTable("table3_scoring", title, "no table3 episodes in this run");
  Table t;
  t.id = "table3_scoring";
  t.title = title;
  t.header = {{{"VLM"}, {"Corrections"}, {"Episode ends (default)", 4}, {"Episode continues", 4}},
              {{""},
               {""},
               {"Steps"},
               {"Task Succ."},
               {"NotReached"},
               {"Sel. Succ."},
               {"Steps"},
               {"Task Succ."},
               {"NotReached"},
               {"Sel. Succ."}}};
  t.align = "ll" + std::string(8, 'c');
  bool missing = false;
  for (const std::string& vlm : OrderedVlms(vlm_set)) {
    for (CorrectionMode mode : kTable3Rows) {
      std::vector<Cell> r = {{VlmName(vlm, synthetic[vlm])}, {Table3RowLabel(mode)}};
      for (const auto* cells : {&ends, &continues}) {
        const CellMetrics* m = FindCell(*cells, vlm, "table3", variant, mode);
        if (!m) {
          missing = missing || cells == &continues;
          for (int k = 0; k < 4; ++k) r.push_back({"n/a"});
          continue;
        }
        auto it = m->outcomes.find(Outcome::kNotReached);
        r.push_back({std::to_string(m->task.n)});
        r.push_back({PropCountCell(m->task)});
        r.push_back({std::to_string(it == m->outcomes.end() ? 0 : it->second)});
        r.push_back({PropCountCell(m->selection)});
      }
      t.rows.push_back(r);
    }
  }
  t.notes.push_back(
      "Episode ends (the paper layout's default, Table 3): an episode ends at its first failed "
      "step and its unreached steps (NotReached) count as failed. Episode continues: the loop "
      "goes on with the next instruction after a failure, so every step is played and scored. "
      "A cell run with loop.after_failure = \"continue\" gives both readings (its episodes are "
      "cut at the first failed step for the first); a cell run with \"end_episode\" gives the "
      "first only.");
  if (missing) {
    t.notes.push_back(
        "n/a under Episode continues: the cell ran with loop.after_failure = \"end_episode\", "
        "so its steps after a failure were never played. Run the grid again with \"loop\": "
        "{\"after_failure\": \"continue\"} to fill them.");
  }
  t.notes.push_back(
      "Task Succ. over the counted steps, Sel. Succ. over the reached steps (successes / n in "
      "parentheses); infrastructure errors are left out of both.");
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(ends_run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildAdversarial(const RunData& run) {
  const auto rows = ComputeDetection(run);
  const std::string title = "Detection rates of the correction models on adversarial inputs.";
  if (rows.empty()) return EmptyTable("adversarial", title, "no adversarial episodes in this run");
  Table t;
  t.id = "adversarial";
  t.title = title;
  std::vector<Cell> head = {{"Correction Model"}};
  for (const auto& r : rows) head.push_back({"Detected: " + VlmName(r.vlm_config, r.synthetic)});
  t.header = {head};
  t.align = "l" + std::string(rows.size(), 'c');
  std::vector<Cell> internal = {{"Internal Correction Model"}},
                    external = {{"External Correction Model"}};
  for (const auto& r : rows) {
    internal.push_back({CountCell(r.internal)});
    external.push_back({CountCell(r.external)});
  }
  t.rows = {internal, external};
  t.notes.push_back(
      "A case is detected when the checker rejects (internal) or answers NO "
      "(external) on the first faulty attempt it judges.");
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

// The paper's qualitative findings (calibration.h, PaperFinding) on this run's Table 3 cells.
Table BuildFindings(const RunData& run, const std::vector<CellMetrics>& cells) {
  Table t;
  t.id = "paper_findings";
  t.title = "The paper's qualitative findings, as predictions of the synthetic profiles.";
  t.header = {{{"Finding"}, {"Cell"}, {"This run"}, {"Against"}, {"Holds"}, {"Basis"}}};
  t.align = "llccll";
  const std::string variant = PaperVariant(run, "table3");
  auto proportion = [&](const FindingCell& c) -> const ClusteredProportion* {
    const CellMetrics* m = FindCell(cells, std::string(kSyntheticPrefix) + c.profile, "table3",
                                    variant, c.corrections);
    if (m == nullptr) return nullptr;
    const ClusteredProportion* cp = c.metric == "task" ? &m->task : &m->selection;
    return cp->n > 0 ? cp : nullptr;
  };
  auto label = [](const FindingCell& c) {
    return c.profile + ", " + Table3RowLabel(c.corrections) + ", " +
           (c.metric == "task" ? "Task Succ." : "Sel. Succ.");
  };
  auto basis = [](const FindingCell& c) {
    return CellBasis(Calibration(), c.profile, c.corrections, c.metric);
  };
  int missed = 0, checked = 0;
  for (const PaperFinding& f : Findings()) {
    const ClusteredProportion* a = proportion(f.cell);
    const ClusteredProportion* b = f.other ? proportion(*f.other) : nullptr;
    std::string against, holds = "not in this run", basis_text = basis(f.cell);
    bool known = a != nullptr;
    bool ok = false;
    if (f.test == "at_least") {
      against = ">= " + Pct(f.value);
      ok = known && a->p >= f.value;
    } else {
      against = "below " + label(*f.other) + ": " + (b ? PropCountCell(*b) : "not in this run");
      known = known && b != nullptr;
      ok = known && a->p < b->p;
      basis_text += "; against: " + basis(*f.other);
    }
    if (known) {
      holds = ok ? "holds" : "MISSES" + (f.note.empty() ? std::string() : ": " + f.note);
      ++checked;
      missed += ok ? 0 : 1;
    }
    t.rows.push_back({{f.text},
                      {label(f.cell)},
                      {a ? PropCountCell(*a) : "not in this run"},
                      {against},
                      {holds},
                      {basis_text}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no findings declared in configs/calibration.json", 6}});
  t.notes.push_back(
      "The findings of the paper that the synthetic profiles should reproduce as predictions: "
      "no fit targets the relation, and at most one of its cells is a declared target "
      "(configs/calibration.json, \"findings\"; scripts/calibrate.py --predict checks the same "
      "list). Holds: on the point estimates, as the paper states them; the "
      "intervals are the report's. A finding that misses is reported here and never tuned: the "
      "Basis column says what was fitted or set by hand, docs/calibration.md why.");
  if (checked > 0) {
    t.notes.push_back(std::to_string(checked - missed) + " of " + std::to_string(checked) +
                      " findings hold in this run" +
                      (missed > 0 ? "; " + std::to_string(missed) + " MISS (above)." : "."));
  }
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildComparison(const RunData& run, const std::vector<CellMetrics>& cells) {
  Table t;
  t.id = "paper_comparison";
  t.title = "The paper's published values beside this run.";
  t.header = {{{"Table"},
               {"Quantity"},
               {"Paper"},
               {"This run"},
               {"95% CI"},
               {"Difference"},
               {"Difference 95% CI"},
               {"Consistent"},
               {"Data"},
               {"Basis"}}};
  t.align = "llccccccll";
  const std::string variant = PaperVariant(run, "table3");
  const auto latency = ComputeLatency(run, "table3");
  const auto detection = ComputeDetection(run);
  const auto t1ref = Table1Reference(run);
  // the run's VLM configuration for a paper column (first in name order)
  auto vlm_for = [&](const std::string& column) -> std::optional<std::pair<std::string, bool>> {
    for (const auto& [key, c] : run.configs) {
      if (PaperColumn(c.vlm_config) == column) return std::make_pair(c.vlm_config, c.synthetic);
    }
    return std::nullopt;
  };
  auto data_label = [](bool synthetic) { return synthetic ? "synthetic" : "measured"; };
  // fitted / set by hand / predicted, from the calibration declarations (synthetic data only)
  const auto& declarations = Calibration();
  auto basis_of = [&](const std::string& vlm, bool synthetic, CorrectionMode mode,
                      const std::string& metric) -> std::string {
    if (!synthetic) return "measured (no calibration)";
    const VlmSpecName spec = SplitVlmSpec(vlm);
    if (spec.kind != VlmSpecKind::kSynthetic) return "predicted";
    return CellBasis(declarations, spec.profile, mode, metric);
  };
  for (const PaperValue& pv : PaperValues()) {
    std::vector<Cell> row;
    std::string quantity, paper_text, ours = "n/a", ci = "", diff = "", diff_ci = "",
                                      consistent = "", data = "", basis = "";
    const bool is_latency = pv.metric == "latency";
    paper_text = is_latency ? Fmt("%.3g s", pv.value)
                 : pv.n > 0 ? std::to_string(pv.successes) + "/" + std::to_string(pv.n) + " (" +
                                  Pct(pv.value) + ")"
                 : pv.sample_n > 0 ? Pct(pv.value) + " of " + std::to_string(pv.sample_n)
                                   : Pct(pv.value);
    std::optional<ClusteredProportion> cp;
    if (pv.table == "Table 3") {
      quantity = pv.vlm_column + ", " + Table3RowLabel(pv.corrections) + ", " +
                 (pv.metric == "task"        ? "Task Succ."
                  : pv.metric == "selection" ? "Sel. Succ."
                                             : "selection time");
      if (auto vlm = vlm_for(pv.vlm_column)) {
        data = data_label(vlm->second);
        basis = basis_of(vlm->first, vlm->second, pv.corrections, pv.metric);
        if (is_latency) {
          if (const LatencyRow* r = SelectionLatency(latency, vlm->first)) {
            ours = Fmt("%.3g s", r->mean_s) + (r->modelled ? " (modelled)" : " (measured)");
            const double half = r->calls > 1 ? kZ95 * r->sd_s / std::sqrt(double(r->calls)) : 0;
            ci = "[" + Fmt("%.3g", r->mean_s - half) + ", " + Fmt("%.3g", r->mean_s + half) + "]";
            diff = Fmt("%+.3g s", r->mean_s - pv.value);
            // the paper gives no spread for its latency: its value is taken as exact
            const double lo = r->mean_s - half - pv.value, hi = r->mean_s + half - pv.value;
            diff_ci = "[" + Fmt("%+.3g", lo) + ", " + Fmt("%+.3g", hi) + "] s";
            consistent = lo <= 0 && hi >= 0 ? "yes" : "no";
          }
        } else if (const CellMetrics* m =
                       FindCell(cells, vlm->first, "table3", variant, pv.corrections)) {
          cp = pv.metric == "task" ? m->task : m->selection;
        }
      }
    } else if (pv.table == "Table 1") {
      quantity = pv.metric;
      for (const Table1Row& r : kTable1Rows) {
        if (pv.metric == r.category) quantity = std::string(r.task) + ", " + r.label;
      }
      if (t1ref) {
        data = data_label(t1ref->synthetic);
        basis = t1ref->synthetic ? "predicted" : "measured (no calibration)";
        quantity += " (" + VlmName(t1ref->vlm_config, false) + ", " +
                    store::CorrectionModeName(t1ref->corrections) + ")";
        const ConfigRow ref = *t1ref;
        cp = CategoryProportion(run, pv.metric, [&](const ConfigRow& c) {
          return c.scenario_set == "table1" && c.vlm_config == ref.vlm_config &&
                 c.corrections == ref.corrections && c.variant == ref.variant;
        });
      }
    } else {
      quantity = pv.metric == "internal" ? "Internal Correction Model detection"
                                         : "External Correction Model detection";
      const DetectionRow* row = nullptr;
      for (const auto& r : detection) {
        if (!row || PaperColumn(r.vlm_config) == "o4-mini") row = &r;
      }
      if (row) {
        data = data_label(row->synthetic);
        basis = row->synthetic ? "predicted" : "measured (no calibration)";
        quantity += " (" + VlmName(row->vlm_config, false) + ")";
        cp = pv.metric == "internal" ? row->internal : row->external;
      }
    }
    if (cp && cp->n > 0) {
      ours = std::to_string(cp->successes) + "/" + std::to_string(cp->n) + " (" + Pct(cp->p) + ")";
      ci = CiText(cp->ci);
      diff = Fmt("%+.0f pp", 100 * (cp->p - pv.value));
      // the paper's own sampling error: Wilson at its n over our design effect
      const int paper_n = pv.n > 0 ? pv.n : pv.sample_n;
      if (paper_n > 0) {
        const double n_eff = paper_n / cp->design_effect;
        const Interval paper_ci = Wilson(pv.value * n_eff, n_eff);
        const Interval d = NewcombeDifference(cp->p, cp->ci, pv.value, paper_ci);
        diff_ci = "[" + Fmt("%+.0f", 100 * d.lo) + ", " + Fmt("%+.0f", 100 * d.hi) + "] pp";
        consistent = d.lo <= 1e-12 && d.hi >= -1e-12 ? "yes" : "no";
      }
    }
    t.rows.push_back({{pv.table},
                      {quantity},
                      {paper_text},
                      {ours},
                      {ci},
                      {diff},
                      {diff_ci},
                      {consistent},
                      {data},
                      {basis}});
  }
  t.notes.push_back(
      "Difference = this run minus the paper (percentage points, or seconds). Difference 95% "
      "CI: Newcombe's hybrid score interval (method 10) for the difference of two independent "
      "proportions, from this run's clustered Wilson interval and the paper's Wilson interval "
      "at the paper's n divided by this run's design effect, so that the paper's own sampling "
      "error counts. Consistent: that interval contains 0.");
  t.notes.push_back(
      "The paper's n: Table 3, the 100 action steps of a cell (20 trials x 5 steps); its Sel. "
      "Succ. denominator (the reached steps) is not printed, so 100 is used, which understates "
      "the paper's error where fewer steps were reached. Table 1 and the adversarial checks: "
      "the printed k/n. Latency: the paper gives no spread, so its value is taken as exact and "
      "the interval is this run's normal interval of the mean over calls minus it.");
  t.notes.push_back(
      "Basis (synthetic profiles), from configs/calibration.json: fitted = scripts/calibrate.py "
      "fitted the named profile parameter to this cell (docs/calibration.md gives the fit and its "
      "residuals); set by hand = the cell was read when a parameter was chosen by hand (the "
      "reason follows); predicted = nothing was tuned to this cell.");
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildMetrics(const std::vector<CellMetrics>& cells, bool any_synthetic) {
  Table t;
  t.id = "metrics";
  t.title = "Every cell: success, outcome kinds and attempts per step.";
  t.header = {{{"VLM"},
               {"Set"},
               {"Variant"},
               {"Corrections"},
               {"Episodes"},
               {"Steps"},
               {"Task Succ. [95% CI]"},
               {"deff"},
               {"Sel. Succ. [95% CI]"},
               {"Success"},
               {"SelectionFailure"},
               {"ExecutionFailure"},
               {"Unexecutable"},
               {"NotReached"},
               {"InfraError (excluded)"},
               {"Attempts/step"}}};
  t.align = "llll" + std::string(12, 'c');
  for (const CellMetrics& m : cells) {
    auto count = [&](Outcome o) {
      auto it = m.outcomes.find(o);
      return std::to_string(it == m.outcomes.end() ? 0 : it->second);
    };
    t.rows.push_back({{VlmName(m.key.vlm_config, m.synthetic)},
                      {m.key.scenario_set},
                      {m.key.variant},
                      {store::CorrectionModeName(m.key.corrections)},
                      {std::to_string(m.episodes)},
                      {std::to_string(m.task.n)},
                      {PropCell(m.task)},
                      {Fmt("%.2f", m.task.design_effect)},
                      {PropCell(m.selection)},
                      {count(Outcome::kSuccess)},
                      {count(Outcome::kSelectionFailure)},
                      {count(Outcome::kExecutionFailure)},
                      {count(Outcome::kUnexecutable)},
                      {count(Outcome::kNotReached)},
                      {std::to_string(m.infra_steps)},
                      {Fmt("%.2f", m.attempts_per_step)}});
  }
  t.notes.push_back(
      "Task Succ.: the step ended in Success and the judge agrees; unreached "
      "steps count as failures. Sel. Succ.: every candidate of the final executed "
      "selection is valid, over reached steps. Infrastructure errors are left out "
      "of both denominators.");
  t.notes.push_back(kIntervalNote);
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  if (cells.empty()) t.rows.push_back({{"no complete episodes", 16}});
  return t;
}

std::string Rate(int num, int den) { return den ? Fmt("%.1f%%", 100.0 * num / den) : "n/a"; }

Table BuildConfusion(const std::vector<CellMetrics>& cells, bool any_synthetic) {
  Table t;
  t.id = "confusion";
  t.title = "Checkers against ground truth (positive = the action really is fine).";
  t.header = {{{"VLM"},
               {"Set"},
               {"Corrections"},
               {"Checker"},
               {"TP"},
               {"FN (correct rejected)"},
               {"FP (fault accepted)"},
               {"TN (fault detected)"},
               {"FN rate"},
               {"FP rate"}}};
  t.align = "llll" + std::string(6, 'c');
  for (const CellMetrics& m : cells) {
    for (int k = 0; k < 2; ++k) {
      const Confusion& c = k == 0 ? m.internal : m.external;
      if (c.Total() == 0) continue;
      t.rows.push_back({{VlmName(m.key.vlm_config, m.synthetic)},
                        {m.key.scenario_set},
                        {store::CorrectionModeName(m.key.corrections)},
                        {k == 0 ? "internal" : "external"},
                        {std::to_string(c.tp)},
                        {std::to_string(c.fn)},
                        {std::to_string(c.fp)},
                        {std::to_string(c.tn)},
                        {Rate(c.fn, c.tp + c.fn)},
                        {Rate(c.fp, c.fp + c.tn)}});
    }
  }
  if (t.rows.empty()) t.rows.push_back({{"no checker verdicts with ground truth", 10}});
  t.notes.push_back("Counted over attempts where the checker ran and the ground truth is known.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildConfusionTurns(const std::vector<CellMetrics>& cells, bool any_synthetic) {
  int turns = 5;
  for (const CellMetrics& m : cells) {
    for (const auto& [turn, c] : m.internal_by_turn) turns = std::max(turns, turn);
    for (const auto& [turn, c] : m.external_by_turn) turns = std::max(turns, turn);
  }
  Table t;
  t.id = "confusion_by_turn";
  t.title = "Checker false negatives / false positives per turn.";
  std::vector<Cell> head = {{"VLM"}, {"Set"}, {"Corrections"}, {"Checker"}};
  for (int k = 1; k <= turns; ++k) head.push_back({"Turn " + std::to_string(k)});
  t.header = {head};
  t.align = "llll" + std::string(turns, 'c');
  for (const CellMetrics& m : cells) {
    for (int k = 0; k < 2; ++k) {
      const auto& by_turn = k == 0 ? m.internal_by_turn : m.external_by_turn;
      if (by_turn.empty()) continue;
      std::vector<Cell> row = {{VlmName(m.key.vlm_config, m.synthetic)},
                               {m.key.scenario_set},
                               {store::CorrectionModeName(m.key.corrections)},
                               {k == 0 ? "internal" : "external"}};
      for (int turn = 1; turn <= turns; ++turn) {
        auto it = by_turn.find(turn);
        if (it == by_turn.end()) {
          row.push_back({"-"});
          continue;
        }
        row.push_back({"FN " + std::to_string(it->second.fn) + " / FP " +
                       std::to_string(it->second.fp) + " (n=" + std::to_string(it->second.Total()) +
                       ")"});
      }
      t.rows.push_back(row);
    }
  }
  if (t.rows.empty()) t.rows.push_back({{"no checker verdicts with ground truth", 4 + turns}});
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildLatency(const RunData& run, bool any_synthetic) {
  Table t;
  t.id = "latency";
  t.title = "Model latency per role (successful calls).";
  t.header = {{{"VLM"}, {"Role"}, {"Kind"}, {"Calls"}, {"Mean (s)"}, {"Median (s)"}, {"P90 (s)"}}};
  t.align = "lllcccc";
  for (const LatencyRow& r : ComputeLatency(run)) {
    t.rows.push_back({{VlmName(r.vlm_config, r.synthetic)},
                      {r.role},
                      {r.modelled ? "modelled (synthetic)" : "measured"},
                      {std::to_string(r.calls)},
                      {Fmt("%.3g", r.mean_s)},
                      {Fmt("%.3g", r.median_s)},
                      {Fmt("%.3g", r.p90_s)}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no model calls", 7}});
  t.notes.push_back(
      "Measured: wall time of the call. Modelled: the latency a synthetic model "
      "draws from its profile; nothing waited.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildTokens(const RunData& run, bool any_synthetic) {
  Table t;
  t.id = "tokens";
  t.title = "Tokens and cost per role.";
  const auto rows = ComputeTokens(run);
  bool any_cost = false;
  for (const auto& r : rows) any_cost = any_cost || r.cost_usd.has_value();
  t.header = {{{"VLM"},
               {"Role"},
               {"Model"},
               {"Calls"},
               {"Prompt tokens"},
               {"Completion tokens"},
               {"Reasoning tokens"}}};
  if (any_cost) t.header[0].push_back({"Cost (USD)"});
  t.align = "lll" + std::string(any_cost ? 5 : 4, 'c');
  for (const TokenRow& r : rows) {
    std::vector<Cell> row = {{VlmName(r.vlm_config, r.synthetic)},
                             {r.role},
                             {r.model_id},
                             {std::to_string(r.calls)},
                             {std::to_string(r.prompt)},
                             {std::to_string(r.completion)},
                             {std::to_string(r.reasoning)}};
    if (any_cost) row.push_back({r.cost_usd ? Fmt("%.4f", *r.cost_usd) : "-"});
    t.rows.push_back(row);
  }
  if (t.rows.empty()) t.rows.push_back({{"no model calls", any_cost ? 8 : 7}});
  t.notes.push_back(any_cost ? "Cost = prompt x input price + completion x output price per 1M "
                               "tokens, from the run's configuration echo (pricing)."
                             : "Cost omitted: the run's configuration echo has no pricing.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildPaired(const RunData& run, bool any_synthetic) {
  Table t;
  t.id = "paired_tests";
  t.title =
      "Paired tests of Task Success between correction configurations: trial-level sign-flip "
      "permutation test, Holm-adjusted.";
  t.header = {{{"VLM"},
               {"Set"},
               {"Variant"},
               {"A"},
               {"B"},
               {"Trials"},
               {"Steps"},
               {"A only"},
               {"B only"},
               {"Both"},
               {"Neither"},
               {"A - B (pp)"},
               {"Sign-flip p"},
               {"Holm p"},
               {"Test"}}};
  t.align = "lllll" + std::string(9, 'c') + "l";
  const std::vector<PairedTest> tests = ComputePairedTests(run);
  for (const PairedTest& p : tests) {
    t.rows.push_back(
        {{VlmName(p.vlm_config, p.synthetic)},
         {p.scenario_set},
         {p.variant},
         {store::CorrectionModeName(p.a)},
         {store::CorrectionModeName(p.b)},
         {std::to_string(p.trials)},
         {std::to_string(p.pairs)},
         {std::to_string(p.a_only)},
         {std::to_string(p.b_only)},
         {std::to_string(p.both)},
         {std::to_string(p.neither)},
         {Fmt("%+.1f", 100 * p.difference)},
         {Fmt("%.4g", p.test.p)},
         {Fmt("%.4g", p.p_holm)},
         {p.test.exact ? "exact" : "Monte Carlo, " + std::to_string(p.test.draws) + " draws"}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no paired correction configurations", 15}});
  t.notes.push_back(
      "Trials: the same scenario, trial and seed played under A and B; Steps: the steps counted "
      "under "
      "both (infrastructure errors left out). The test keeps the steps of a trial together: "
      "its statistic is the sum over trials of A's task successes minus B's, and under H0 each "
      "trial's difference is as likely negated (a clustered sign-flip permutation test, "
      "two-sided). Exact over all 2^m sign patterns of the m trials with a nonzero difference "
      "when m <= 20; else 100000 seeded draws, p = (1 + hits) / (1 + draws).");
  t.notes.push_back("Holm p: Holm's step-down adjustment over the " + std::to_string(tests.size()) +
                    " tests of this table (the family).");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildFailureCauses(const RunData& run, bool any_synthetic) {
  // per cell of the paper variant (every set but the adversarial checks), cause -> steps
  std::map<std::string, std::map<std::tuple<int, std::string, int>, std::map<StepCause, int>>>
      by_set;
  std::map<std::string, bool> synthetic;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (c.scenario_set == "adversarial" || c.variant != PaperVariant(run, c.scenario_set)) continue;
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
    auto& counts = by_set[c.scenario_set]
                         [{PaperOrder(c.vlm_config), c.vlm_config, Table3RowIndex(c.corrections)}];
    for (const StepRow& s : e.steps) {
      if (const auto cause = RootCause(e, s)) ++counts[*cause];
    }
  }
  Table t;
  t.id = "failure_causes";
  t.title = "The root cause of every failed step, per Table 3 / Table 1 cell.";
  t.header = {{{"vlm"}, {"corrections"}, {"scenario_set"}, {"cause"}, {"steps"}}};
  t.align = "llllc";
  for (const auto& [set, cells] : by_set) {
    for (const auto& [cell, counts] : cells) {
      const auto& [order, vlm, row] = cell;
      for (const auto& [cause, steps] : counts) {
        t.rows.push_back({{VlmName(vlm, synthetic[vlm])},
                          {store::CorrectionModeName(kTable3Rows[row])},
                          {set},
                          {StepCauseName(cause)},
                          {std::to_string(steps)}});
      }
    }
  }
  if (t.rows.empty()) t.rows.push_back({{"no failed steps", 5}});
  t.notes.push_back(
      "A failed step is one that is not a Task Success; each gets exactly one cause, by the "
      "first rule that applies (docs/ARCHITECTURE.md, report): infrastructure (left out of "
      "the denominators), not_reached (after an earlier failure ended the episode), "
      "infeasible_step (fewer than three candidates satisfying the instruction, or the "
      "asked-for tool missing or held: the harness_checks table counts them), "
      "unexecutable_selection, "
      "selection_failure_valid_rejected / _invalid_rejected (SelectionFailure after rejections "
      "of which at least one / none was of a valid selection), external_false_negative (a "
      "successful execution rejected until ExecutionFailure), external_false_positive (a "
      "failed execution accepted), wrong_selection_executed, execution_failed:<fault> (a valid "
      "selection whose execution failed: no_hold, drop, collision, ik, no_plan, "
      "wrong_candidate, off_target, other).");
  t.notes.push_back(
      "Per cell, the counts without infrastructure sum to the cell's failed steps (Steps minus "
      "Task successes in the metrics table); cells without failed steps have no rows.");
  if (any_synthetic) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace

const char* Table3RowLabel(CorrectionMode mode) {
  static constexpr auto kLabels = std::to_array<EnumName<CorrectionMode>>({
      {CorrectionMode::kNone, "w/o Both (Baseline)"},
      {CorrectionMode::kInternal, "w/o External"},
      {CorrectionMode::kExternal, "w/o Internal"},
      {CorrectionMode::kFull, "Full (Internal + External)"},
  });
  static_assert(CoversEnum(kLabels));
  return NameOf(kLabels, mode);
}

std::vector<PaperValue> LoadPaperValues(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  JsonReader r(j, file.string());
  r.String("description", "");
  std::vector<PaperValue> out;
  for (JsonReader& v : r.Objects("values")) {
    PaperValue p;
    p.table = v.Enum("table", {"Table 1", "Table 3", "adversarial"});
    if (p.table == "Table 3") {
      p.vlm_column = v.Enum("vlm_column", {"o4-mini", "5.4-mini (medium)", "5.4-mini (none)"});
      p.metric = v.Enum("metric", {"task", "selection", "latency"});
    } else if (p.table == "Table 1") {
      std::vector<std::string> categories;
      for (const Table1Row& row : kTable1Rows) categories.push_back(row.category);
      p.metric = v.Enum("metric", categories);
    } else {
      p.metric = v.Enum("metric", {"internal", "external"});
    }
    p.corrections = store::ParseCorrectionModeOrThrow(v.String("corrections"),
                                                      v.file() + ": at " + v.PathOf("corrections"));
    if (v.Has("n")) {
      if (v.Has("value")) v.Fail("value", "either value or successes and n", "both");
      p.n = static_cast<int>(v.Int("n"));
      p.successes = static_cast<int>(v.Int("successes"));
      if (p.n < 1 || p.successes < 0 || p.successes > p.n) {
        v.Fail("successes", "counts with 0 <= successes <= n and n >= 1",
               std::to_string(p.successes) + "/" + std::to_string(p.n));
      }
      p.value = double(p.successes) / p.n;
    } else {
      p.value = v.Number("value");
      if (p.metric != "latency" && (p.value < 0 || p.value > 1)) {
        v.Fail("value", "a fraction in [0, 1]", std::to_string(p.value));
      }
      p.sample_n = static_cast<int>(v.Int("steps", -1));
      if (v.Has("steps") && p.sample_n < 1) {
        v.Fail("steps", "a positive number of steps", std::to_string(p.sample_n));
      }
    }
    v.Finish();
    out.push_back(p);
  }
  r.Finish();
  return out;
}

const std::vector<PaperValue>& PaperValues() {
  static const std::vector<PaperValue> values = LoadPaperValues(DataPath(kPaperValuesFile));
  return values;
}

std::vector<const Table*> ReportTables::All() const {
  return {&table3,   &table3_scoring, &table1,         &adversarial,    &comparison,
          &findings, &metrics,        &failure_causes, &confusion,      &confusion_turns,
          &latency,  &tokens,         &paired,         &harness_checks, &sweep};
}

ReportTables BuildTables(const RunData& recorded) {
  // every table scores the episodes as ending at a failure, except table3_scoring's second half
  const RunData run = Rescore(recorded, Scoring::kEpisodeEnds);
  const RunData continued = Rescore(recorded, Scoring::kEpisodeContinues);
  const auto cells = ComputeCellMetrics(run);
  const bool synthetic = AnySynthetic(run);
  ReportTables t;
  t.table1 = BuildTable1(run);
  t.table3 = BuildTable3(run, cells);
  t.table3_scoring = BuildTable3Scoring(run, cells, ComputeCellMetrics(continued));
  t.adversarial = BuildAdversarial(run);
  t.comparison = BuildComparison(run, cells);
  t.findings = BuildFindings(run, cells);
  t.metrics = BuildMetrics(cells, synthetic);
  t.failure_causes = BuildFailureCauses(run, synthetic);
  t.confusion = BuildConfusion(cells, synthetic);
  t.confusion_turns = BuildConfusionTurns(cells, synthetic);
  t.latency = BuildLatency(run, synthetic);
  t.tokens = BuildTokens(run, synthetic);
  t.paired = BuildPaired(run, synthetic);
  // the harness's own checks over every attempt played, under the paper tables too
  t.harness_checks = BuildHarnessChecks(recorded);
  t.sweep = BuildSweepTable(recorded);
  auto has_set = [&](const std::string& set) {
    return std::any_of(run.configs.begin(), run.configs.end(),
                       [&](const auto& c) { return c.second.scenario_set == set; });
  };
  if (has_set("table1")) t.table1.notes.push_back(HarnessChecksNote(recorded, "table1", ""));
  if (has_set("table3")) {
    t.table3.notes.push_back(HarnessChecksNote(recorded, "table3", PaperVariant(run, "table3")));
  }
  return t;
}

}  // namespace replanbench::report
