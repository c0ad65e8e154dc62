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

}  // namespace
}  // namespace replanbench::report
