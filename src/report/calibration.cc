// Calibration declarations (configs/calibration.json), read strictly.
#include "replanbench/report/calibration.h"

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

}  // namespace

std::map<std::string, ProfileCalibration> LoadCalibration(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  JsonReader top(j, file.string());
  top.String("description", "");
  top.Raw("fit");  // the script's settings (environment, seeds, tolerance)
  if (top.Has("findings")) top.Raw("findings");  // LoadFindings
  JsonReader profiles = top.Object("profiles");
  std::map<std::string, ProfileCalibration> out;
  for (const std::string& name : profiles.Keys()) {
    JsonReader p = profiles.Object(name);
    ProfileCalibration pc;
    pc.paper_column = p.Enum("paper_column", {"o4-mini", "5.4-mini (medium)", "5.4-mini (none)"});
    std::set<store::CorrectionMode> rows;
    for (JsonReader& f : p.Objects("fits")) {
      CalibrationFit fit;
      fit.parameter = f.String("parameter");
      fit.cell = ReadCell(f, false);
      if (f.Has("splits_into")) f.Raw("splits_into");
      f.Numbers("range");
      f.Number("step");
      f.Number("slope");
      f.String("why");
      f.Finish();
      if (fit.cell.corrections != store::CorrectionMode::kNone) rows.insert(fit.cell.corrections);
      pc.fits.push_back(fit);
    }
    if (rows.size() > 1) {
      throw InputError(file.string() + ": at " + p.PathOf("fits") +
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
            throw InputError(file.string() + ": at " + c.path() +
                             ": a cell is either fitted or set by hand, this one is both");
          }
        }
        c.Finish();
      }
      hs.reason = h.String("reason");
      h.Finish();
      pc.set_by_hand.push_back(hs);
    }
    p.Finish();
    out.emplace(name, pc);
  }
  profiles.Finish();
  top.Finish();
  return out;
}

const std::map<std::string, ProfileCalibration>& Calibration() {
  static const auto declarations = LoadCalibration(DataPath(kCalibrationFile));
  return declarations;
}

std::vector<PaperFinding> LoadFindings(const std::filesystem::path& file) {
  const nlohmann::json j = ReadJsonFile(file);
  const auto profiles = LoadCalibration(file);
  JsonReader top(j, file.string());
  std::vector<PaperFinding> out;
  if (!top.Has("findings")) return out;
  auto read_cell = [&](JsonReader& r) {
    FindingCell c;
    c.profile = r.String("profile");
    if (profiles.count(c.profile) == 0) {
      throw InputError(file.string() + ": at " + r.PathOf("profile") +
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
    pf.test = f.Enum("test", {"at_least", "below"});
    JsonReader cell = f.Object("cell");
    pf.cell = read_cell(cell);
    if (pf.test == "at_least") {
      pf.value = f.Number("value");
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

const std::vector<PaperFinding>& Findings() {
  static const auto findings = LoadFindings(DataPath(kCalibrationFile));
  return findings;
}

std::string CellBasis(const std::map<std::string, ProfileCalibration>& declarations,
                      const std::string& profile, store::CorrectionMode corrections,
                      const std::string& metric) {
  auto it = declarations.find(profile);
  if (it == declarations.end()) return "predicted (no calibration declared)";
  const CalibrationCell cell{corrections, metric};
  std::string fitted;
  for (const CalibrationFit& fit : it->second.fits) {
    if (SameCell(fit.cell, cell)) fitted += (fitted.empty() ? "" : ", ") + fit.parameter;
  }
  if (!fitted.empty()) return "fitted (" + fitted + ")";
  for (const HandSet& h : it->second.set_by_hand) {
    for (const CalibrationCell& c : h.cells) {
      if (SameCell(c, cell)) return "set by hand: " + h.reason;
    }
  }
  return "predicted";
}

}  // namespace replanbench::report
