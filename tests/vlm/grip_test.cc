// The grip task in the vlm layer: the answer schema, the strict parser and its range checks (out
// of range, a missing field, a width the piece does not fit in are failures with a reason), the
// prompt (current setting and ranges), the lexicon, the oracle and the synthetic models.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "replanbench/vlm/answer.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/lexicon.h"
#include "replanbench/vlm/perfect_model.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

const GripLimits kLimits{45.0, 140.0, 10.0, 100.0, 40.0};

ParseResult Parse(const std::string& text) {
  return ParseAnswer(Role::kSelectGrip, text, "stop", {}, &kLimits);
}

TEST(GripAnswerTest, ParsesAStrictAnswer) {
  const ParseResult r = Parse(R"({"width_mm": 85, "force_n": 40.04, "reason": "firmer"})");
  ASSERT_EQ(r.outcome, Outcome::kOk) << r.error;
  ASSERT_TRUE(r.answer.grip.has_value());
  EXPECT_EQ(*r.answer.grip, (GripSetting{85.0, 40.0}));
  EXPECT_EQ(r.answer.reason, "firmer");
  EXPECT_EQ(GripId(*r.answer.grip), "width=85.0mm,force=40.0N");
  EXPECT_EQ(ParseGripId("width=85.0mm,force=40.0N"), (GripSetting{85.0, 40.0}));
  EXPECT_FALSE(ParseGripId("width=85mm,force=40N").has_value());
  // the plain-text form
  const ParseResult p = Parse("New width: 85 mm\nNew force: 40 N\nReason: 'firmer'");
  ASSERT_EQ(p.outcome, Outcome::kOk) << p.error;
  EXPECT_EQ(*p.answer.grip, (GripSetting{85.0, 40.0}));
}

TEST(GripAnswerTest, BadAnswersFailWithAReason) {
  ParseResult r = Parse(R"({"width_mm": 85, "reason": "x"})");
  EXPECT_EQ(r.outcome, Outcome::kSchemaError);
  EXPECT_NE(r.error.find("force_n"), std::string::npos) << r.error;
  r = Parse(R"({"width_mm": "85", "force_n": 40, "reason": "x"})");
  EXPECT_EQ(r.outcome, Outcome::kSchemaError);
  EXPECT_NE(r.error.find("must be a number"), std::string::npos) << r.error;
  r = Parse(R"({"width_mm": 85, "force_n": 40, "reason": "x", "speed": 1})");
  EXPECT_EQ(r.outcome, Outcome::kSchemaError);
  r = Parse(R"({"width_mm": 85, "force_n": 150, "reason": "x"})");
  EXPECT_EQ(r.outcome, Outcome::kInvalidIds);
  EXPECT_NE(r.error.find("force 150.0 N is outside"), std::string::npos) << r.error;
  r = Parse(R"({"width_mm": 160, "force_n": 40, "reason": "x"})");
  EXPECT_EQ(r.outcome, Outcome::kInvalidIds);
  EXPECT_NE(r.error.find("above the gripper's range"), std::string::npos) << r.error;
  r = Parse(R"({"width_mm": 30, "force_n": 40, "reason": "x"})");
  EXPECT_EQ(r.outcome, Outcome::kInvalidIds);
  EXPECT_NE(r.error.find("does not fit"), std::string::npos) << r.error;
  EXPECT_TRUE(r.answer.grip == std::nullopt);  // no answer is invented
  // without limits the values are read but not checked (the loop's format check names them)
  EXPECT_EQ(
      ParseAnswer(Role::kSelectGrip, R"({"width_mm": 30, "force_n": 40, "reason": ""})", "stop", {})
          .outcome,
      Outcome::kOk);
}

TEST(GripAnswerTest, SchemaNamesEveryField) {
  const nlohmann::json s = nlohmann::json::parse(AnswerSchema(Role::kSelectGrip));
  EXPECT_EQ(s.at("required"), (nlohmann::json{"width_mm", "force_n", "reason"}));
  EXPECT_FALSE(s.at("additionalProperties").get<bool>());
  EXPECT_STREQ(AnswerSchemaName(Role::kSelectGrip), "grip_selection");
}

TEST(GripLexiconTest, ReadsDirectionAndSize) {
  EXPECT_EQ(ReadGripIntent("Hold it more firmly").force, 1);
  EXPECT_FALSE(ReadGripIntent("Hold it more firmly").slight);
  EXPECT_EQ(ReadGripIntent("Loosen it a little").force, -1);
  EXPECT_TRUE(ReadGripIntent("Loosen it a little").slight);
  EXPECT_EQ(ReadGripIntent("Hold it lightly so I can slide it").force, -1);
  EXPECT_EQ(ReadGripIntent("Grip it as hard as you can without crushing it").force, 1);
  EXPECT_TRUE(ReadGripIntent("Tighten it slightly").slight);
  EXPECT_EQ(ReadGripIntent("Open a bit wider and hold it gently").width, 1);
  const GripSetting s = SolveGrip(ReadGripIntent("Hold it more firmly"), {70, 30}, kLimits);
  EXPECT_EQ(s, (GripSetting{70.0, 70.5}));  // + 45 % of 90 N
}

Request GripRequest(const std::string& instruction) {
  PromptInputs in;
  in.instruction = instruction;
  in.current_grip = GripSetting{70.0, 30.0};
  in.grip_limits = kLimits;
  in.current_image = testing::TestImage(1);
  return PromptSet::Load().Render("selection_grip", Role::kSelectGrip, in);
}

TEST(GripPromptTest, StatesTheCurrentSettingAndTheRanges) {
  const Request r = GripRequest("Loosen it a little");
  EXPECT_NE(r.system_prompt.find("Opening width: 45.0 to 140.0 mm (the piece is 40.0 mm wide"),
            std::string::npos)
      << r.system_prompt;
  EXPECT_NE(r.system_prompt.find("Grasping force: 10.0 to 100.0 N"), std::string::npos);
  std::string user;
  for (const ContentPart& p : r.user_content) user += p.text;
  EXPECT_NE(user.find("- Current object: width 70.0 mm, force 30.0 N"), std::string::npos) << user;
  EXPECT_EQ(r.schema_name, "grip_selection");
  ASSERT_TRUE(r.grip_limits.has_value());
  EXPECT_EQ(r.template_name, "selection_grip");
  EXPECT_EQ(PromptSet::NameFor(Role::kInternal, "grip"), "internal_grip");
  EXPECT_EQ(PromptSet::Load().hashes().count("internal_grip"), 1u);
}

TEST(GripOracleTest, SolvesFromThePromptThroughTheParser) {
  auto client = MakeClient(ParseVlmSpec("oracle"));
  Response resp = client->Call(GripRequest("Loosen it a little"));
  ASSERT_TRUE(resp.ok()) << resp.error << " " << resp.raw_text;
  EXPECT_EQ(*resp.answer.grip, (GripSetting{70.0, 19.2}));  // - 12 % of 90 N
  resp = client->Call(GripRequest("Hold it more firmly"));
  ASSERT_TRUE(resp.ok()) << resp.error;
  EXPECT_EQ(*resp.answer.grip, (GripSetting{70.0, 70.5}));
}

TEST(GripSyntheticTest, AnswersInTheWireFormatAndSometimesWrong) {
  auto client = MakeClient(ParseVlmSpec("synthetic:5.4-mini-none"));
  int ok = 0, right = 0, n = 200;
  for (int i = 0; i < n; ++i) {
    Request r = GripRequest("Hold it more firmly");
    r.sample_seed = 1000 + i;
    const Response resp = client->Call(r);
    if (!resp.ok()) continue;
    ++ok;
    right += *resp.answer.grip == GripSetting{70.0, 70.5};
  }
  EXPECT_GT(ok, n / 2);
  EXPECT_GT(right, ok / 2);
  EXPECT_LT(right, ok);  // the profile's error rates carry over
}

}  // namespace
}  // namespace replanbench::vlm
