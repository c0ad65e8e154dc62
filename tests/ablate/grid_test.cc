#include "replanbench/ablate/grid.h"

#include <gtest/gtest.h>

#include "replanbench/common/json_strict.h"
#include "replanbench/loop/resume.h"

namespace replanbench::ablate {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseGrid(ParseJson(text, "g.json"), "g.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(GridTest, PaperGridExpandsToThePaperEvaluation) {
  const Grid g = LoadGrid(std::string(RB_SOURCE_DIR) + "/grids/paper.json");
  EXPECT_EQ(g.vlms.size(), 4u);  // the three synthetic profiles and the oracle (the ceiling)
  EXPECT_EQ(g.vlms.back(), "oracle");
  const ScenarioLibrary lib = LoadScenarioLibrary(g);
  ASSERT_EQ(lib.size(), 3u);
  EXPECT_EQ(lib[0].size(), 20u);  // table3: 20 trials of 5 adjustments
  const auto units = ExpandGrid(g, lib);
  // five seeds, so that synthetic intervals are over seeds and trials
  ASSERT_EQ(g.seeds, (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  // 4 VLMs x (4 x table3 + table1 + adversarial) x 5 seeds
  EXPECT_EQ(units.size(), 5 * 4 * (4 * lib[0].size() + lib[1].size() + lib[2].size()));
  int table3_steps = 0;
  for (const auto& u : units) {
    if (u.experiment->scenario_set == "table3" && u.vlm == "synthetic:o4-mini" &&
        u.corrections == loop::Corrections::kFull && u.seed == 0) {
      table3_steps += u.scenario->JudgedSteps();
    }
  }
  EXPECT_EQ(table3_steps, 100);  // the paper's 100 action steps per cell
}

TEST(GridTest, ShardsPartitionTheGrid) {
  const Grid g = LoadGrid(std::string(RB_TEST_DATA_DIR) + "/ablate/small_grid.json");
  const ScenarioLibrary lib = LoadScenarioLibrary(g);
  const auto units = ExpandGrid(g, lib);
  std::vector<int> seen(units.size(), 0);
  for (int k = 0; k < 3; ++k) {
    for (const auto& u : SelectShard(units, ParseShard(std::to_string(k) + "/3"))) ++seen[u.index];
  }
  for (int s : seen) EXPECT_EQ(s, 1);
}

TEST(GridTest, SeedsAreUnsigned64BitIntegers) {
  const std::string head = R"({"name": "x", "vlms": ["synthetic:o4-mini"], "env": "kinematic",
      "experiments": [{"scenarios": "scenarios/table3/trial_01.json", "corrections": ["full"]}],
      "seeds": )";
  const Grid g =
      ParseGrid(ParseJson(head + "[9223372036854775807, 9007199254740993, 9007199254740992, "
                                 "18446744073709551615]}",
                          "g.json"),
                "g.json");
  EXPECT_EQ(g.seeds, (std::vector<std::uint64_t>{9223372036854775807ull, 9007199254740993ull,
                                                 9007199254740992ull, 18446744073709551615ull}));
  // a fraction, a negative, a value past 2^64-1: refused at its index with the value
  // (a file's seed is quoted as written, tests/integrity_cli.sh; parsed JSON as it is kept)
  for (const std::string bad : {"1.5", "-1", "true"}) {
    const std::string e = ErrorOf(head + "[0, " + bad + "]}");
    EXPECT_NE(e.find("g.json: at $.seeds[1]: expected an unsigned 64-bit integer"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("found " + bad), std::string::npos) << e;
  }
  EXPECT_NE(ErrorOf(head + "[1e3]}").find("at $.seeds[0]"), std::string::npos);
  EXPECT_NE(ErrorOf(head + "[18446744073709551616]}").find("at $.seeds[0]"), std::string::npos);
}

TEST(GridTest, BadShardAndBadGridsAreClearErrors) {
  EXPECT_EQ(ParseShard("2/3").index, 2);
  EXPECT_EQ(ParseShard("2/3").count, 3);
  EXPECT_THROW(ParseShard("3/3"), InputError);
  EXPECT_THROW(ParseShard("1/3x"), InputError);
  EXPECT_THROW(ParseShard("-1/3"), InputError);
  EXPECT_THROW(ParseShard("a/b"), InputError);
  EXPECT_THROW(ParseShard("1"), InputError);
  const std::string base =
      R"({"name": "x", "vlms": ["synthetic:o4-mini"], "seeds": [0], "experiments": [)";
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "scenarios/table3", "corrections": ["both"]}]})")
                .find("$.experiments[0].corrections"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "nowhere", "corrections": ["full"]}]})")
                .find("existing scenario"),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "scenarios/table3", "corrections": ["full"]}],
                    "jobs": 3})")
                .find("unknown key \"jobs\""),
            std::string::npos);
  EXPECT_NE(ErrorOf(base + R"({"scenarios": "scenarios/table3", "corrections": ["full"]}],
                    "loop": {"after_failure": "retry"}})")
                .find("$.loop.after_failure"),
            std::string::npos);
}

// a duplicate cell names both places: the file and the two JSON paths
TEST(GridTest, DuplicateCellsNameBothPlaces) {
  const std::string head = R"({"name": "x", )";
  const std::string one_vlm = R"("vlms": ["synthetic:o4-mini"], )";
  const std::string one_seed = R"("seeds": [0], )";
  const std::string table3 = R"({"scenarios": "scenarios/table3", "corrections": ["full"]})";
  const std::string seeds =
      ErrorOf(head + one_vlm + R"("seeds": [0, 7, 7], "experiments": [)" + table3 + "]}");
  EXPECT_NE(seeds.find("g.json: at $.seeds[2]"), std::string::npos) << seeds;
  EXPECT_NE(seeds.find("7 again (also at $.seeds[1])"), std::string::npos) << seeds;
  const std::string vlms =
      ErrorOf(head + R"("vlms": ["synthetic:o4-mini", "synthetic:o4-mini"], )" + one_seed +
              R"("experiments": [)" + table3 + "]}");
  EXPECT_NE(vlms.find("at $.vlms[1]"), std::string::npos) << vlms;
  EXPECT_NE(vlms.find("also at $.vlms[0]"), std::string::npos) << vlms;
  const std::string corrections =
      ErrorOf(head + one_vlm + one_seed +
              R"("experiments": [{"scenarios": "scenarios/table3", "corrections": ["none", "full",
              "none"]}]})");
  EXPECT_NE(corrections.find("at $.experiments[0].corrections[2]"), std::string::npos)
      << corrections;
  EXPECT_NE(corrections.find("also at $.experiments[0].corrections[0]"), std::string::npos)
      << corrections;
  const std::string experiments =
      ErrorOf(head + one_vlm + one_seed + R"("experiments": [)" + table3 + ", " + table3 + "]}");
  EXPECT_NE(experiments.find("at $.experiments[1].corrections[0]"), std::string::npos)
      << experiments;
  EXPECT_NE(experiments.find("also at $.experiments[0].corrections[0]"), std::string::npos)
      << experiments;
  // the same scenarios under other corrections are other cells
  EXPECT_EQ(ErrorOf(head + one_vlm + one_seed +
                    R"("experiments": [{"scenarios": "scenarios/table3", "corrections": ["none"]},
                    {"scenarios": "scenarios/table3", "corrections": ["full"]}]})"),
            "");
}

TEST(GridTest, AFileAndItsFolderUnderOneCorrectionAreDuplicates) {
  const Grid g = ParseGrid(
      ParseJson(R"({"name": "x", "vlms": ["synthetic:o4-mini"], "seeds": [0], "experiments": [
        {"scenarios": "scenarios/table3/trial_02.json", "corrections": ["full", "none"]},
        {"scenarios": "scenarios/table3", "corrections": ["none"]}]})",
                "g.json"),
      "g.json");
  try {
    LoadScenarioLibrary(g);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("g.json: at $.experiments[1].corrections[0]"), std::string::npos) << what;
    EXPECT_NE(what.find("also at $.experiments[0].corrections[1]"), std::string::npos) << what;
    EXPECT_NE(what.find("trial_02"), std::string::npos) << what;
  }
}

TEST(GridTest, UnknownVlmsNameTheGridFileAndIndex) {
  const std::string base = R"({"name": "x", "seeds": [0], "experiments": [
      {"scenarios": "scenarios/table3", "corrections": ["full"]}], )";
  const std::string profile =
      ErrorOf(base + R"("vlms": ["synthetic:o4-mini", "synthetic:gpt-17"]})");
  EXPECT_NE(profile.find("g.json: at $.vlms[1]"), std::string::npos) << profile;
  EXPECT_NE(profile.find("no profile \"gpt-17\""), std::string::npos) << profile;
  EXPECT_NE(profile.find("o4-mini"), std::string::npos) << profile;  // the known ones listed
  const std::string named =
      ErrorOf(base + R"("vlms": ["o4-mini", "o5-maxi"], "vlm_config": "configs/vlm.json"})");
  EXPECT_NE(named.find("g.json: at $.vlms[1]"), std::string::npos) << named;
  EXPECT_NE(named.find("no configuration named \"o5-maxi\""), std::string::npos) << named;
}

TEST(GridTest, ASweepMakesOneVlmConfigurationPerValue) {
  const Grid g = ParseGrid(ParseJson(R"({"name": "s", "seeds": [0], "env": "kinematic",
      "vlms": ["synthetic:5.4-mini-none"],
      "sweep": {"vlms": ["synthetic:o4-mini"], "parameter": "fn_logit_base",
                "values": [-3, -1.5, 0.25]},
      "experiments": [{"scenarios": "scenarios/table3/trial_01.json",
                       "corrections": ["none", "full"]}]})",
                                     "s.json"),
                           "s.json");
  ASSERT_TRUE(g.sweep.has_value());
  EXPECT_EQ(g.sweep->parameter, "fn_logit_base");
  const std::vector<std::string> vlms = {
      "synthetic:5.4-mini-none", "synthetic:o4-mini{fn_logit_base=-3}",
      "synthetic:o4-mini{fn_logit_base=-1.5}", "synthetic:o4-mini{fn_logit_base=0.25}"};
  EXPECT_EQ(g.vlms, vlms);
  EXPECT_EQ(ExpandGrid(g, LoadScenarioLibrary(g)).size(), 4u * 2u);
  // "vlms" may be left out when the sweep names them
  const Grid only = ParseGrid(ParseJson(R"({"name": "s", "seeds": [0],
      "sweep": {"vlms": ["synthetic:o4-mini"], "parameter": "p_opposite", "values": [0, 0.1]},
      "experiments": [{"scenarios": "scenarios/table3", "corrections": ["full"]}]})",
                                        "s.json"),
                              "s.json");
  EXPECT_EQ(only.vlms.size(), 2u);
  EXPECT_EQ(only.vlms[1], "synthetic:o4-mini{p_opposite=0.1}");
}

TEST(GridTest, BadSweepsNameTheFileTheFieldAndWhatWasFound) {
  const std::string head = R"({"name": "s", "seeds": [0], "experiments": [
      {"scenarios": "scenarios/table3", "corrections": ["full"]}], "sweep": )";
  auto error = [&](const std::string& sweep) { return ErrorOf(head + sweep + "}"); };
  const std::string unknown =
      error(R"({"vlms": ["synthetic:o4-mini"], "parameter": "fn_logit_bass", "values": [1]})");
  EXPECT_NE(unknown.find("g.json: at $.sweep.parameter: expected a synthetic-profile parameter ("),
            std::string::npos)
      << unknown;
  EXPECT_NE(unknown.find("fn_logit_base"), std::string::npos) << unknown;  // the known ones
  EXPECT_NE(unknown.find("found \"fn_logit_bass\""), std::string::npos) << unknown;
  const std::string empty =
      error(R"({"vlms": ["synthetic:o4-mini"], "parameter": "fn_logit_base", "values": []})");
  EXPECT_NE(empty.find("g.json: at $.sweep.values: expected at least one number, found an empty "
                       "array"),
            std::string::npos)
      << empty;
  const std::string text = error(
      R"({"vlms": ["synthetic:o4-mini"], "parameter": "fn_logit_base", "values": [1, "two"]})");
  EXPECT_NE(text.find("g.json: at $.sweep.values[1]: expected a number, found a string \"two\""),
            std::string::npos)
      << text;
  const std::string range =
      error(R"({"vlms": ["synthetic:o4-mini"], "parameter": "p_opposite", "values": [0.1, 1.5]})");
  EXPECT_NE(range.find("g.json: at $.sweep.values[1]: expected a probability in [0, 1] for "
                       "p_opposite, found 1.5"),
            std::string::npos)
      << range;
  const std::string twice =
      error(R"({"vlms": ["synthetic:o4-mini"], "parameter": "fn_logit_base", "values": [1, 1]})");
  EXPECT_NE(twice.find("$.sweep.values[1]"), std::string::npos) << twice;
  const std::string real =
      error(R"({"vlms": ["o4-mini"], "parameter": "fn_logit_base", "values": [1]})");
  EXPECT_NE(real.find("g.json: at $.sweep.vlms[0]: expected a synthetic:PROFILE name"),
            std::string::npos)
      << real;
  const std::string profile =
      error(R"({"vlms": ["synthetic:gpt-17"], "parameter": "fn_logit_base", "values": [1]})");
  EXPECT_NE(profile.find("no profile \"gpt-17\""), std::string::npos) << profile;
  const std::string missing = error(R"({"vlms": ["synthetic:o4-mini"], "values": [1]})");
  EXPECT_NE(missing.find("$.sweep.parameter"), std::string::npos) << missing;
}

}  // namespace
}  // namespace replanbench::ablate

namespace replanbench::ablate {
namespace {

// visual variants: each scenario once per variant, as ID@NAME with the variant's factors, the
// factors an input of the episode; bad variants are errors at their JSON path
TEST(GridTest, VisualVariantsPlayEachScenarioUnderEachFactor) {
  const std::string head = R"({"name": "v", "vlms": ["oracle"], "seeds": [0], "experiments": [
      {"scenarios": "scenarios/table1/tools_01.json", "corrections": ["full"], "visual": )";
  const Grid g = ParseGrid(ParseJson(head + R"([
      {"name": "nominal", "perturbations": {}},
      {"name": "occlusion=0.4", "perturbations": {"occlusion": {"fraction": 0.4}}},
      {"name": "dim_warm", "perturbations": {"lighting": {"intensity": 0.5, "temperature_k": 3000}}},
      {"name": "white_stand", "perturbations": {"contrast": {"tool_stand_rgba": [1, 1, 1, 1]}}}
      ]}]})",
                                     "g.json"),
                           "g.json");
  const ScenarioLibrary lib = LoadScenarioLibrary(g);
  ASSERT_EQ(lib.size(), 1u);
  ASSERT_EQ(lib[0].size(), 4u);
  EXPECT_EQ(lib[0][0].id, "table1_tools_01@nominal");
  EXPECT_TRUE(lib[0][0].perturbations.visual.Nominal());
  EXPECT_EQ(lib[0][1].id, "table1_tools_01@occlusion=0.4");
  EXPECT_EQ(lib[0][1].perturbations.visual.occlusion, 0.4);
  EXPECT_DOUBLE_EQ(lib[0][2].perturbations.lighting, 0.5);
  EXPECT_DOUBLE_EQ(lib[0][2].perturbations.visual.light_temperature_k, 3000);
  ASSERT_TRUE(lib[0][3].perturbations.visual.tool_stand_rgba.has_value());
  EXPECT_EQ(ExpandGrid(g, lib).size(), 4u);
  const loop::InputHashes in = loop::ScenarioInputs(lib[0][1]);
  EXPECT_EQ(in.size(), 2u);
  EXPECT_EQ(in.count("visual:occlusion=0.4"), 1u);
  EXPECT_NE(ErrorOf(head + R"([{"name": "Bad Name", "perturbations": {}}]}]})")
                .find("$.experiments[0].visual[0].name"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(head + R"([{"name": "a", "perturbations": {"occlusion": {"fraction": 1.5}}}]}]})")
          .find("$.experiments[0].visual[0].perturbations.occlusion.fraction"),
      std::string::npos);
  EXPECT_NE(ErrorOf(head + R"([{"name": "a", "perturbations": {"faults": []}}]}]})")
                .find("unknown key \"faults\""),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(head +
              R"([{"name": "a", "perturbations": {}}, {"name": "a", "perturbations": {}}]}]})")
          .find("$.experiments[0].visual[1]"),
      std::string::npos);
}

}  // namespace
}  // namespace replanbench::ablate
