#include "replanbench/loop/context.h"

#include <gtest/gtest.h>

namespace replanbench::loop {
namespace {

TEST(ReasoningContextTest, KeepsEntriesInOrderWithTheirStep) {
  ReasoningContext c;
  c.AddInstruction("Move a little more to the left");
  c.AddTarget("4, 7, 9");
  c.AddSuccess();
  c.AddInstruction("A touch lower");
  c.AddLogicFeedback("Grasp 2 is higher than the current grasp.");
  ASSERT_EQ(c.entries().size(), 5u);
  EXPECT_EQ(c.entries()[0].step, 0);
  EXPECT_EQ(c.entries()[3].step, 1);
  EXPECT_EQ(c.entries()[4].kind, EntryKind::kLogicFeedback);
  EXPECT_EQ(c.step(), 1);
  EXPECT_EQ(c.current_instruction(), "A touch lower");
}

TEST(ReasoningContextTest, ViewSplitsHistoryAndFeedbackAroundTheInstruction) {
  ReasoningContext c;
  EXPECT_EQ(c.View().instruction, "");
  c.AddInstruction("Move a little more to the left");
  c.AddTarget("4, 7, 9");
  c.AddSuccess();
  c.AddInstruction("A touch lower");
  PromptView v = c.View();
  EXPECT_EQ(v.instruction, "A touch lower");
  EXPECT_EQ(v.history, (std::vector<std::string>{"Instruction: Move a little more to the left",
                                                 "Selected Action Target: 4, 7, 9", "Success"}));
  EXPECT_TRUE(v.feedback.empty());
  c.AddTarget("1, 2, 3");
  c.AddPhysicalFeedback("The gripper did not move.");
  v = c.View();
  EXPECT_EQ(v.feedback,
            (std::vector<std::string>{"Selected Action Target: 1, 2, 3",
                                      "External correction feedback: The gripper did not move."}));
  // every entry is in exactly one part of the view
  std::vector<std::string> all = v.history;
  all.push_back("Instruction: A touch lower");
  all.insert(all.end(), v.feedback.begin(), v.feedback.end());
  EXPECT_EQ(c.Lines(0, c.entries().size()), all);
}

}  // namespace
}  // namespace replanbench::loop
