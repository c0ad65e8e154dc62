// Calibration declarations (configs/calibration.json), read strictly, and the rule that
// classifies a cell or a finding (fitted / at bound / set from the paper / predicted).
#include "replanbench/report/calibration.h"

#include <algorithm>
#include <set>

#include "replanbench/common/error.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/provenance.h"

namespace replanbench::report {

namespace {

CalibrationCell ReadCell(JsonReader& r, bool allow_latency) {
  CalibrationCell c;
  c.corrections = store::ParseCorrectionModeOrThrow(r.String("corrections"),
                                                    r.file() + ": at " + r.PathOf("corrections"));
  c.metric = allow_latency ? r.Enum("metric", {"task", "selection", "latency"})
                           : r.Enum("metric", {"task", "selection"});
  return c;
}

bool SameCell(const CalibrationCell& a, const CalibrationCell& b) {
  return a.corrections == b.corrections && a.metric == b.metric;
}

CalibrationFit ReadFit(JsonReader& f) {
  CalibrationFit fit;
  fit.parameter = f.String("parameter");
  fit.cell = ReadCell(f, false);
  if (f.Has("splits_into")) f.Raw("splits_into");
  f.Numbers("range");
  f.Number("step");
  f.Number("slope");
  f.String("why");
  fit.at_bound = f.Enum("at_bound", {"lower", "upper"}, "");
  f.Finish();
  return fit;
}

CalibrationBound ReadBound(JsonReader& b) {
  CalibrationBound bound;
  JsonReader cell = b.Object("cell");
  bound.cell = ReadCell(cell, false);
  cell.Finish();
  JsonReader at_least = b.Object("at_least");
  bound.at_least = ReadCell(at_least, false);
  at_least.Finish();
  if (bound.cell.metric != bound.at_least.metric || SameCell(bound.cell, bound.at_least)) {
    b.Fail("at_least", "another correction configuration on the same metric",
           bound.at_least.metric);
  }
  bound.why = b.String("why");
  b.Finish();
  return bound;
}

// The fit's tolerance: $.fit holds the script's settings; only "tolerance" matters here.
double FitTolerance(const nlohmann::json& fit) {
  if (!fit.is_object() || !fit.contains("tolerance") || !fit["tolerance"].is_number()) return 0;
  return fit["tolerance"].get<double>();
}

}  // namespace

std::map<std::string, ProfileCalibration> LoadCalibration(const nlohmann::json& j,
                                                          const std::string& name) {
  JsonReader top(j, name);
  top.String("description", "");
  const double tolerance = FitTolerance(top.Raw("fit"));
  if (top.Has("findings")) top.Raw("findings");  // LoadFindings
  JsonReader profiles = top.Object("profiles");
  std::map<std::string, ProfileCalibration> out;
  for (const std::string& profile : profiles.Keys()) {
    JsonReader p = profiles.Object(profile);
    ProfileCalibration pc;
    pc.tolerance = tolerance;
    pc.paper_column = p.Enum("paper_column", {"o4-mini", "5.4-mini (medium)", "5.4-mini (none)"});
    std::set<store::CorrectionMode> rows;
    for (JsonReader& f : p.Objects("fits")) {
      pc.fits.push_back(ReadFit(f));
      const store::CorrectionMode mode = pc.fits.back().cell.corrections;
      if (mode != store::CorrectionMode::kNone) rows.insert(mode);
    }
    if (rows.size() > 1) {
      throw InputError(name + ": at " + p.PathOf("fits") +
                       ": expected the w/o Both row and at most one other declared row, found " +
                       std::to_string(rows.size()) + " others");
    }
    for (JsonReader& h : p.Objects("set_by_hand")) {
      HandSet hs;
      hs.parameters = h.Strings("parameters");
      for (JsonReader& c : h.Objects("cells")) {
        hs.cells.push_back(ReadCell(c, true));
        for (const CalibrationFit& fit : pc.fits) {
          if (SameCell(fit.cell, hs.cells.back())) {
            throw InputError(name + ": at " + c.path() +
                             ": a cell is either fitted or set by hand, this one is both");
          }
        }
        c.Finish();
      }
      hs.reason = h.String("reason");
      h.Finish();
      pc.set_by_hand.push_back(hs);
    }
    if (p.Has("bounds")) {
      for (JsonReader& b : p.Objects("bounds")) pc.bounds.push_back(ReadBound(b));
    }
    p.Finish();
    out.emplace(profile, pc);
  }
  profiles.Finish();
  top.Finish();
  return out;
}

std::map<std::string, ProfileCalibration> LoadCalibration(const std::filesystem::path& file) {
  return LoadCalibration(ReadJsonFile(file), file.string());
}

const std::map<std::string, ProfileCalibration>& Calibration() {
  static const auto declarations = LoadCalibration(DataPath(kCalibrationFile));
  return declarations;
}

std::vector<PaperFinding> LoadFindings(const nlohmann::json& j, const std::string& name) {
  const auto profiles = LoadCalibration(j, name);
  JsonReader top(j, name);
  std::vector<PaperFinding> out;
  if (!top.Has("findings")) return out;
  auto read_cell = [&](JsonReader& r) {
    FindingCell c;
    c.profile = r.String("profile");
    if (profiles.count(c.profile) == 0) {
      throw InputError(name + ": at " + r.PathOf("profile") +
                       ": expected a profile declared under $.profiles, found \"" + c.profile +
                       "\"");
    }
    c.corrections = store::ParseCorrectionModeOrThrow(r.String("corrections"),
                                                      r.file() + ": at " + r.PathOf("corrections"));
    c.metric = r.Enum("metric", {"task", "selection"});
    r.Finish();
    return c;
  };
  for (JsonReader& f : top.Objects("findings")) {
    PaperFinding pf;
    pf.text = f.String("text");
    pf.source = f.String("source", "");
    pf.test = f.Enum("test", {"at_least", "below"});
    JsonReader cell = f.Object("cell");
    pf.cell = read_cell(cell);
    if (pf.test == "at_least") {
      pf.value = f.Number("value");
      pf.tolerance = f.OptionalNumber("tolerance");
    } else {
      JsonReader other = f.Object("other");
      pf.other = read_cell(other);
    }
    pf.note = f.String("note", "");
    f.Finish();
    out.push_back(pf);
  }
  return out;
}

std::vector<PaperFinding> LoadFindings(const std::filesystem::path& file) {
  return LoadFindings(ReadJsonFile(file), file.string());
}

const std::vector<PaperFinding>& Findings() {
  static const auto findings = LoadFindings(DataPath(kCalibrationFile));
  return findings;
}

CellClass ClassifyCell(const std::map<std::string, ProfileCalibration>& declarations,
                       const std::string& profile, store::CorrectionMode corrections,
                       const std::string& metric) {
  auto it = declarations.find(profile);
  if (it == declarations.end()) return CellClass::kPredicted;
  const CalibrationCell cell{corrections, metric};
  bool fitted = false, at_bound = false;
  for (const CalibrationFit& fit : it->second.fits) {
    if (!SameCell(fit.cell, cell)) continue;
    (fit.at_bound.empty() ? fitted : at_bound) = true;
  }
  if (at_bound) return CellClass::kAtBound;  // one parameter of the cell not fitted is enough
  if (fitted) return CellClass::kFitted;
  for (const HandSet& h : it->second.set_by_hand) {
    for (const CalibrationCell& c : h.cells) {
      if (SameCell(c, cell)) return CellClass::kSetFromPaper;
    }
  }
  return CellClass::kPredicted;
}

std::string CellBasis(const std::map<std::string, ProfileCalibration>& declarations,
                      const std::string& profile, store::CorrectionMode corrections,
                      const std::string& metric) {
  auto it = declarations.find(profile);
  if (it == declarations.end()) return "predicted (no calibration declared)";
  const CalibrationCell cell{corrections, metric};
  std::string fitted, at_bound;
  for (const CalibrationFit& fit : it->second.fits) {
    if (!SameCell(fit.cell, cell)) continue;
    if (fit.at_bound.empty()) {
      fitted += (fitted.empty() ? "" : ", ") + fit.parameter;
    } else {
      at_bound +=
          (at_bound.empty() ? "" : ", ") + fit.parameter + " at its " + fit.at_bound + " bound";
    }
  }
  switch (ClassifyCell(declarations, profile, corrections, metric)) {
    case CellClass::kAtBound:
      return "at bound (" + at_bound + "): targeted, not fitted" +
             (fitted.empty() ? "" : "; fitted (" + fitted + ")");
    case CellClass::kFitted:
      return "fitted (" + fitted + ")";
    case CellClass::kSetFromPaper:
      for (const HandSet& h : it->second.set_by_hand) {
        for (const CalibrationCell& c : h.cells) {
          if (SameCell(c, cell)) return "set from the paper: " + h.reason;
        }
      }
      break;
    case CellClass::kPredicted:
      break;
  }
  return "predicted";
}

}  // namespace replanbench::report
