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
    // the w/o Both row is fitted for every profile
    EXPECT_EQ(CellBasis(d, name, CorrectionMode::kNone, "task").rfind("fitted (", 0), 0u) << name;
    EXPECT_EQ(CellBasis(d, name, CorrectionMode::kNone, "selection").rfind("fitted (", 0), 0u)
        << name;
    // the latency means are the paper's printed selection times: set by hand
    EXPECT_EQ(CellBasis(d, name, CorrectionMode::kFull, "latency").rfind("set by hand: ", 0), 0u)
        << name;
  }
  EXPECT_EQ(CellBasis(d, "o4-mini", CorrectionMode::kFull, "task"),
            "fitted (external.fn_logit_base)");
  EXPECT_EQ(CellBasis(d, "o4-mini", CorrectionMode::kExternal, "task"), "predicted");
  EXPECT_EQ(CellBasis(d, "o4-mini", CorrectionMode::kInternal, "selection"), "predicted");
  EXPECT_EQ(CellBasis(d, "5.4-mini-none", CorrectionMode::kInternal, "task"),
            "fitted (internal.detection)");
  EXPECT_EQ(CellBasis(d, "5.4-mini-none", CorrectionMode::kFull, "task").rfind("set by hand", 0),
            0u);
  EXPECT_EQ(
      CellBasis(d, "5.4-mini-medium", CorrectionMode::kExternal, "task").rfind("set by hand", 0),
      0u);
  EXPECT_EQ(CellBasis(d, "5.4-mini-medium", CorrectionMode::kFull, "task"), "predicted");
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
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].test, "at_least");
  EXPECT_EQ(f[0].cell.profile, "o4-mini");
  EXPECT_EQ(f[0].cell.corrections, CorrectionMode::kInternal);
  EXPECT_EQ(f[0].cell.metric, "selection");
  EXPECT_DOUBLE_EQ(f[0].value, 0.97);
  EXPECT_FALSE(f[0].other.has_value());
  EXPECT_EQ(f[3].test, "below");
  EXPECT_EQ(f[3].cell.profile, "5.4-mini-none");
  ASSERT_TRUE(f[3].other.has_value());
  EXPECT_NE(f[3].note.find("keep_initial"), std::string::npos);  // why it misses, where known
  EXPECT_TRUE(f[0].note.empty());
  EXPECT_EQ(f[3].other->corrections, CorrectionMode::kFull);
  // a finding is a prediction: no fit targets it, so at most one of its cells is a declared
  // target (o4-mini's Full cell is fitted, its w/o External cell is not)
  const auto d = LoadCalibration(DataPath(kCalibrationFile));
  auto fitted = [&](const FindingCell& c) {
    return CellBasis(d, c.profile, c.corrections, c.metric).rfind("fitted", 0) == 0;
  };
  for (const PaperFinding& x : f) {
    if (x.test == "at_least") {
      EXPECT_FALSE(fitted(x.cell)) << x.text;
    }
    if (x.test == "below") {
      EXPECT_FALSE(fitted(x.cell) && fitted(*x.other)) << x.text;
    }
  }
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
