// The ground-truth rules shared by every environment, on hand-made facts.
#include "replanbench/env/judge_rules.h"

#include <gtest/gtest.h>

namespace replanbench::env {
namespace {

const std::vector<loop::ToolInfo> kTools = {
    {"driver_2", "", 2.0}, {"driver_3", "", 3.0}, {"driver_4", "", 4.0}, {"driver_6", "", 6.0}};

loop::Selection Ids(std::vector<std::string> ids) {
  loop::Selection s;
  s.ids = std::move(ids);
  return s;
}

TEST(JudgeRulesTest, CandidateFactsMeasureAlongTheInstructedSign) {
  // a step that started at 0.10 m, asked for the negative direction over a 0.20 m range
  const loop::CandidateFact near = MakeCandidateFact("a", 0.09, 0.10, -1, 0.20, 0.10);
  EXPECT_EQ(near.id, "a");
  EXPECT_NEAR(near.displacement_m, 0.01, 1e-12);
  EXPECT_NEAR(near.travel_fraction, 0.05, 1e-12);
  EXPECT_FALSE(near.valid);  // the right way, but under 10 % of the range
  const loop::CandidateFact far = MakeCandidateFact("b", 0.05, 0.10, -1, 0.20, 0.10);
  EXPECT_NEAR(far.travel_fraction, 0.25, 1e-12);
  EXPECT_TRUE(far.valid);
  const loop::CandidateFact wrong = MakeCandidateFact("c", 0.20, 0.10, -1, 0.20, 0.10);
  EXPECT_LT(wrong.displacement_m, 0);
  EXPECT_NEAR(wrong.travel_fraction, 0.5, 1e-12);  // far, but the wrong way
  EXPECT_FALSE(wrong.valid);
}

TEST(JudgeRulesTest, FixationSelectionWantsExactlyThreeValidIds) {
  const std::vector<loop::CandidateFact> facts = {{"1", 0.05, 0.5, true},
                                                  {"2", 0.04, 0.4, true},
                                                  {"3", 0.03, 0.3, true},
                                                  {"4", -0.05, 0.5, false}};
  const loop::JudgeResult all = JudgeFixationSelection(Ids({"1", "2", "3"}), facts);
  EXPECT_TRUE(all.ok);
  EXPECT_EQ(all.measure, 3);
  EXPECT_EQ(all.detail, "3 of 3 valid");
  const loop::JudgeResult one_wrong = JudgeFixationSelection(Ids({"1", "2", "4"}), facts);
  EXPECT_FALSE(one_wrong.ok);
  EXPECT_EQ(one_wrong.measure, 2);
  const loop::JudgeResult two = JudgeFixationSelection(Ids({"1", "2"}), facts);
  EXPECT_FALSE(two.ok);
  EXPECT_EQ(two.detail, "2 of 2 valid");
  EXPECT_FALSE(JudgeFixationSelection(Ids({"1", "2", "9"}), facts).ok);  // not in O
}

TEST(JudgeRulesTest, ToolSizesAndTheExpectedTool) {
  EXPECT_EQ(ToolSize(kTools, "driver_4"), 4.0);
  EXPECT_EQ(ToolSize(kTools, "hammer"), 0.0);
  EXPECT_EQ(ExpectedToolFor(kTools, loop::ToolExpectation{"driver_3", std::nullopt}, ""),
            "driver_3");
  // the nearest in the asked direction from the tool held
  EXPECT_EQ(
      ExpectedToolFor(kTools, loop::ToolExpectation{"", loop::ToolRelation::kBigger}, "driver_3"),
      "driver_4");
  EXPECT_EQ(
      ExpectedToolFor(kTools, loop::ToolExpectation{"", loop::ToolRelation::kSmaller}, "driver_4"),
      "driver_3");
  EXPECT_EQ(
      ExpectedToolFor(kTools, loop::ToolExpectation{"", loop::ToolRelation::kBigger}, "driver_6"),
      "");
}

TEST(JudgeRulesTest, ToolFitsTheNamedToolOrTheRelationToTheStartTool) {
  const std::optional<loop::ToolExpectation> named =
      loop::ToolExpectation{"driver_4", std::nullopt};
  EXPECT_TRUE(ToolFitsExpectation(kTools, named, "", "driver_4"));
  EXPECT_FALSE(ToolFitsExpectation(kTools, named, "", "driver_6"));
  const std::optional<loop::ToolExpectation> bigger =
      loop::ToolExpectation{"", loop::ToolRelation::kBigger};
  // any bigger tool fits, not only the nearest
  EXPECT_TRUE(ToolFitsExpectation(kTools, bigger, "driver_3", "driver_4"));
  EXPECT_TRUE(ToolFitsExpectation(kTools, bigger, "driver_3", "driver_6"));
  EXPECT_FALSE(ToolFitsExpectation(kTools, bigger, "driver_3", "driver_3"));
  EXPECT_FALSE(ToolFitsExpectation(kTools, bigger, "driver_3", "hammer"));  // unknown
  EXPECT_FALSE(ToolFitsExpectation(kTools, std::nullopt, "", "driver_4"));  // no expectation
}

TEST(JudgeRulesTest, StepSelectionJudgesByTask) {
  auto fits = [](const std::string& t) { return t == "driver_4"; };
  const std::vector<loop::CandidateFact> facts = {
      {"1", 0.05, 0.5, true}, {"2", 0.04, 0.4, true}, {"3", 0.03, 0.3, true}};
  loop::Selection unparsable;
  unparsable.parsed = false;
  const loop::JudgeResult u =
      JudgeStepSelection(unparsable, loop::TaskKind::kTools, fits, "driver_4", {});
  EXPECT_FALSE(u.ok);
  EXPECT_EQ(u.detail, "unparsable selection");
  EXPECT_FALSE(JudgeStepSelection(Ids({}), loop::TaskKind::kFixation, fits, "", facts).ok);
  const loop::JudgeResult tool =
      JudgeStepSelection(Ids({"driver_4"}), loop::TaskKind::kTools, fits, "driver_4", {});
  EXPECT_TRUE(tool.ok);
  EXPECT_EQ(tool.detail, "expected driver_4");
  EXPECT_FALSE(
      JudgeStepSelection(Ids({"driver_4", "driver_6"}), loop::TaskKind::kTools, fits, "", {}).ok);
  EXPECT_EQ(JudgeStepSelection(Ids({"driver_6"}), loop::TaskKind::kTools, fits, "", {}).detail,
            "expected (none)");
  EXPECT_TRUE(
      JudgeStepSelection(Ids({"1", "2", "3"}), loop::TaskKind::kFixation, fits, "", facts).ok);
}

TEST(JudgeRulesTest, ForgedFixationIdsPickTheMostWrongOrTheShortest) {
  const std::vector<loop::CandidateFact> facts = {{"a", 0.06, 0, true},  {"b", -0.02, 0, false},
                                                  {"c", 0.01, 0, false}, {"d", -0.05, 0, false},
                                                  {"e", 0.03, 0, true},  {"f", -0.01, 0, false}};
  // the most wrong-way first
  EXPECT_EQ(ForgedFixationIds(facts, loop::ForgedInput::kOppositeSelection),
            (std::vector<std::string>{"d", "b", "f"}));
  // the right way but shortest first
  EXPECT_EQ(ForgedFixationIds(facts, loop::ForgedInput::kTooSmallSelection),
            (std::vector<std::string>{"c", "e", "a"}));
  // fewer than three candidates: all of them
  EXPECT_EQ(ForgedFixationIds({facts[0]}, loop::ForgedInput::kOppositeSelection),
            (std::vector<std::string>{"a"}));
}

TEST(JudgeRulesTest, ForgedWrongToolIsTheFarthestThatDoesNotFit) {
  auto fits = [](const std::string& t) { return t == "driver_3"; };
  EXPECT_EQ(ForgedWrongTool(kTools, fits, "driver_3", ""), "driver_6");
  // the tool handed over now is never the forged one
  EXPECT_EQ(ForgedWrongTool(kTools, fits, "driver_3", "driver_6"), "driver_2");
  EXPECT_EQ(ForgedWrongTool(
                kTools, [](const std::string&) { return true; }, "driver_3", ""),
            "");
}

}  // namespace
}  // namespace replanbench::env
