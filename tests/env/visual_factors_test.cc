// The visual factors in the simulated cell: the worker's hand hides the requested share of the
// target (measured on the segmentation), a darkened episode leaves nothing behind in the
// thread's renderer, and played episodes store evidence that reflects each factor (slow: the
// runner plays tool episodes in MuJoCo).
#include "../../src/env/visual_factors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "replanbench/common/error.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/env/registry.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"

namespace replanbench::env {
namespace {

namespace fs = std::filesystem;

loop::Scenario Tools() {
  return loop::LoadScenario(fs::path(RB_SOURCE_DIR) / "scenarios/table1/tools_01.json");
}

std::shared_ptr<const sim::World> Cell() {
  static auto world = sim::World::LoadCell();
  return world;
}

// the placement hits 0.2, 0.4, 0.6 and 0.8 of the tool on the stand and of the held extrusion
TEST(VisualFactorsTest, OccluderPlacementHitsRequestedShares) {
  const MujocoEnvironmentOptions o;
  render::Renderer renderer(*Cell(), {o.width, o.height, render::Quality::kFast});
  for (const char* keyframe : {"tools", "fixation"}) {
    sim::Sim sim(Cell());
    sim.ResetToKeyframe(keyframe);
    sim.Forward();
    const std::string target = std::string(keyframe) == "tools" ? "driver_3" : "extrusion_300";
    for (double requested : {0.2, 0.4, 0.6, 0.8}) {
      const OccluderPlacement p = PlaceOccluder(renderer, *Cell(), sim.data(), o.camera, o.width,
                                                o.height, target, requested, {});
      std::printf("occlusion %s %s requested %.2f achieved %.4f (%d passes)\n", keyframe,
                  target.c_str(), requested, p.achieved, p.iterations);
      EXPECT_TRUE(p.Ok()) << target << " " << requested << " -> " << p.achieved;
      EXPECT_NEAR(p.achieved, requested, kOcclusionTolerance);
      EXPECT_EQ(p.geoms.size(), 2u);
    }
  }
  renderer.SetEdits({});
}

// a darkened, recoloured, moved and occluded episode, then a nominal one on the same thread:
// the nominal pictures equal those of a nominal episode alone, byte for byte
TEST(VisualFactorsTest, NothingLeaksIntoTheNextEpisode) {
  MujocoEnvironmentFactory factory(Cell());
  const loop::Scenario nominal = Tools();
  auto first = factory.Make(nominal, 1, {});
  const loop::Frame alone = first->Capture(0, "initial");
  loop::Scenario dark = Tools();
  dark.perturbations.lighting = 0.3;
  dark.perturbations.visual.light_azimuth_deg = 60;
  dark.perturbations.visual.light_temperature_k = 3000;
  dark.perturbations.visual.occlusion = 0.5;
  dark.perturbations.visual.camera_offset_m = {0, 0.05, 0};
  dark.perturbations.visual.tool_stand_rgba = std::array<double, 4>{1, 1, 1, 1};
  auto second = factory.Make(dark, 1, {});
  second->BeginStep(0, dark.steps[0]);
  const loop::Frame changed = second->Capture(0, "initial");
  EXPECT_NE(changed.image->pixels, alone.image->pixels);
  auto third = factory.Make(nominal, 1, {});
  const loop::Frame again = third->Capture(0, "initial");
  EXPECT_EQ(again.image->pixels, alone.image->pixels);
  EXPECT_DOUBLE_EQ(third->oracle_facts()->VisibleFraction(0),
                   first->oracle_facts()->VisibleFraction(0));
}

// each factor changes the picture; the kinematic stand-in refuses them
TEST(VisualFactorsTest, EachFactorChangesTheWebcamImage) {
  MujocoEnvironmentFactory factory(Cell());
  const loop::Frame nominal = factory.Make(Tools(), 1, {})->Capture(0, "initial");
  std::vector<loop::Scenario> variants(5, Tools());
  variants[0].perturbations.visual.light_azimuth_deg = -45;
  variants[1].perturbations.visual.light_elevation_deg = -30;
  variants[2].perturbations.visual.light_temperature_k = 2500;
  variants[3].perturbations.visual.camera_rotation_deg = {3, 0, 0};
  variants[4].perturbations.visual.background_rgba = std::array<double, 4>{1, 1, 1, 1};
  for (const loop::Scenario& s : variants) {
    const loop::Frame f = factory.Make(s, 1, {})->Capture(0, "initial");
    EXPECT_NE(f.image->pixels, nominal.image->pixels) << loop::VisualFactorsJson(s.perturbations);
  }
  EnvironmentOptions kinematic;
  kinematic.kind = EnvKind::kKinematic;
  EXPECT_THROW(MakeEnvironmentFactory(kinematic)->Make(variants[0], 1, {}), InputError);
}

struct Played {
  std::vector<nlohmann::json> evidence;  // the external calls' evidence
  std::vector<std::string> head_images;  // images of kind "head"
};

Played Play(const loop::Scenario& s, const std::string& name,
            loop::SecondView second = loop::SecondView::kNone) {
  const fs::path out = fs::path(RB_BINARY_DIR) / "tests/env/scratch" / name;
  fs::remove_all(out);
  MujocoEnvironmentFactory factory(Cell());
  loop::VlmModelFactory models("oracle", vlm::MakeClient(vlm::ParseVlmSpec("oracle")),
                               vlm::PromptSet::Load());
  loop::RunConfig config;
  config.scenario_set = "table1";
  config.loop.second_view = second;
  const loop::RunSummary summary = RunScenarios({s}, config, factory, models, out, false);
  EXPECT_EQ(summary.episodes.size(), 1u);
  EXPECT_TRUE(summary.episodes[0].error.empty()) << summary.episodes[0].error;
  store::Store db = store::Store::OpenReadOnly(out);
  Played p;
  auto q = *db.db().Prepare(
      "SELECT evidence_json FROM model_calls WHERE role = 'external' AND evidence_json != '' "
      "ORDER BY rowid");
  while (*q.Step()) p.evidence.push_back(nlohmann::json::parse(q.Text(0)));
  auto h = *db.db().Prepare("SELECT sha256 FROM images WHERE kind = 'head' ORDER BY sha256");
  while (*h.Step()) p.head_images.push_back(h.Text(0));
  return p;
}

// an occluded and a darkened episode: the stored External evidence shows the hidden share and
// the lower luminance
TEST(VisualFactorsTest, StoredEvidenceReflectsEachFactor) {
  const Played nominal = Play(Tools(), "visual_nominal");
  loop::Scenario occluded = Tools();
  occluded.perturbations.visual.occlusion = 0.4;
  const Played hidden = Play(occluded, "visual_occluded");
  loop::Scenario darkened = Tools();
  darkened.perturbations.lighting = 0.35;
  const Played dark = Play(darkened, "visual_dark");
  ASSERT_FALSE(nominal.evidence.empty());
  ASSERT_EQ(hidden.evidence.size(), nominal.evidence.size());
  ASSERT_EQ(dark.evidence.size(), nominal.evidence.size());
  for (std::size_t i = 0; i < nominal.evidence.size(); ++i) {
    const nlohmann::json& n = nominal.evidence[i];
    const nlohmann::json& h = hidden.evidence[i];
    EXPECT_FALSE(n.contains("visual"));
    ASSERT_TRUE(h.contains("visual")) << h.dump();
    const nlohmann::json& occ = h["visual"]["occlusion"];
    EXPECT_DOUBLE_EQ(occ["requested"].get<double>(), 0.4);
    EXPECT_NEAR(occ["achieved_after"].get<double>(), 0.4, kOcclusionTolerance);
    EXPECT_NEAR(n["target_visible_after"].get<double>() - h["target_visible_after"].get<double>(),
                0.4, kOcclusionTolerance)
        << n.dump() << "\n"
        << h.dump();
    std::printf("occluded call %zu: visible after %.3f (nominal %.3f), achieved %.3f\n", i,
                h["target_visible_after"].get<double>(), n["target_visible_after"].get<double>(),
                occ["achieved_after"].get<double>());
    EXPECT_LT(dark.evidence[i]["luminance_after"].get<double>(),
              0.8 * n["luminance_after"].get<double>());
    EXPECT_DOUBLE_EQ(dark.evidence[i]["lighting_scale"].get<double>(), 0.35);
    std::printf("dark call %zu: luminance after %.3f (nominal %.3f)\n", i,
                dark.evidence[i]["luminance_after"].get<double>(),
                n["luminance_after"].get<double>());
  }
}

// the second view: the head camera's pictures go to the External model and into the store, and
// the evidence names them
TEST(VisualFactorsTest, SecondViewIsSentAndStored) {
  const Played p = Play(Tools(), "visual_head", loop::SecondView::kHead);
  ASSERT_FALSE(p.evidence.empty());
  ASSERT_FALSE(p.head_images.empty());
  for (const nlohmann::json& e : p.evidence) {
    ASSERT_TRUE(e.contains("visual")) << e.dump();
    const nlohmann::json& v = e["visual"]["second_view"];
    EXPECT_EQ(v["camera"], "head_left");
    for (const char* key : {"before_image", "after_image"}) {
      const std::string sha = v[key].get<std::string>();
      EXPECT_TRUE(std::binary_search(p.head_images.begin(), p.head_images.end(), sha)) << sha;
    }
  }
}

}  // namespace
}  // namespace replanbench::env
