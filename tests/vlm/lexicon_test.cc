// The instruction lexicon: direction words under the prompt's convention, comparatives and
// sizes, and every instruction the scenario generator writes, read as its scenario expects.
#include "replanbench/vlm/lexicon.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

namespace replanbench::vlm {
namespace {

using nlohmann::json;

const char* kConvention = "- Front = -z, Back = +z, Left = +x, Right = -x, Up = +y, Down = -y";

struct Case {
  const char* text;
  int axis;
  int sign;
};

// every phrasing of scripts/gen_scenarios.py, with both arm words
TEST(LexiconTest, ReadsTheLibraryPhrasings) {
  const Case cases[] = {
      {"Move a little more to the left", 0, 1},
      {"Shift the left slightly to the left", 0, 1},
      {"Shift the right slightly to the left", 0, 1},
      {"A bit further to the left", 0, 1},
      {"Slide the grip a little to the left", 0, 1},
      {"Go a touch more to the left", 0, 1},
      {"Move the left hand left a bit", 0, 1},
      {"Move the right hand left a bit", 0, 1},
      {"Move a little more to the right", 0, -1},
      {"Shift the left slightly to the right", 0, -1},
      {"A bit further to the right", 0, -1},
      {"Slide the grip a little to the right", 0, -1},
      {"Go a touch more to the right", 0, -1},
      {"Move the left hand right a bit", 0, -1},
      {"Raise the right a bit higher", 1, 1},
      {"Raise the left a bit higher", 1, 1},
      {"A little higher, please", 1, 1},
      {"Move it up slightly", 1, 1},
      {"Lift the grip a touch", 1, 1},
      {"Go up a bit", 1, 1},
      {"Raise it a little", 1, 1},
      {"Hold it a bit higher up", 1, 1},
      {"Slide your hand up a little", 1, 1},
      {"A touch lower", 1, -1},
      {"Lower the right a little", 1, -1},
      {"Lower the left a little", 1, -1},
      {"Move it down a bit", 1, -1},
      {"Bring the grip down slightly", 1, -1},
      {"A little lower, please", 1, -1},
      {"Bring the right hand down a bit", 1, -1},
      {"Hold it a bit further down", 1, -1},
      {"Slide your hand down a little", 1, -1},
  };
  for (const Case& c : cases) {
    const ReadDirection d = ReadInstructionDirection(c.text, kConvention);
    EXPECT_EQ(d.axis, c.axis) << c.text;
    EXPECT_EQ(d.sign, c.sign) << c.text;
  }
  EXPECT_EQ(ReadInstructionDirection("Task Done", kConvention).axis, -1);
}

TEST(LexiconTest, FollowsTheConventionOfThePrompt) {
  const ReadDirection d = ReadInstructionDirection("Move to the left", "Left = -x, Right = +x");
  EXPECT_EQ(d.axis, 0);
  EXPECT_EQ(d.sign, -1);
  EXPECT_EQ(ReadInstructionDirection("Move to the left", "no convention").axis, -1);
}

TEST(LexiconTest, ComparativesAndSizes) {
  EXPECT_EQ(ReadComparative("Take a bigger one"), 1);
  EXPECT_EQ(ReadComparative("That one is too small, a bigger one please"), 1);
  EXPECT_EQ(ReadComparative("I need a LARGER bit"), 1);
  EXPECT_EQ(ReadComparative("a thicker one"), 1);
  EXPECT_EQ(ReadComparative("Take a smaller one"), -1);
  EXPECT_EQ(ReadComparative("That one is too big, a smaller one please"), -1);
  EXPECT_EQ(ReadComparative("a thinner one"), -1);
  EXPECT_EQ(ReadComparative("that is too large"), -1);
  EXPECT_EQ(ReadComparative("Take the 3 mm hex driver"), 0);
  EXPECT_EQ(ReadComparative("bigger, no, smaller"), 0);  // a tie reads as neither
  EXPECT_EQ(ReadSizeMm("electric screwdriver with a 2.5 mm hex bit (for M3 socket screws)"), 2.5);
  EXPECT_EQ(ReadSizeMm("Take the 4mm hex driver"), 4.0);
  EXPECT_FALSE(ReadSizeMm("Take a bigger one").has_value());
}

// the size a tool name stands for: driver_2_5 -> 2.5 mm
double SizeOfTool(std::string name) {
  name = name.substr(name.find('_') + 1);
  for (char& c : name) c = c == '_' ? '.' : c;
  return std::stod(name);
}

// checks one instruction against what its scenario step expects of it
void ExpectUnderstood(const std::string& instruction, const json& expect,
                      const std::string& where) {
  if (expect.contains("axis")) {
    const ReadDirection d = ReadInstructionDirection(instruction, kConvention);
    EXPECT_EQ(d.axis, expect["axis"].get<std::string>()[0] - 'x') << where << ": " << instruction;
    EXPECT_EQ(d.sign, expect["sign"].get<int>()) << where << ": " << instruction;
  } else if (expect.contains("tool")) {
    EXPECT_EQ(ReadSizeMm(instruction), SizeOfTool(expect["tool"])) << where << ": " << instruction;
    EXPECT_EQ(ReadComparative(instruction), 0) << where << ": " << instruction;
  } else if (expect.contains("relation")) {
    EXPECT_EQ(ReadComparative(instruction), expect["relation"] == "bigger" ? 1 : -1)
        << where << ": " << instruction;
    EXPECT_FALSE(ReadSizeMm(instruction).has_value()) << where << ": " << instruction;
  } else if (expect.contains("requirement")) {
    // grip: each parameter's direction (any: not named) and the size
    const GripIntent g = ReadGripIntent(instruction);
    auto sign = [](const json& d) { return d == "increase" ? 1 : d == "decrease" ? -1 : 0; };
    EXPECT_EQ(g.width, sign(expect["width"])) << where << ": " << instruction;
    EXPECT_EQ(g.force, sign(expect["force"])) << where << ": " << instruction;
    EXPECT_EQ(g.slight, expect["size"] == "slight") << where << ": " << instruction;
  } else {
    ADD_FAILURE() << where
                  << ": a step expectation the lexicon test does not know: " << expect.dump();
  }
}

TEST(LexiconTest, EveryScenarioInstructionIsUnderstood) {
  int steps = 0;
  const auto root = std::filesystem::path(RB_SOURCE_DIR) / "scenarios";
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (entry.path().extension() != ".json") continue;
    const json s = json::parse(std::ifstream(entry.path()));
    for (const json& step : s.at("steps")) {
      if (!step.contains("expect")) continue;  // "Task Done"
      ExpectUnderstood(step["instruction"], step["expect"], entry.path().string());
      ++steps;
    }
  }
  EXPECT_GT(steps, 100);
}

// every phrase of the generator's lists, as it fills them in (both arms, every tool size)
TEST(LexiconTest, EveryGeneratorPhraseIsUnderstood) {
  const std::string cmd =
      "python3 -c \"import sys, json; sys.path.insert(0, '" + std::string(RB_SOURCE_DIR) +
      "/scripts'); import gen_scenarios as g; out = []\n"
      "for d, phrases in g.PHRASES.items():\n"
      "  axis, sign = g.DIRECTIONS[d]\n"
      "  out += [[p.format(arm=a), {'axis': axis, 'sign': sign}] for p in phrases"
      " for a in ('left', 'right')]\n"
      "out += [[p.format(size=g.TOOL_WORDS[t]), {'tool': t}] for p in g.TOOL_INITIAL"
      " for t in g.TOOLS]\n"
      "out += [[p, {'relation': 'bigger'}] for p in g.TOOL_BIGGER]\n"
      "out += [[p, {'relation': 'smaller'}] for p in g.TOOL_SMALLER]\n"
      "for (d, size), phrases in g.GRIP_PHRASES.items():\n"
      "  force = 'increase' if d == 'firmer' else 'decrease'\n"
      "  out += [[p, {'width': 'any', 'force': force, 'size': size, 'requirement': {}}]"
      " for p in phrases]\n"
      "print(json.dumps(out))\"";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe.get())) text.append(buf, n);
  const json phrases = json::parse(text, nullptr, false);
  ASSERT_TRUE(phrases.is_array()) << cmd << "\n" << text;
  for (const json& p : phrases) ExpectUnderstood(p[0], p[1], "scripts/gen_scenarios.py");
  EXPECT_GT(phrases.size(), 60u);
}

}  // namespace
}  // namespace replanbench::vlm
