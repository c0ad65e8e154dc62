#include "replanbench/loop/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include "replanbench/common/json_strict.h"

namespace replanbench::loop {
namespace {

const char* kValid = R"({
  "schema": "replanbench.scenario/1",
  "id": "case_1",
  "task": "fixation",
  "start_keyframe": "fixation",
  "arm": "left",
  "seed": 7,
  "steps": [
    {"instruction": "Move a little more to the left",
     "expect": {"axis": "x", "sign": 1, "min_fraction": 0.1}},
    {"instruction": "Task Done"}
  ],
  "perturbations": {"lighting": 0.6,
                    "occluders": [{"name": "box", "pos": [0.3, 0, 0.1],
                                   "half_size": [0.05, 0.05, 0.05]}],
                    "faults": [{"step": 0, "kind": "missed_pick"}]}
})";

nlohmann::json Valid() { return ParseJson(kValid, "mem"); }

// the error message of parsing `j`, "" when it parses
std::string ErrorOf(const nlohmann::json& j) {
  try {
    ParseScenario(j, "case.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioTest, ParsesAValidScenario) {
  const Scenario s = ParseScenario(Valid(), "case.json");
  EXPECT_EQ(s.id, "case_1");
  EXPECT_EQ(s.task, TaskKind::kFixation);
  EXPECT_EQ(s.arm, Arm::kLeft);
  EXPECT_EQ(s.seed, 7u);
  ASSERT_EQ(s.steps.size(), 2u);
  EXPECT_TRUE(s.steps[1].task_done);
  EXPECT_EQ(s.JudgedSteps(), 1);
  ASSERT_TRUE(s.steps[0].displacement.has_value());
  EXPECT_EQ(s.steps[0].displacement->axis, 0);
  EXPECT_EQ(s.steps[0].displacement->sign, 1);
  EXPECT_DOUBLE_EQ(s.perturbations.lighting, 0.6);
  ASSERT_EQ(s.perturbations.occluders.size(), 1u);
  EXPECT_DOUBLE_EQ(s.perturbations.occluders[0].half_size[2], 0.05);
  ASSERT_EQ(s.perturbations.faults.size(), 1u);
  EXPECT_EQ(s.perturbations.faults[0].kind, FaultKind::kMissedPick);
  EXPECT_EQ(s.perturbations.faults[0].attempt, 0);
}

TEST(ScenarioTest, MissingKey) {
  auto j = Valid();
  j.erase("arm");
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.arm: expected a required key, found nothing (the key is missing)");
  j = Valid();
  j["steps"][0].erase("expect");
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[0].expect: expected a required key, found "
            "nothing (the key is missing)");
}

TEST(ScenarioTest, UnknownKey) {
  auto j = Valid();
  j["steps"][0]["expect"]["direction"] = "left";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[0].expect.direction: unknown key \"direction\" "
            "(check its spelling against the documented schema)");
  j = Valid();
  j["perturbation"] = nlohmann::json::object();
  EXPECT_NE(ErrorOf(j).find("at $.perturbation: unknown key"), std::string::npos);
}

TEST(ScenarioTest, WrongTypes) {
  auto j = Valid();
  j["seed"] = "seven";
  EXPECT_EQ(ErrorOf(j), "case.json: at $.seed: expected an integer, found a string \"seven\"");
  j = Valid();
  j["steps"] = "left";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps: expected an array of objects, found a string \"left\"");
  j = Valid();
  j["perturbations"]["occluders"][0]["pos"] = {0.1, 0.2};
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.perturbations.occluders[0].pos: expected an array of 3 "
            "numbers, found an array of 2");
  j = Valid();
  j["steps"][0]["expect"]["sign"] = 0;
  EXPECT_EQ(ErrorOf(j), "case.json: at $.steps[0].expect.sign: expected 1 or -1, found 0");
}

// the grip slides along the held piece only: left arm left/right (x), right arm up/down (y)
TEST(ScenarioTest, AxisMustFollowTheArmsHeldPiece) {
  auto j = Valid();
  j["steps"][0]["expect"]["axis"] = "y";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[0].expect.axis: expected \"x\" for the left arm (it holds "
            "extrusion_300 lying along x_I (left/right)), found \"y\"");
  j = Valid();
  j["arm"] = "right";  // a right-arm scenario with a left/right step
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[0].expect.axis: expected \"y\" for the right arm (it holds "
            "extrusion_200 standing along y_I (up/down)), found \"x\"");
  j["steps"][0]["expect"]["axis"] = "y";
  EXPECT_EQ(ErrorOf(j), "");
  for (const char* arm : {"left", "right"}) {
    j = Valid();
    j["arm"] = arm;
    j["steps"][0]["expect"]["axis"] = "z";  // front/back: no travel on either piece
    EXPECT_NE(ErrorOf(j).find("$.steps[0].expect.axis"), std::string::npos) << arm;
  }
  // the error names the later step that is wrong, and a vocabulary without the rule accepts it
  j = Valid();
  j["steps"] = nlohmann::json::array(
      {{{"instruction", "Left"}, {"expect", {{"axis", "x"}, {"sign", 1}, {"min_fraction", 0.1}}}},
       {{"instruction", "Up"}, {"expect", {{"axis", "y"}, {"sign", 1}, {"min_fraction", 0.1}}}}});
  j.erase("perturbations");
  EXPECT_NE(ErrorOf(j).find("case.json: at $.steps[1].expect.axis"), std::string::npos);
  ScenarioVocabulary any = DefaultVocabulary();
  any.fixation_axis = {-1, -1};
  EXPECT_NO_THROW(ParseScenario(j, "case.json", any));
}

TEST(ScenarioTest, ForgedInputNamesRoundTrip) {
  for (ForgedInput f :
       {ForgedInput::kOppositeSelection, ForgedInput::kTooSmallSelection, ForgedInput::kWrongTool,
        ForgedInput::kNoExecution, ForgedInput::kOppositeExecution}) {
    EXPECT_EQ(ParseForgedInput(ForgedInputName(f)), f) << ForgedInputName(f);
  }
  EXPECT_EQ(ParseForgedInput("opposite"), std::nullopt);
}

TEST(ScenarioTest, UnknownArmTaskAxisFault) {
  auto j = Valid();
  j["arm"] = "middle";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.arm: expected one of \"left\", \"right\", found \"middle\"");
  j = Valid();
  j["task"] = "welding";
  EXPECT_NE(ErrorOf(j).find("at $.task: expected one of \"fixation\", \"tools\""),
            std::string::npos);
  j = Valid();
  j["steps"][0]["expect"]["axis"] = "w";
  EXPECT_NE(ErrorOf(j).find("$.steps[0].expect.axis"), std::string::npos);
  j = Valid();
  j["perturbations"]["faults"][0]["kind"] = "explode";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.perturbations.faults[0].kind: expected a fault kind, "
            "one of \"grasp_slip\", \"missed_pick\", \"blocked_motion\", "
            "\"wrong_candidate\", found \"explode\"");
  j = Valid();
  j["perturbations"]["faults"][0]["step"] = 1;
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.perturbations.faults[0].step: expected a step index in "
            "[0, 1), found 1");
}

nlohmann::json ValidTools() {
  auto j = Valid();
  j["task"] = "tools";
  j["start_keyframe"] = "tools";
  j["steps"] = nlohmann::json::parse(R"([
    {"instruction": "Take the 4 mm hex driver", "expect": {"tool": "driver_4"}},
    {"instruction": "Take a bigger one", "expect": {"relation": "bigger"}}])");
  j.erase("perturbations");
  return j;
}

TEST(ScenarioTest, ToolsAndUnknownTool) {
  const Scenario s = ParseScenario(ValidTools(), "case.json");
  EXPECT_EQ(s.steps[0].tool->tool, "driver_4");
  EXPECT_EQ(s.steps[1].tool->relation, ToolRelation::kBigger);
  auto j = ValidTools();
  j["steps"][0]["expect"]["tool"] = "driver_7";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[0].expect.tool: expected a tool of the cell, one "
            "of \"driver_2\", \"driver_2_5\", \"driver_3\", \"driver_4\", \"driver_5\", "
            "\"driver_6\", found \"driver_7\"");
  j = ValidTools();
  j["steps"][0]["expect"] = {{"relation", "bigger"}};
  EXPECT_NE(ErrorOf(j).find("$.steps[0].expect.relation: expected a named \"tool\" on the first"),
            std::string::npos);
  j = ValidTools();
  j["steps"][1]["expect"]["tool"] = "driver_5";
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[1].expect: expected exactly one of \"tool\" and "
            "\"relation\", found both");
}

TEST(ScenarioTest, StructuralRules) {
  auto j = Valid();
  j["steps"].push_back({{"instruction", "Move right"},
                        {"expect", {{"axis", "x"}, {"sign", -1}, {"min_fraction", 0.1}}}});
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.steps[2]: expected no step after \"Task Done\" (it "
            "would never run), found a step");
  j = Valid();
  j["schema"] = "replanbench.scenario/0";
  EXPECT_NE(ErrorOf(j).find("at $.schema: expected \"replanbench.scenario/1\""), std::string::npos);
  j = Valid();
  j["id"] = "Has Space";
  EXPECT_NE(ErrorOf(j).find("at $.id"), std::string::npos);
  j = Valid();
  j["adversarial"] = {{"check", "internal"}, {"inject", "wrong_tool"}};
  EXPECT_NE(ErrorOf(j).find("at $.adversarial.inject: expected an injection for a internal "
                            "fixation case"),
            std::string::npos);
  j = Valid();
  j["steps"][0]["expect"]["min_fraction"] = 1.5;
  EXPECT_NE(ErrorOf(j).find("expected a number in (0, 1]"), std::string::npos);
}

TEST(ScenarioTest, KeyframesCheckedWhenTheVocabularyNamesThem) {
  ScenarioVocabulary v = DefaultVocabulary();
  v.keyframes = {"home"};
  try {
    ParseScenario(Valid(), "case.json", v);
    FAIL() << "accepted an unknown keyframe";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "case.json: at $.start_keyframe: expected a keyframe of the cell, one "
                 "of \"home\", found \"fixation\"");
  }
}

TEST(ScenarioTest, MissingPathAndDuplicateIds) {
  const std::filesystem::path dir =
      std::filesystem::path(RB_BINARY_DIR) / "tests" / "loop" / "dup_scenarios";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* name : {"a.json", "b.json"}) {
    std::ofstream(dir / name) << kValid;
  }
  try {
    LoadScenarios(dir);
    FAIL() << "accepted duplicate ids";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.json: at $.id: expected an id unique in the "
                                         "scenario set, found \"case_1\" (also in"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(LoadScenarios(dir / "nothing_here"), InputError);
}

// a symlink loop is bad input (an InputError naming the path), as a file and inside a folder
TEST(ScenarioTest, SymlinkLoopIsAnInputError) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(RB_BINARY_DIR) / "tests" / "loop" / "loop_scenarios";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "a.json") << kValid;
  fs::create_symlink("b.json", dir / "c.json");
  fs::create_symlink("c.json", dir / "b.json");
  for (const fs::path& p : {dir / "b.json", dir}) {
    try {
      LoadScenarios(p);
      ADD_FAILURE() << "accepted " << p;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("cannot read the scenario path"), std::string::npos) << what;
      EXPECT_NE(what.find(".json"), std::string::npos) << what;
    }
  }
  fs::remove_all(dir);
}

// The committed library: the counts and coverage it promises.
TEST(ScenarioLibraryTest, Table1) {
  const auto all = LoadScenarios(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / "table1");
  int fixation = 0, tools = 0;
  std::set<int> signs;
  for (const Scenario& s : all) {
    EXPECT_FALSE(s.adversarial.has_value());
    if (s.task == TaskKind::kFixation) {
      ++fixation;
      EXPECT_EQ(s.JudgedSteps(), 1);
      // along the held piece: left arm left/right (x_I), right arm up/down (y_I)
      EXPECT_EQ(s.steps[0].displacement->axis, s.arm == Arm::kLeft ? 0 : 1) << s.id;
      signs.insert(s.steps[0].displacement->sign);
    } else {
      ++tools;
      ASSERT_EQ(s.JudgedSteps(), 2);
      EXPECT_FALSE(s.steps[0].tool->tool.empty());
      EXPECT_TRUE(s.steps[1].tool->relation.has_value());
    }
    EXPECT_TRUE(s.steps.back().task_done);
  }
  EXPECT_EQ(fixation, 20);
  EXPECT_EQ(tools, 10);
  EXPECT_EQ(signs.size(), 2u);  // both signs on each axis: 5 trials per arm and direction
}

TEST(ScenarioLibraryTest, Table3) {
  const auto all = LoadScenarios(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / "table3");
  ASSERT_EQ(all.size(), 20u);
  std::set<std::string> arms, phrasings;
  std::set<std::pair<int, int>> directions;
  int steps = 0;
  for (const Scenario& s : all) {
    arms.insert(ArmName(s.arm));
    EXPECT_EQ(s.JudgedSteps(), 5);
    for (const ScenarioStep& st : s.steps) {
      if (st.task_done) continue;
      ++steps;
      directions.insert({st.displacement->axis, st.displacement->sign});
      EXPECT_EQ(st.displacement->axis, s.arm == Arm::kLeft ? 0 : 1) << s.id;
      phrasings.insert(st.instruction);
    }
  }
  EXPECT_EQ(steps, 100);
  EXPECT_EQ(arms.size(), 2u);
  EXPECT_EQ(directions.size(), 4u);
  EXPECT_GE(phrasings.size(), 15u);
}

TEST(ScenarioLibraryTest, Adversarial) {
  const auto all =
      LoadScenarios(std::filesystem::path(RB_SOURCE_DIR) / "scenarios" / "adversarial");
  int internal = 0, external = 0;
  for (const Scenario& s : all) {
    ASSERT_TRUE(s.adversarial.has_value());
    (s.adversarial->check == Adversarial::Check::kInternal ? internal : external)++;
  }
  EXPECT_EQ(internal, 10);
  EXPECT_EQ(external, 10);
}

}  // namespace
}  // namespace replanbench::loop

namespace replanbench::loop {
namespace {

// the visual factors: lighting as an object, occlusion, camera, contrast; nominal by default,
// written back for provenance, and out-of-range values refused at their path
TEST(ScenarioTest, ParsesVisualFactors) {
  EXPECT_TRUE(ParseScenario(Valid(), "case.json").perturbations.visual.Nominal());
  nlohmann::json j = Valid();
  j["perturbations"] = nlohmann::json::parse(R"({
      "lighting": {"intensity": 0.5, "azimuth_deg": 30, "elevation_deg": -10, "temperature_k": 3000},
      "occlusion": {"fraction": 0.4},
      "camera": {"offset_m": [0, 0.05, 0], "rotation_deg": [5, 0, 0]},
      "contrast": {"tool_stand_rgba": [0.95, 0.95, 0.93, 1]}})");
  const Scenario s = ParseScenario(j, "case.json");
  const VisualFactors& v = s.perturbations.visual;
  EXPECT_DOUBLE_EQ(s.perturbations.lighting, 0.5);
  EXPECT_DOUBLE_EQ(v.light_azimuth_deg, 30);
  EXPECT_DOUBLE_EQ(v.light_elevation_deg, -10);
  EXPECT_DOUBLE_EQ(v.light_temperature_k, 3000);
  EXPECT_EQ(v.occlusion, 0.4);
  EXPECT_DOUBLE_EQ(v.camera_offset_m[1], 0.05);
  EXPECT_DOUBLE_EQ(v.camera_rotation_deg[0], 5);
  ASSERT_TRUE(v.tool_stand_rgba.has_value());
  EXPECT_FALSE(v.background_rgba.has_value());
  EXPECT_FALSE(v.Nominal());
  // written back as the schema writes it, nominal values left out
  const nlohmann::json back = VisualFactorsJson(s.perturbations);
  EXPECT_EQ(back["occlusion"]["fraction"], 0.4);
  EXPECT_EQ(back["lighting"]["temperature_k"], 3000);
  EXPECT_FALSE(back["camera"].contains("offset_m") && back["camera"]["offset_m"][0] != 0);
  EXPECT_TRUE(VisualFactorsJson(ParseScenario(Valid(), "case.json").perturbations)
                  .contains("lighting"));  // the file's light scale 0.6
  j["perturbations"]["occlusion"]["fraction"] = 1.0;
  EXPECT_EQ(ErrorOf(j),
            "case.json: at $.perturbations.occlusion.fraction: expected a number in (0, 1), "
            "found a number 1.0");
  j["perturbations"]["occlusion"]["fraction"] = 0.4;
  j["perturbations"]["lighting"]["temperature_k"] = 500;
  EXPECT_NE(ErrorOf(j).find("$.perturbations.lighting.temperature_k: expected a number in ["),
            std::string::npos)
      << ErrorOf(j);
  j["perturbations"]["lighting"]["temperature_k"] = 3000;
  j["perturbations"]["contrast"]["background_rgba"] = {1, 1, 1};
  EXPECT_NE(ErrorOf(j).find("$.perturbations.contrast.background_rgba: expected an array of 4"),
            std::string::npos);
}

}  // namespace
}  // namespace replanbench::loop
