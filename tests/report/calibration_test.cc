#include "replanbench/report/calibration.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"

namespace replanbench::report {
namespace {

namespace fs = std::filesystem;
using store::CorrectionMode;

// Writes `text` to a temporary file and returns the InputError LoadCalibration gives ("" if none).
std::string LoadError(const std::string& text) {
  const fs::path file =
      fs::temp_directory_path() / ("rb_calibration." + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(file);
    out << text;
  }
  std::string error;
  try {
    LoadCalibration(file);
  } catch (const InputError& e) {
    error = e.what();
  }
  std::error_code ec;
  fs::remove(file, ec);
  return error;
}

const char* kFit = R"("range": [0, 1], "step": 0.1, "slope": 1, "why": "w")";

std::string Profile(const std::string& fits, const std::string& hand) {
  return R"({"description": "d", "fit": {"env": "mujoco"}, "profiles": {"p": {)"
         R"("paper_column": "o4-mini", "fits": [)" +
         fits + R"(], "set_by_hand": [)" + hand + "]}}}";
}

std::string Fit(const std::string& parameter, const std::string& corrections,
                const std::string& metric) {
  return R"({"parameter": ")" + parameter + R"(", "corrections": ")" + corrections +
         R"(", "metric": ")" + metric + R"(", )" + kFit + "}";
}

TEST(CalibrationTest, TheCommittedDeclarationsLoadAndNameEachBasis) {
  const auto d = LoadCalibration(DataPath(kCalibrationFile));
  ASSERT_EQ(d.size(), 3u);
  for (const auto& [name, p] : d) {
    // the w/o Both row is targeted for every profile: Task Succ. fitted; Sel. Succ. fitted
    // or, where the fit left p_fallback_invalid at 0, at bound
    EXPECT_EQ(CellBasis(d, name, CorrectionMode::kNone, "task").rfind("fitted (", 0), 0u) << name;
    const std::string sel = CellBasis(d, name, CorrectionMode::kNone, "selection");
    EXPECT_TRUE(sel.rfind("fitted (", 0) == 0 || sel.rfind("at bound (", 0) == 0) << sel;
    // the latency means are the paper's printed selection times: set by hand
    EXPECT_EQ(CellBasis(d, name, CorrectionMode::kFull, "latency").rfind("set from the paper: ", 0),
              0u)
        << name;
  }
  EXPECT_EQ(CellBasis(d, "o4-mini", CorrectionMode::kFull, "task"),
            "fitted (external.fn_logit_base)");
  EXPECT_EQ(CellBasis(d, "o4-mini", CorrectionMode::kExternal, "task"), "predicted");
  // o4-mini's internal priors were chosen reading its 100 % rows
  EXPECT_EQ(CellBasis(d, "o4-mini", CorrectionMode::kInternal, "selection")
                .rfind("set from the paper", 0),
            0u);
  EXPECT_EQ(CellBasis(d, "5.4-mini-none", CorrectionMode::kInternal, "task"),
            "fitted (internal.detection)");
  EXPECT_EQ(
      CellBasis(d, "5.4-mini-none", CorrectionMode::kFull, "task").rfind("set from the paper", 0),
      0u);
  EXPECT_EQ(CellBasis(d, "5.4-mini-medium", CorrectionMode::kExternal, "task")
                .rfind("set from the paper", 0),
            0u);
  EXPECT_EQ(CellBasis(d, "5.4-mini-medium", CorrectionMode::kFull, "task"), "predicted");
  EXPECT_EQ(CellBasis(d, "5.4-mini-none", CorrectionMode::kNone, "selection"),
            "at bound (selection.p_fallback_invalid at its lower bound): targeted, not fitted");
  EXPECT_EQ(CellBasis(d, "other", CorrectionMode::kNone, "task"),
            "predicted (no calibration declared)");
}

TEST(CalibrationTest, AMinimalFileLoads) {
  EXPECT_EQ(LoadError(Profile(Fit("a.b", "none", "task") + "," + Fit("c.d", "full", "task"),
                              R"({"parameters": ["x.y"], "cells": [{"corrections": "full",)"
                              R"( "metric": "latency"}], "reason": "r"})")),
            "");
}

TEST(CalibrationTest, MoreThanOneDeclaredRowIsRefused) {
  const std::string e =
      LoadError(Profile(Fit("a.b", "none", "task") + "," + Fit("c.d", "full", "task") + "," +
                            Fit("e.f", "internal", "task"),
                        ""));
  EXPECT_NE(e.find("$.profiles.p.fits"), std::string::npos) << e;
  EXPECT_NE(e.find("at most one other declared row"), std::string::npos) << e;
}

TEST(CalibrationTest, ACellBothFittedAndSetByHandIsRefused) {
  const std::string e = LoadError(
      Profile(Fit("a.b", "full", "task"),
              R"({"parameters": ["x"], "cells": [{"corrections": "full", "metric": "task"}],)"
              R"( "reason": "r"})"));
  EXPECT_NE(e.find("both"), std::string::npos) << e;
}

TEST(CalibrationTest, UnknownKeysAndNamesGiveThePath) {
  EXPECT_NE(LoadError(Profile(Fit("a.b", "none", "speed"), "")).find("fits[0].metric"),
            std::string::npos);
  EXPECT_NE(LoadError(Profile(Fit("a.b", "sometimes", "task"), "")).find("corrections"),
            std::string::npos);
  const std::string e = LoadError(R"({"fit": {}, "profiles": {}, "extra": 1})");
  EXPECT_NE(e.find("extra"), std::string::npos) << e;
}

// Writes `text` to a temporary file and returns the InputError LoadFindings gives ("" if none).
std::string FindingsError(const std::string& text) {
  const fs::path file =
      fs::temp_directory_path() / ("rb_findings." + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(file);
    out << text;
  }
  std::string error;
  try {
    LoadFindings(file);
  } catch (const InputError& e) {
    error = e.what();
  }
  std::error_code ec;
  fs::remove(file, ec);
  return error;
}

std::string WithFindings(const std::string& findings) {
  return R"({"fit": {}, "profiles": {"p": {"paper_column": "o4-mini", "fits": [], )"
         R"("set_by_hand": []}}, "findings": [)" +
         findings + "]}";
}

TEST(CalibrationTest, TheCommittedFindingsLoad) {
  const auto f = LoadFindings(DataPath(kCalibrationFile));
  ASSERT_EQ(f.size(), 28u);
  EXPECT_EQ(f[0].test, "at_least");
  EXPECT_EQ(f[0].cell.profile, "o4-mini");
  EXPECT_EQ(f[0].cell.corrections, CorrectionMode::kInternal);
  EXPECT_EQ(f[0].cell.metric, "selection");
  EXPECT_DOUBLE_EQ(f[0].value, 1.0);  // the paper's 100 %, a tolerance beside
  ASSERT_TRUE(f[0].tolerance.has_value());
  EXPECT_FALSE(f[0].other.has_value());
  EXPECT_FALSE(f[0].source.empty());
  // every ordering the paper's Table 3 states, o4-mini w/o Internal below Full among them
  int below = 0;
  bool internal_below_full = false;
  for (const PaperFinding& x : f) {
    if (x.test != "below") continue;
    ++below;
    internal_below_full |= x.cell.profile == "o4-mini" &&
                           x.cell.corrections == CorrectionMode::kExternal &&
                           x.other->corrections == CorrectionMode::kFull && x.cell.metric == "task";
  }
  EXPECT_EQ(below, 23);
  EXPECT_TRUE(internal_below_full);
}

TEST(CalibrationTest, AtBoundAndBoundsLoad) {
  const std::string text =
      R"({"fit": {"tolerance": 0.02}, "profiles": {"p": {"paper_column": "o4-mini", )"
      R"("fits": [{"parameter": "a.b", "corrections": "none", "metric": "task", )" +
      std::string(kFit) +
      R"(, "at_bound": "lower"}], "set_by_hand": [], "bounds": [{"cell": {"corrections": )"
      R"("internal", "metric": "task"}, "at_least": {"corrections": "none", "metric": )"
      R"("task"}, "why": "w"}]}}})";
  const auto d = LoadCalibration(nlohmann::json::parse(text), "t.json");
  const ProfileCalibration& p = d.at("p");
  EXPECT_EQ(p.fits[0].at_bound, "lower");
  EXPECT_DOUBLE_EQ(p.tolerance, 0.02);
  ASSERT_EQ(p.bounds.size(), 1u);
  EXPECT_EQ(CellBasis(d, "p", CorrectionMode::kNone, "task"),
            "at bound (a.b at its lower bound): targeted, not fitted");
  const std::string bad = LoadError(
      R"({"fit": {}, "profiles": {"p": {"paper_column": "o4-mini", "fits": [], )"
      R"("set_by_hand": [], "bounds": [{"cell": {"corrections": "internal", "metric": )"
      R"("task"}, "at_least": {"corrections": "none", "metric": "selection"}, "why": "w"}]}}})");
  EXPECT_NE(bad.find("at_least"), std::string::npos) << bad;
}

TEST(CalibrationTest, BadFindingsNameThePath) {
  EXPECT_EQ(FindingsError(WithFindings("")), "");
  const std::string profile = FindingsError(
      WithFindings(R"({"text": "t", "test": "at_least", "value": 0.9, )"
                   R"("cell": {"profile": "q", "corrections": "full", "metric": "task"}})"));
  EXPECT_NE(profile.find("$.findings[0].cell.profile"), std::string::npos) << profile;
  EXPECT_NE(profile.find("\"q\""), std::string::npos) << profile;
  const std::string test = FindingsError(
      WithFindings(R"({"text": "t", "test": "above", "value": 0.9, )"
                   R"("cell": {"profile": "p", "corrections": "full", "metric": "task"}})"));
  EXPECT_NE(test.find("$.findings[0].test"), std::string::npos) << test;
  const std::string other = FindingsError(
      WithFindings(R"({"text": "t", "test": "below", )"
                   R"("cell": {"profile": "p", "corrections": "full", "metric": "task"}})"));
  EXPECT_NE(other.find("other"), std::string::npos) << other;
}

}  // namespace
}  // namespace replanbench::report
