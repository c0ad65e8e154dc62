// The calibration declarations of the synthetic profiles (configs/calibration.json): which
// profile parameter scripts/calibrate.py fits to which of the paper's Table 3 cells (and
// whether the fit left it at a bound), which parameters are set by hand and which cells were
// read to choose them, the bounds a profile obeys, and the paper's findings. The paper
// comparison and the findings read them to classify, by one rule (ClassifyFinding), what a
// cell or a finding of this run can show.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/store/records.h"

namespace replanbench::report {

// A Table 3 cell of one profile: a correction configuration and "task", "selection" or
// "latency".
struct CalibrationCell {
  store::CorrectionMode corrections = store::CorrectionMode::kNone;
  std::string metric;
};

struct CalibrationFit {
  std::string parameter;  // "external.fn_logit_base", ...
  CalibrationCell cell;   // the paper cell it is fitted to
  std::string at_bound;   // "lower" / "upper": the fit ended at that end of the range; "" fitted
};

// A property of a profile: `cell` >= `at_least` (the same metric), with its reason.
struct CalibrationBound {
  CalibrationCell cell, at_least;
  std::string why;
};

struct HandSet {
  std::vector<std::string> parameters;
  std::vector<CalibrationCell> cells;  // read when the parameters were chosen (may be empty)
  std::string reason;
};

struct ProfileCalibration {
  std::string paper_column;  // PaperValue::vlm_column
  std::vector<CalibrationFit> fits;
  std::vector<HandSet> set_by_hand;
  std::vector<CalibrationBound> bounds;
  double tolerance = 0;  // the fit's declared tolerance ($.fit.tolerance), as a proportion
};

// The data file, relative to the source root (DataPath).
inline constexpr const char* kCalibrationFile = "configs/calibration.json";

// Reads a declarations file strictly: {"description", "fit": {...the script's settings...},
// "profiles": {NAME: {"paper_column", "fits": [{"parameter", "corrections", "metric", and the
// script's "splits_into", "range", "step", "slope", "why"}], "set_by_hand": [{"parameters",
// "cells": [{"corrections", "metric"}], "reason"}]}}}. An unknown key, correction or metric, a
// profile with more than one declared row besides "none" (w/o Both), or a cell both fitted and
// set by hand is an InputError naming the file and the path inside it.
std::map<std::string, ProfileCalibration> LoadCalibration(const std::filesystem::path& file);
// The same from parsed JSON; `name` stands for the file in messages.
std::map<std::string, ProfileCalibration> LoadCalibration(const nlohmann::json& j,
                                                          const std::string& name);
// kCalibrationFile, loaded on first use.
const std::map<std::string, ProfileCalibration>& Calibration();

// One of the paper's qualitative findings that the synthetic profiles must reproduce as a
// prediction (none of its cells is a declared target): "at_least" holds when the
// cell's rate is >= value, "below" when the cell's rate is below the other cell's. Read from
// kCalibrationFile's "findings" (scripts/calibrate.py --predict checks the same list); the
// report's paper_findings table evaluates them on the run's Table 3 cells.
struct FindingCell {
  std::string profile;  // a declared synthetic profile: the run's "synthetic:PROFILE"
  store::CorrectionMode corrections = store::CorrectionMode::kNone;
  std::string metric;  // "task" or "selection"
};
struct PaperFinding {
  std::string text;
  std::string source;  // where the paper states it ("Table 3", "text (Results) and Table 3")
  std::string test;    // "at_least" or "below"
  FindingCell cell;
  double value = 0;                  // at_least: the paper's threshold
  std::optional<double> tolerance;   // at_least: shown beside, never instead of the threshold
  std::optional<FindingCell> other;  // below
  std::string note;                  // optional: why it misses, where that is known
};
// Reads the "findings" array of a declarations file strictly ([] when the key is absent); a
// profile that is not declared, an unknown test or metric is an InputError naming the path.
std::vector<PaperFinding> LoadFindings(const std::filesystem::path& file);
std::vector<PaperFinding> LoadFindings(const nlohmann::json& j, const std::string& name);
// kCalibrationFile's findings, loaded on first use.
const std::vector<PaperFinding>& Findings();

// What the declarations make of a Table 3 cell of a synthetic profile.
enum class CellClass {
  kFitted,        // a fit targets it and its parameter is inside its range
  kAtBound,       // a fit targets it but its parameter ended at a bound: not fitted
  kSetFromPaper,  // a hand-set declaration names it: it was read to choose a parameter
  kPredicted,     // nothing was tuned to it
};
CellClass ClassifyCell(const std::map<std::string, ProfileCalibration>& declarations,
                       const std::string& profile, store::CorrectionMode corrections,
                       const std::string& metric);

// The basis of a Table 3 cell of synthetic profile `profile`, from ClassifyCell: "fitted
// (PARAMETER)", "at bound (PARAMETER at its lower bound): targeted, not fitted", "set from the
// paper: REASON" or "predicted". A profile without declarations gives "predicted (no
// calibration declared)".
std::string CellBasis(const std::map<std::string, ProfileCalibration>& declarations,
                      const std::string& profile, store::CorrectionMode corrections,
                      const std::string& metric);

// The rule that says what a finding can show:
//  - implied by the fit: every cell of it is fitted; or its outcome (holds or misses) follows
//    from the fitted cells' ranges (the paper's value +- the fit's tolerance) carried through
//    the profile's declared bounds, whatever the unfitted cells do;
//  - set from the paper: otherwise, when a cell of it was read to choose a hand-set parameter
//    or is a fitted cell whose parameter ended at its bound;
//  - predicted: otherwise. Only predictions are evidence.
// `paper` gives the paper's value of a cell (nullopt where the paper prints none).
enum class FindingBasis { kImplied, kSetFromPaper, kPredicted };
struct FindingClass {
  FindingBasis basis = FindingBasis::kPredicted;
  std::string why;  // the cells and bounds that decided it
};
using PaperCellValue = std::function<std::optional<double>(const FindingCell&)>;
FindingClass ClassifyFinding(const std::map<std::string, ProfileCalibration>& declarations,
                             const PaperFinding& finding, const PaperCellValue& paper);
const char* FindingBasisName(FindingBasis b);  // "implied by the fit", ...

}  // namespace replanbench::report
