// The paper's published values beside this run: the difference, its interval, and whether
// the two are consistent (the interval covers 0) and equivalent (TOST at +-10 pp).
#include <sstream>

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
  if (r.Has("funnel")) (void)r.Raw("funnel");  // LoadPaperFunnel reads it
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

PaperFunnel LoadPaperFunnel(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  JsonReader r(j, file.string());
  JsonReader f = r.Object("funnel");
  PaperFunnel p;
  p.samples = static_cast<int>(f.Int("samples"));
  p.mean = f.Number("mean");
  p.sd = f.Number("sd");
  p.min = static_cast<int>(f.Int("min"));
  p.max = static_cast<int>(f.Int("max"));
  if (p.samples < 1) f.Fail("samples", "a positive count", std::to_string(p.samples));
  if (p.min < 0 || p.min > p.max || p.max > p.samples) {
    f.Fail("min", "0 <= min <= max <= samples",
           std::to_string(p.min) + ", " + std::to_string(p.max));
  }
  if (!(p.sd >= 0) || !(p.mean >= p.min && p.mean <= p.max)) {
    f.Fail("mean", "a mean within [min, max] and sd >= 0",
           std::to_string(p.mean) + " +- " + std::to_string(p.sd));
  }
  f.Finish();
  return p;
}

const PaperFunnel& PaperFunnelValue() {
  static const PaperFunnel funnel = LoadPaperFunnel(DataPath(kPaperValuesFile));
  return funnel;
}

namespace internal {

namespace {

// The columns of a comparison row that this run fills.
struct Compared {
  std::string ours = "n/a", ci, diff, diff_ci, consistent, equivalent;
};

// this run's mean selection latency beside the paper's. A modelled latency is an input (the
// profile's mean is the paper's value): no interval, no verdict. A measured one: the mean over
// distinct draws (a draw shared by several cells counts once), a normal interval; the paper
// gives no spread, so its value is exact; no equivalence margin is declared for seconds.
void CompareLatency(const SelectionDraws& r, const PaperValue& pv, Compared* c) {
  c->ours = Fmt("%.3g s", r.mean_s) + (r.modelled ? " (modelled)" : " (measured)");
  c->diff = Fmt("%+.3g s", r.mean_s - pv.value);
  if (r.modelled) {
    c->ci = c->diff_ci = c->consistent = c->equivalent = "input";
    return;
  }
  const double half = r.draws > 1 ? kZ95 * r.sd_s / std::sqrt(double(r.draws)) : 0;
  // streams: GCC 12's -Wrestrict misfires on "[" + std::string once this is inlined
  std::ostringstream ci, diff_ci;
  ci << "[" << Fmt("%.3g", r.mean_s - half) << ", " << Fmt("%.3g", r.mean_s + half) << "] ("
     << r.draws << " draws of " << r.calls << " calls)";
  c->ci = ci.str();
  const double lo = r.mean_s - half - pv.value, hi = r.mean_s + half - pv.value;
  diff_ci << "[" << Fmt("%+.3g", lo) << ", " << Fmt("%+.3g", hi) << "] s";
  c->diff_ci = diff_ci.str();
  c->consistent = lo <= 0 && hi >= 0 ? "yes" : "no";
  c->equivalent = "n/a (no margin)";
}

// a proportion of this run beside the paper's: Newcombe's interval of the difference, with the
// paper's side at its own n (no design effect borrowed), and TOST at +-10 pp
void CompareProportion(const ClusteredProportion& cp, const PaperValue& pv, Compared* c) {
  c->ours = std::to_string(cp.successes) + "/" + std::to_string(cp.n) + " (" + Pct(cp.p) + ")";
  c->ci = CiText(cp.ci);
  c->diff = Fmt("%+.0f pp", 100 * (cp.p - pv.value));
  const int paper_n = pv.n > 0 ? pv.n : pv.sample_n;
  if (paper_n <= 0) return;
  const ProportionComparison d = CompareWithPublished(cp, pv.value, paper_n);
  c->diff_ci = "[" + Fmt("%+.0f", 100 * d.ci95.lo) + ", " + Fmt("%+.0f", 100 * d.ci95.hi) + "] pp";
  c->consistent = d.consistent ? "yes" : "no";
  c->equivalent = std::string(d.equivalent ? "yes" : "no") + " (90%: [" +
                  Fmt("%+.0f", 100 * d.ci90.lo) + ", " + Fmt("%+.0f", 100 * d.ci90.hi) + "])";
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

// How the difference, its interval and the two verdicts are computed.
constexpr const char* kDifferenceNote =
    "Difference = this run minus the paper (percentage points, or seconds). Difference 95% "
    "CI: Newcombe's hybrid score interval (method 10) for the difference of two independent "
    "proportions, from this run's Wilson interval at its effective size (clustered by "
    "scenario: a scenario's steps under every seed are one cluster, 20 per Table 3 cell) and "
    "the paper's Wilson interval at the paper's own n (no design effect borrowed). "
    "Consistent: that interval contains 0, which says only that the data cannot tell the two "
    "apart. Equivalent: the two one-sided tests (TOST) at a margin of +-10 pp, alpha 0.05 "
    "each, reject a difference of 10 pp or more, i.e. the 90% Newcombe interval (in "
    "brackets) lies inside (-10, +10) pp.";

// The paper's side of each comparison.
constexpr const char* kPaperSideNote =
    "The paper's n: Table 3, the 100 action steps of a cell (20 trials x 5 steps); its Sel. "
    "Succ. denominator (the reached steps) is not printed, so 100 is used, which understates "
    "the paper's error where fewer steps were reached. Table 1 and the adversarial checks: "
    "the printed k/n. Latency: a modelled latency (a synthetic profile's) is an input set to "
    "the paper's value, shown as \"input\" with no interval and no verdict; a measured one "
    "is the mean over distinct draws (calls with the same model and request hash are one "
    "draw: a step's first selection call is the same draw in every correction cell), with a "
    "normal interval; the paper gives no spread, so its value is taken as exact, and no "
    "equivalence margin is declared for seconds.";

// What the Basis column says of a synthetic cell.
constexpr const char* kBasisNote =
    "Basis (synthetic profiles), from configs/calibration.json by the rule paper_findings "
    "uses (calibration.h, ClassifyCell): fitted = scripts/calibrate.py fitted the named "
    "profile parameter to this cell on its own seeds (docs/calibration.md gives the fit and its "
    "residuals in-sample and on the reported seeds); at bound = the fit targeted this cell but "
    "its parameter ended at a bound, so it is not fitted; set from the paper = the cell was "
    "read when a parameter was chosen by hand (the reason follows); predicted = nothing was "
    "tuned to this cell.";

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
               {"Equivalent (TOST +-10 pp)"},
               {"Data"},
               {"Basis"}}};
  t.align = "llcccccccll";
  const std::string variant = PaperVariant(run, "table3");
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
          const SelectionDraws draws = ComputeSelectionDraws(run, vlm->first, "table3");
          if (draws.calls > 0) CompareLatency(draws, pv, &c);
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
                      {c.equivalent},
                      {data},
                      {basis}});
  }
  t.notes.push_back(kDifferenceNote);
  t.notes.push_back(kPaperSideNote);
  t.notes.push_back(kBasisNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace internal
}  // namespace replanbench::report
