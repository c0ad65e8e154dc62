// The calibration declarations of the synthetic profiles (configs/calibration.json): which
// profile parameter scripts/calibrate.py fits to which of the paper's Table 3 cells, and which
// parameters are set by hand and which cells were read to choose them. The paper comparison
// reads them to say, per cell, whether this run's value is fitted, set by hand or predicted.
#pragma once

#include <filesystem>
#include <map>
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
  std::string test;  // "at_least" or "below"
  FindingCell cell;
  double value = 0;                  // at_least
  std::optional<FindingCell> other;  // below
  std::string note;                  // optional: why it misses, where that is known
};
// Reads the "findings" array of a declarations file strictly ([] when the key is absent); a
// profile that is not declared, an unknown test or metric is an InputError naming the path.
std::vector<PaperFinding> LoadFindings(const std::filesystem::path& file);
// kCalibrationFile's findings, loaded on first use.
const std::vector<PaperFinding>& Findings();

// The basis of a Table 3 cell of synthetic profile `profile`: "fitted (PARAMETER)", "set by
// hand: REASON" (the cell was read to choose a hand-set parameter) or "predicted". A profile
// without declarations gives "predicted (no calibration declared)".
std::string CellBasis(const std::map<std::string, ProfileCalibration>& declarations,
                      const std::string& profile, store::CorrectionMode corrections,
                      const std::string& metric);

}  // namespace replanbench::report
