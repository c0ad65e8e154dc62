// Resume inputs and the replay check: which input names changed, entry hashes that ignore other
// entries, and the step comparison that decides whether a rebuilt step reproduces its record.
#include "replanbench/loop/resume.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "replanbench/common/provenance.h"

namespace replanbench::loop {
namespace {

TEST(ResumeTest, ChangedInputsNameEveryDifference) {
  const InputHashes stored = {{"scenario:a.json", "1"}, {"prompt:x", "2"}, {"profile:p", "3"}};
  EXPECT_TRUE(ChangedInputs(stored, stored).empty());
  InputHashes now = stored;
  now["scenario:a.json"] = "9";  // edited
  now.erase("prompt:x");         // gone
  now["model:cell.xml"] = "4";   // new
  EXPECT_EQ(ChangedInputs(stored, now),
            (std::vector<std::string>{"prompt:x", "scenario:a.json", "model:cell.xml"}));
}

TEST(ResumeTest, InputHashesFollowTheContent) {
  // a synthetic profile and a named configuration hash their own JSON entry
  const InputHashes o4 = VlmInputs("synthetic:o4-mini");
  ASSERT_EQ(o4.size(), 1u);
  EXPECT_EQ(o4.begin()->first, "profile:o4-mini");
  EXPECT_NE(o4.begin()->second, VlmInputs("synthetic:5.4-mini-none").begin()->second);
  EXPECT_EQ(VlmInputs("o4-mini").begin()->first, "vlm:o4-mini");
  EXPECT_EQ(PromptInputs({{"selection_fixation", "h"}}).at("prompt:selection_fixation"), "h");
  // a scenario file: its parsed content, so whitespace is no change and a value is
  const std::filesystem::path dir = std::filesystem::path(RB_BINARY_DIR) / "tests" / "loop";
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "resume_input.json";
  std::ofstream(file) << R"({"a": 1, "b": [1, 2]})";
  Scenario s;
  s.file = file.string();
  const InputHashes one = ScenarioInputs(s);
  std::ofstream(file) << "{\n  \"a\":   1,\n\t\"b\": [ 1,2 ]\n}\n";
  const InputHashes reformatted = ScenarioInputs(s);
  std::ofstream(file) << R"({"a": 2, "b": [1, 2]})";
  const InputHashes two = ScenarioInputs(s);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one, reformatted);
  EXPECT_EQ(one.begin()->first, two.begin()->first);
  EXPECT_NE(one.begin()->second, two.begin()->second);
}

TEST(ResumeTest, StepDifferenceNamesWhatTheReplayChanged) {
  store::StepRecord a;
  a.outcome = store::Outcome::kSuccess;
  a.final_selection = {"1", "2", "3"};
  a.judge_task_success = true;
  a.context_json = R"([{"kind":"instruction","text":"left"}])";
  a.attempts.resize(1);
  store::StepRecord b = a;
  EXPECT_EQ(StepDifference(a, b), "");
  b.context_json = R"([{"kind": "instruction", "text": "left"}])";  // the same JSON, spaced
  EXPECT_EQ(StepDifference(a, b), "");
  b.attempts.resize(2);
  EXPECT_EQ(StepDifference(a, b), "attempts (recorded 1, replayed 2)");
  b = a;
  b.outcome = store::Outcome::kExecutionFailure;
  EXPECT_EQ(StepDifference(a, b), "outcome (recorded Success, replayed ExecutionFailure)");
  b = a;
  b.judge_task_success = false;
  EXPECT_EQ(StepDifference(a, b), "judge (recorded 1, replayed 0)");
}

}  // namespace
}  // namespace replanbench::loop
