#include "replanbench/vlm/perfect_model.h"

#include <gtest/gtest.h>

#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"
#include "test_util.h"

namespace replanbench::vlm {
namespace {

// candidates 1 cm apart along x; the current grasp at 0.12; range 0.14 (0.05..0.19)
Request FixationRequest(const std::string& instruction) {
  PromptInputs in = testing::FixationInputs();
  in.instruction = instruction;
  return PromptSet::Load().Render("selection_fixation", Role::kSelectFixation, in);
}

TEST(PerfectModelTest, PicksTheSmallestAdequateMoves) {
  // range 0.14 m: at least 14 mm, so +20, +30, +40 mm (ids 9, 10, 11) for "left" (+x)
  PerfectChoice c = PerfectSelection(FixationRequest("Move a little more to the left"));
  EXPECT_TRUE(c.solved) << c.reason;
  EXPECT_EQ(c.ids, (std::vector<std::string>{"9", "10", "11"})) << c.reason;
  c = PerfectSelection(FixationRequest("Shift the left slightly to the right"));
  EXPECT_EQ(c.ids, (std::vector<std::string>{"5", "4", "3"})) << c.reason;
}

TEST(PerfectModelTest, AnswersThroughTheWireFormatAndParser) {
  auto client = MakeClient(ParseVlmSpec("oracle"));
  EXPECT_EQ(client->config().provider, Provider::kOracle);
  Request r = FixationRequest("A bit further to the left");
  const Response resp = client->Call(r);
  ASSERT_TRUE(resp.ok()) << resp.error << " " << resp.raw_text;
  EXPECT_EQ(resp.answer.ids, (std::vector<std::string>{"9", "10", "11"}));
  EXPECT_TRUE(resp.latency_modelled);
  EXPECT_EQ(resp.model, "oracle");
}

TEST(PerfectModelTest, SelectorNeverReadsTheOracle) {
  Request r = FixationRequest("Move a little more to the left");
  const PerfectChoice plain = PerfectSelection(r);
  Oracle lie;
  for (int i = 0; i < 15; ++i) lie.candidates.push_back({std::to_string(i), -1.0, 1.0, i < 3});
  lie.expected_tool = "hex_6mm";
  r.oracle = lie;
  r.allowed_ids = {"0", "1", "2"};
  EXPECT_EQ(PerfectSelection(r).ids, plain.ids);

  PromptInputs in = testing::ToolInputs();
  in.instruction = "I need the 2.5 mm hex driver";
  Request t = PromptSet::Load().Render("selection_tools", Role::kSelectTools, in);
  t.oracle = lie;
  EXPECT_EQ(PerfectSelection(t).ids, (std::vector<std::string>{"hex_2.5mm"}));
}

TEST(PerfectModelTest, SolvesToolSizesAndComparatives) {
  const PromptSet prompts = PromptSet::Load();
  PromptInputs in = testing::ToolInputs();
  auto pick = [&](const std::string& instruction, const std::string& held) {
    in.instruction = instruction;
    in.current_tool = held;
    return PerfectSelection(prompts.Render("selection_tools", Role::kSelectTools, in)).ids;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(pick("Take the 4 mm hex driver", ""), V{"hex_4mm"});
  EXPECT_EQ(pick("Pass me the driver with the 2 mm bit", ""), V{"hex_2mm"});
  EXPECT_EQ(pick("Take a bigger one", "hex_3mm"), V{"hex_4mm"});
  EXPECT_EQ(pick("That one is too small, a bigger one please", "hex_2.5mm"), V{"hex_3mm"});
  EXPECT_EQ(pick("That one is too big, a smaller one please", "hex_2.5mm"), V{"hex_2mm"});
  EXPECT_EQ(pick("I need a larger bit", "hex_5mm"), V{"hex_6mm"});
  EXPECT_EQ(pick("I need a smaller bit", "hex_4mm"), V{"hex_3mm"});
}

TEST(PerfectModelTest, CheckersAreGroundTruthVerifiers) {
  auto client = MakeClient(ParseVlmSpec("oracle"));
  PromptInputs in = testing::FixationInputs();
  in.proposal.ids = {"1", "2", "3"};
  Request internal = PromptSet::Load().Render("internal_fixation", Role::kInternal, in);
  Response r = client->Call(internal);  // no ground truth: cannot verify
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.answer.verdict, Verdict::kNo);
  for (bool truth : {true, false}) {
    Oracle o;
    o.proposal_consistent = truth;
    o.execution_succeeded = !truth;
    internal.oracle = o;
    EXPECT_EQ(client->Call(internal).answer.verdict, truth ? Verdict::kYes : Verdict::kNo);
    PromptInputs ex;
    ex.instruction = in.instruction;
    ex.before_image = testing::TestImage(1);
    ex.after_image = testing::TestImage(2);
    Request external = PromptSet::Load().Render("external", Role::kExternal, ex);
    external.oracle = o;
    EXPECT_EQ(client->Call(external).answer.verdict, truth ? Verdict::kNo : Verdict::kYes);
  }
}

}  // namespace
}  // namespace replanbench::vlm
