// The paper's findings on this run's Table 3 cells, each classified by ClassifyFinding: implied
// by the fit, set from the paper, or predicted; only predictions count as evidence.
#include "replanbench/common/profile_label.h"
#include "replanbench/report/calibration.h"
#include "table_parts.h"

namespace replanbench::report {

using namespace internal;

namespace {

struct Range {
  double lo = 0, hi = 1;
};
using CellId = std::pair<store::CorrectionMode, std::string>;

// What the fit says of every cell of a profile: a fitted cell lies within the fit's tolerance
// of the paper's value, and each declared bound (cell >= at_least) carries the lower end up
// and the upper end down. Cells the fit says nothing about stay [0, 1].
std::map<CellId, Range> FittedRanges(const ProfileCalibration& p, const std::string& profile,
                                     const PaperCellValue& paper) {
  std::map<CellId, Range> r;
  for (const CalibrationFit& fit : p.fits) {
    if (!fit.at_bound.empty()) continue;
    const auto v = paper({profile, fit.cell.corrections, fit.cell.metric});
    if (!v) continue;
    r[{fit.cell.corrections, fit.cell.metric}] = {std::max(0.0, *v - p.tolerance),
                                                  std::min(1.0, *v + p.tolerance)};
  }
  for (std::size_t pass = 0; pass <= p.bounds.size(); ++pass) {
    for (const CalibrationBound& b : p.bounds) {
      Range& hi = r[{b.cell.corrections, b.cell.metric}];
      Range& lo = r[{b.at_least.corrections, b.at_least.metric}];
      hi.lo = std::max(hi.lo, lo.lo);
      lo.hi = std::min(lo.hi, hi.hi);
    }
  }
  return r;
}

std::string CellLabel(const FindingCell& c) {
  return c.profile + ", " + Table3RowLabel(c.corrections) + ", " +
         (c.metric == "task" ? "Task Succ." : "Sel. Succ.");
}

const char* CellClassName(CellClass c) {
  switch (c) {
    case CellClass::kFitted:
      return "fitted";
    case CellClass::kAtBound:
      return "at bound (not fitted)";
    case CellClass::kSetFromPaper:
      return "set from the paper";
    case CellClass::kPredicted:
      break;
  }
  return "predicted";
}

std::string RangeText(const Range& r) { return "[" + Pct(r.lo) + ", " + Pct(r.hi) + "]"; }

}  // namespace

const char* FindingBasisName(FindingBasis b) {
  switch (b) {
    case FindingBasis::kImplied:
      return "implied by the fit";
    case FindingBasis::kSetFromPaper:
      return "set from the paper";
    case FindingBasis::kPredicted:
      break;
  }
  return "predicted";
}

FindingClass ClassifyFinding(const std::map<std::string, ProfileCalibration>& declarations,
                             const PaperFinding& f, const PaperCellValue& paper) {
  std::vector<FindingCell> cells = {f.cell};
  if (f.other) cells.push_back(*f.other);
  FindingClass out;
  std::vector<CellClass> classes;
  std::string listed;
  for (const FindingCell& c : cells) {
    classes.push_back(ClassifyCell(declarations, c.profile, c.corrections, c.metric));
    listed += std::string(listed.empty() ? "" : "; ") + CellLabel(c) + ": " +
              CellClassName(classes.back());
  }
  auto all = [&](CellClass k) {
    return std::all_of(classes.begin(), classes.end(), [&](CellClass c) { return c == k; });
  };
  auto any = [&](CellClass k) {
    return std::any_of(classes.begin(), classes.end(), [&](CellClass c) { return c == k; });
  };
  if (all(CellClass::kFitted)) {
    out.basis = FindingBasis::kImplied;
    out.why = "every cell fitted (" + listed + ")";
    return out;
  }
  auto range_of = [&](const FindingCell& c) {
    auto it = declarations.find(c.profile);
    if (it == declarations.end()) return Range{};
    const auto ranges = FittedRanges(it->second, c.profile, paper);
    auto r = ranges.find({c.corrections, c.metric});
    return r == ranges.end() ? Range{} : r->second;
  };
  const Range a = range_of(f.cell);
  std::string decided;
  if (f.test == "at_least") {
    if (a.lo >= f.value - 1e-9) decided = "holds";
    if (a.hi < f.value - 1e-9) decided = "misses";
    decided += decided.empty() ? "" : ": the fit puts the cell in " + RangeText(a);
  } else {
    const Range b = range_of(*f.other);
    if (a.hi < b.lo) decided = "holds";
    if (a.lo >= b.hi) decided = "misses";
    decided += decided.empty() ? ""
                               : ": the fit puts the cell in " + RangeText(a) + ", the other in " +
                                     RangeText(b);
  }
  if (!decided.empty()) {
    out.basis = FindingBasis::kImplied;
    out.why = "fitted cells and the declared bounds decide it (" + decided + "; " + listed + ")";
  } else if (any(CellClass::kSetFromPaper) || any(CellClass::kAtBound)) {
    out.basis = FindingBasis::kSetFromPaper;
    out.why = listed;
  } else {
    out.basis = FindingBasis::kPredicted;
    out.why = listed;
  }
  return out;
}

namespace internal {

namespace {

// The paper's Table 3 value of a profile's cell, through the profile's declared paper column.
PaperCellValue PaperCells(const std::map<std::string, ProfileCalibration>& declarations) {
  return [&declarations](const FindingCell& c) -> std::optional<double> {
    auto it = declarations.find(c.profile);
    if (it == declarations.end()) return std::nullopt;
    for (const PaperValue& v : PaperValues()) {
      if (v.table == "Table 3" && v.vlm_column == it->second.paper_column &&
          v.corrections == c.corrections && v.metric == c.metric) {
        return v.value;
      }
    }
    return std::nullopt;
  };
}

// Whether this run obeys the bounds the rule relies on (point estimates).
template <typename Proportion>
std::string BoundsNote(const std::map<std::string, ProfileCalibration>& declarations,
                       const Proportion& proportion) {
  int checked = 0, held = 0;
  std::string violated;
  for (const auto& [profile, p] : declarations) {
    for (const CalibrationBound& b : p.bounds) {
      const FindingCell hi{profile, b.cell.corrections, b.cell.metric};
      const FindingCell lo{profile, b.at_least.corrections, b.at_least.metric};
      const ClusteredProportion* x = proportion(hi);
      const ClusteredProportion* y = proportion(lo);
      if (!x || !y) continue;
      ++checked;
      if (x->p >= y->p) {
        ++held;
      } else {
        violated +=
            "; " + CellLabel(hi) + " " + Pct(x->p) + " < " + CellLabel(lo) + " " + Pct(y->p);
      }
    }
  }
  return "Declared bounds (configs/calibration.json, per profile \"bounds\": cell >= "
         "at_least) the rule may use: " +
         std::to_string(held) + " of " + std::to_string(checked) +
         " hold on this run's point estimates" + (violated.empty() ? "." : violated + ".");
}

struct Tally {
  int findings = 0, in_run = 0, hold = 0;
};

}  // namespace

Table BuildFindings(const RunData& run, const std::vector<CellMetrics>& cells) {
  Table t;
  t.id = "paper_findings";
  t.title = "The paper's findings on its Table 3 cells, each with what it can show.";
  t.header = {{{"Finding"},
               {"Source"},
               {"Cell"},
               {"This run"},
               {"Against"},
               {"Holds"},
               {"Within tolerance"},
               {"Basis"},
               {"Why"}}};
  t.align = "lllcclcll";
  const std::string variant = PaperVariant(run, "table3");
  const auto& declarations = Calibration();
  const PaperCellValue paper = PaperCells(declarations);
  auto proportion = [&](const FindingCell& c) -> const ClusteredProportion* {
    const CellMetrics* m = FindCell(cells, std::string(kSyntheticPrefix) + c.profile, "table3",
                                    variant, c.corrections);
    if (m == nullptr) return nullptr;
    const ClusteredProportion* cp = c.metric == "task" ? &m->task : &m->selection;
    return cp->n > 0 ? cp : nullptr;
  };
  std::map<FindingBasis, Tally> tally;
  for (const PaperFinding& f : Findings()) {
    const FindingClass k = ClassifyFinding(declarations, f, paper);
    const ClusteredProportion* a = proportion(f.cell);
    const ClusteredProportion* b = f.other ? proportion(*f.other) : nullptr;
    std::string against, holds = "not in this run", tolerance;
    bool known = a != nullptr, ok = false;
    if (f.test == "at_least") {
      against = ">= " + Pct(f.value) + " (the paper's)";
      ok = known && a->p >= f.value - 1e-12;
      if (known && f.tolerance) {
        tolerance = (a->p >= f.value - *f.tolerance - 1e-12 ? "holds" : "misses") +
                    std::string(" (>= ") + Pct(f.value - *f.tolerance) + ")";
      }
    } else {
      against = "below " + CellLabel(*f.other) + ": " + (b ? PropCountCell(*b) : "not in this run");
      known = known && b != nullptr;
      ok = known && a->p < b->p;
    }
    Tally& n = tally[k.basis];
    ++n.findings;
    if (known) {
      holds = ok ? "holds" : "MISSES" + (f.note.empty() ? std::string() : ": " + f.note);
      ++n.in_run;
      n.hold += ok;
    }
    t.rows.push_back({{f.text},
                      {f.source},
                      {CellLabel(f.cell)},
                      {a ? PropCountCell(*a) : "not in this run"},
                      {against},
                      {holds},
                      {tolerance},
                      {FindingBasisName(k.basis)},
                      {k.why}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no findings declared", 9}});
  int total = 0;
  for (const auto& [basis, n] : tally) total += n.findings;
  const Tally pred = tally[FindingBasis::kPredicted], implied = tally[FindingBasis::kImplied],
              set = tally[FindingBasis::kSetFromPaper];
  auto counted = [](const Tally& n) {
    return std::to_string(n.hold) + " hold" +
           (n.in_run < n.findings
                ? " (" + std::to_string(n.findings - n.in_run) + " not in this run)"
                : "");
  };
  t.notes.push_back(std::to_string(total) + " findings: " + std::to_string(pred.findings) +
                    " predictions, of which " + counted(pred) + "; " +
                    std::to_string(implied.findings) + " implied by the fit (" + counted(implied) +
                    "); " + std::to_string(set.findings) + " set from the paper (" + counted(set) +
                    "). Only the predictions are evidence.");
  auto tally_json = [](const Tally& n) {
    return nlohmann::json{{"findings", n.findings}, {"in_run", n.in_run}, {"hold", n.hold}};
  };
  t.summary = {{"findings", total},
               {"predicted", tally_json(pred)},
               {"implied_by_the_fit", tally_json(implied)},
               {"set_from_the_paper", tally_json(set)}};
  t.notes.push_back(
      "Every ordering and threshold the paper states on its Table 3 cells (configs/"
      "calibration.json, \"findings\"), at the paper's own values. Holds: on the point "
      "estimates, against the paper's threshold; Within tolerance: the stated tolerance, shown "
      "beside and never in its place. Basis, by a rule in code (calibration.h, "
      "ClassifyFinding): implied by the fit = every cell is fitted, or the fitted cells (the "
      "paper's value +- the fit's tolerance) carried through the profile's declared bounds "
      "decide it whatever the other cells do; set from the paper = otherwise, a cell was read "
      "to choose a hand-set parameter, or its fitted parameter ended at its bound; predicted = "
      "nothing was tuned to its cells. Why: each cell's class, and the ranges where they "
      "decided.");
  t.notes.push_back(BoundsNote(declarations, proportion));
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace internal
}  // namespace replanbench::report
