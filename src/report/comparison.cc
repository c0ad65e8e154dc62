// The paper's published values beside this run, and the paper's findings on its Table 3 cells.
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"
#include "replanbench/report/calibration.h"
#include "table_parts.h"

namespace replanbench::report {

using namespace internal;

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

namespace internal {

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

namespace {

// The columns of a comparison row that this run fills.
struct Compared {
  std::string ours = "n/a", ci, diff, diff_ci, consistent;
};

// this run's mean latency beside the paper's; the paper gives no spread, so its value is exact
void CompareLatency(const LatencyRow& r, const PaperValue& pv, Compared* c) {
  c->ours = Fmt("%.3g s", r.mean_s) + (r.modelled ? " (modelled)" : " (measured)");
  const double half = r.calls > 1 ? kZ95 * r.sd_s / std::sqrt(double(r.calls)) : 0;
  c->ci = "[" + Fmt("%.3g", r.mean_s - half) + ", " + Fmt("%.3g", r.mean_s + half) + "]";
  c->diff = Fmt("%+.3g s", r.mean_s - pv.value);
  const double lo = r.mean_s - half - pv.value, hi = r.mean_s + half - pv.value;
  c->diff_ci = "[" + Fmt("%+.3g", lo) + ", " + Fmt("%+.3g", hi) + "] s";
  c->consistent = lo <= 0 && hi >= 0 ? "yes" : "no";
}

// a proportion of this run beside the paper's, with Newcombe's interval of the difference
void CompareProportion(const ClusteredProportion& cp, const PaperValue& pv, Compared* c) {
  c->ours = std::to_string(cp.successes) + "/" + std::to_string(cp.n) + " (" + Pct(cp.p) + ")";
  c->ci = CiText(cp.ci);
  c->diff = Fmt("%+.0f pp", 100 * (cp.p - pv.value));
  // the paper's own sampling error: Wilson at its n over our design effect
  const int paper_n = pv.n > 0 ? pv.n : pv.sample_n;
  if (paper_n <= 0) return;
  const double n_eff = paper_n / cp.design_effect;
  const Interval paper_ci = Wilson(pv.value * n_eff, n_eff);
  const Interval d = NewcombeDifference(cp.p, cp.ci, pv.value, paper_ci);
  c->diff_ci = "[" + Fmt("%+.0f", 100 * d.lo) + ", " + Fmt("%+.0f", 100 * d.hi) + "] pp";
  c->consistent = d.lo <= 1e-12 && d.hi >= -1e-12 ? "yes" : "no";
}

// the paper's value as it prints it
std::string PaperText(const PaperValue& pv) {
  if (pv.metric == "latency") return Fmt("%.3g s", pv.value);
  if (pv.n > 0) {
    return std::to_string(pv.successes) + "/" + std::to_string(pv.n) + " (" + Pct(pv.value) + ")";
  }
  if (pv.sample_n > 0) return Pct(pv.value) + " of " + std::to_string(pv.sample_n);
  return Pct(pv.value);
}

}  // namespace

// What the Basis column says of a synthetic cell.
constexpr const char* kBasisNote =
    "Basis (synthetic profiles), from configs/calibration.json: fitted = scripts/calibrate.py "
    "fitted the named profile parameter to this cell (docs/calibration.md gives the fit and its "
    "residuals); set by hand = the cell was read when a parameter was chosen by hand (the "
    "reason follows); predicted = nothing was tuned to this cell.";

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
    std::string quantity, data, basis;
    const std::string paper_text = PaperText(pv);
    const bool is_latency = pv.metric == "latency";
    Compared c;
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
            CompareLatency(*r, pv, &c);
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
    if (cp && cp->n > 0) CompareProportion(*cp, pv, &c);
    t.rows.push_back({{pv.table},
                      {quantity},
                      {paper_text},
                      {c.ours},
                      {c.ci},
                      {c.diff},
                      {c.diff_ci},
                      {c.consistent},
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
  t.notes.push_back(kBasisNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace internal
}  // namespace replanbench::report
