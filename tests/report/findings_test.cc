// The rule that says what a finding can show (ClassifyFinding), on hand-made declarations, and
// the paper_findings table's counts.
#include <gtest/gtest.h>

#include "hand_made_run.h"
#include "replanbench/report/calibration.h"
#include "replanbench/report/report.h"

namespace replanbench::report {
namespace {

using store::CorrectionMode;

// One profile: w/o Both Task fitted (paper 90 %), Full Task fitted at its bound, w/o External
// Sel. set from the paper, and the bound w/o External >= w/o Both on Task Succ.
std::map<std::string, ProfileCalibration> Declarations() {
  ProfileCalibration p;
  p.paper_column = "o4-mini";
  p.tolerance = 0.02;
  auto cell = [](CorrectionMode mode, const char* metric) {
    CalibrationCell c;
    c.corrections = mode;
    c.metric = metric;
    return c;
  };
  CalibrationFit a, b;
  a.parameter = "a";
  a.cell = cell(CorrectionMode::kNone, "task");
  b.parameter = "b";
  b.cell = cell(CorrectionMode::kFull, "task");
  b.at_bound = "lower";
  p.fits = {a, b};
  HandSet h;
  h.parameters = {"c"};
  h.cells = {cell(CorrectionMode::kInternal, "selection")};
  h.reason = "r";
  p.set_by_hand = {h};
  CalibrationBound bound;
  bound.cell = cell(CorrectionMode::kInternal, "task");
  bound.at_least = cell(CorrectionMode::kNone, "task");
  bound.why = "why";
  p.bounds = {bound};
  return {{"p", p}};
}

std::optional<double> Paper(const FindingCell& c) {
  if (c.corrections == CorrectionMode::kNone && c.metric == "task") return 0.90;
  if (c.corrections == CorrectionMode::kFull && c.metric == "task") return 0.70;
  return 1.0;
}

PaperFinding AtLeast(CorrectionMode mode, const std::string& metric, double value) {
  PaperFinding f;
  f.test = "at_least";
  f.cell = {"p", mode, metric};
  f.value = value;
  return f;
}

PaperFinding Below(CorrectionMode a, CorrectionMode b, const std::string& metric) {
  PaperFinding f;
  f.test = "below";
  f.cell = {"p", a, metric};
  f.other = FindingCell{"p", b, metric};
  return f;
}

TEST(FindingRuleTest, EachCaseOfTheRule) {
  const auto d = Declarations();
  auto basis = [&](const PaperFinding& f) { return ClassifyFinding(d, f, Paper).basis; };
  EXPECT_EQ(ClassifyCell(d, "p", CorrectionMode::kNone, "task"), CellClass::kFitted);
  EXPECT_EQ(ClassifyCell(d, "p", CorrectionMode::kFull, "task"), CellClass::kAtBound);
  EXPECT_EQ(ClassifyCell(d, "p", CorrectionMode::kInternal, "selection"), CellClass::kSetFromPaper);
  EXPECT_EQ(ClassifyCell(d, "p", CorrectionMode::kExternal, "task"), CellClass::kPredicted);
  // a fitted cell alone: implied
  EXPECT_EQ(basis(AtLeast(CorrectionMode::kNone, "task", 0.85)), FindingBasis::kImplied);
  // a predicted cell the fit's range plus a bound decides: w/o External >= w/o Both >= 88 %
  EXPECT_EQ(basis(AtLeast(CorrectionMode::kInternal, "task", 0.85)), FindingBasis::kImplied);
  // ... and one it does not decide (the paper's 100 %, not 97 %): predicted
  EXPECT_EQ(basis(AtLeast(CorrectionMode::kInternal, "task", 1.0)), FindingBasis::kPredicted);
  // a cell read to choose a hand-set parameter: set from the paper
  EXPECT_EQ(basis(AtLeast(CorrectionMode::kInternal, "selection", 1.0)),
            FindingBasis::kSetFromPaper);
  // an ordering of a predicted cell against a fitted one: predicted
  EXPECT_EQ(basis(Below(CorrectionMode::kExternal, CorrectionMode::kNone, "task")),
            FindingBasis::kPredicted);
  // an at-bound cell is not fitted: its ordering against the fitted one is set from the paper
  const FindingClass at_bound =
      ClassifyFinding(d, Below(CorrectionMode::kFull, CorrectionMode::kNone, "task"), Paper);
  EXPECT_EQ(at_bound.basis, FindingBasis::kSetFromPaper);
  EXPECT_NE(at_bound.why.find("at bound"), std::string::npos) << at_bound.why;
  // a fitted cell far below what the bound guarantees for another: implied
  ProfileCalibration fitted_full = d.at("p");
  fitted_full.fits[1].at_bound.clear();
  const std::map<std::string, ProfileCalibration> d2 = {{"p", fitted_full}};
  const FindingClass through_bound =
      ClassifyFinding(d2, Below(CorrectionMode::kFull, CorrectionMode::kInternal, "task"), Paper);
  EXPECT_EQ(through_bound.basis, FindingBasis::kImplied);
  EXPECT_NE(through_bound.why.find("holds"), std::string::npos) << through_bound.why;
  // the fit can also decide that a finding misses: still implied, not evidence
  EXPECT_EQ(
      ClassifyFinding(d2, Below(CorrectionMode::kNone, CorrectionMode::kFull, "task"), Paper).basis,
      FindingBasis::kImplied);
  EXPECT_STREQ(FindingBasisName(FindingBasis::kPredicted), "predicted");
}

TEST(FindingRuleTest, TheCommittedFindingsAreClassified) {
  const auto& f = Findings();
  ASSERT_GE(f.size(), 20u);
  auto find = [&](const std::string& start) -> const PaperFinding& {
    for (const PaperFinding& x : f) {
      if (x.text.rfind(start, 0) == 0) return x;
    }
    ADD_FAILURE() << start;
    return f[0];
  };
  auto paper = [&](const FindingCell& c) -> std::optional<double> {
    const std::string column = Calibration().at(c.profile).paper_column;
    for (const PaperValue& v : PaperValues()) {
      if (v.table == "Table 3" && v.vlm_column == column && v.corrections == c.corrections &&
          v.metric == c.metric) {
        return v.value;
      }
    }
    return std::nullopt;
  };
  auto basis = [&](const std::string& start) {
    return ClassifyFinding(Calibration(), find(start), paper).basis;
  };
  // the paper's thresholds are the paper's
  const PaperFinding& sel = find("o4-mini: internal correction filters out");
  EXPECT_DOUBLE_EQ(sel.value, 1.0);
  ASSERT_TRUE(sel.tolerance.has_value());
  // o4-mini's internal priors were chosen reading its 100 % rows
  EXPECT_EQ(basis("o4-mini: internal correction filters out"), FindingBasis::kSetFromPaper);
  // o4-mini w/o Internal below Full: listed, and a prediction (only Full is fitted)
  EXPECT_EQ(basis("o4-mini: w/o Internal (61 %) is below Full (72 %)"), FindingBasis::kPredicted);
  // Full below w/o External follows from the fitted cells and the declared bound
  EXPECT_EQ(basis("o4-mini: Full (72 %) is below w/o External (100 %)"), FindingBasis::kImplied);
}

TEST(FindingRuleTest, TheTableCountsOnlyPredictionsAsEvidence) {
  RunData run;
  const ConfigRow c = testing::AddCell(&run, "synthetic:o4-mini", CorrectionMode::kNone, "table3");
  testing::AddEpisode(&run, c, 1, "SSSSS");
  const nlohmann::json j = ToJson(BuildTables(run).findings);
  ASSERT_TRUE(j.contains("summary"));
  const auto& s = j["summary"];
  EXPECT_EQ(s["findings"].get<int>(), static_cast<int>(Findings().size()));
  EXPECT_EQ(s["predicted"]["findings"].get<int>() + s["implied_by_the_fit"]["findings"].get<int>() +
                s["set_from_the_paper"]["findings"].get<int>(),
            s["findings"].get<int>());
  EXPECT_EQ(j["rows"].size(), Findings().size());
  EXPECT_NE(j["notes"][0].get<std::string>().find("predictions, of which"), std::string::npos);
}

}  // namespace
}  // namespace replanbench::report
