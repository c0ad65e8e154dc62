#include "replanbench/ablate/grid.h"

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/provenance.h"

namespace replanbench::ablate {
namespace {

loop::LoopOptions ParseLoopOptions(JsonReader& r) {
  loop::LoopOptions o;
  const std::string after = r.Enum("after_failure", {"end_episode", "continue"}, "end_episode");
  loop::ParseAfterFailure(after, &o.after_failure);
  const std::string unexec = r.Enum("unexecutable", {"no_op", "fail_step"}, "no_op");
  loop::ParseUnexecutable(unexec, &o.unexecutable);
  const std::string before =
      r.Enum("before_image", {"replace", "keep_initial", "initial_only"}, "replace");
  loop::ParseBeforeImage(before, &o.before_image);
  o.external_sees_history = r.Bool("external_sees_history", false);
  o.annotate_images = r.Bool("annotate_images", false);
  o.shuffle_candidates = r.Bool("shuffle_candidates", false);
  o.occlusion_free_render = r.Bool("occlusion_free_render", false);
  o.max_internal_rejections = static_cast<int>(r.Int("max_internal_rejections", 3));
  o.max_external_failures = static_cast<int>(r.Int("max_external_failures", 3));
  if (o.max_internal_rejections < 1) {
    r.Fail("max_internal_rejections", "an integer >= 1",
           std::to_string(o.max_internal_rejections));
  }
  if (o.max_external_failures < 1) {
    r.Fail("max_external_failures", "an integer >= 1", std::to_string(o.max_external_failures));
  }
  r.Finish();
  return o;
}

std::filesystem::path Resolve(const std::filesystem::path& p) {
  return p.is_absolute() ? p : DataPath(p);
}

}  // namespace

Grid ParseGrid(const nlohmann::json& j, const std::string& origin) {
  JsonReader r(j, origin);
  Grid g;
  g.file = origin;
  g.source = j;
  g.name = r.String("name");
  g.description = r.String("description", "");
  g.vlms = r.Strings("vlms");
  if (g.vlms.empty()) r.Fail("vlms", "at least one VLM configuration name", "an empty array");
  g.vlm_config = r.String("vlm_config", "");
  g.env = r.Enum("env", {"mujoco", "kinematic"}, "mujoco");
  g.variant = r.String("variant", "paper");
  for (double s : r.Numbers("seeds")) {
    if (s < 0 || s != static_cast<double>(static_cast<std::uint64_t>(s))) {
      r.Fail("seeds", "non-negative integers", std::to_string(s));
    }
    g.seeds.push_back(static_cast<std::uint64_t>(s));
  }
  if (g.seeds.empty()) r.Fail("seeds", "at least one seed", "an empty array");
  for (JsonReader& e : r.Objects("experiments")) {
    Experiment x;
    x.scenarios = e.String("scenarios");
    for (const std::string& c : e.Strings("corrections")) {
      loop::Corrections parsed;
      if (!loop::ParseCorrections(c, &parsed)) {
        e.Fail("corrections", "one of \"none\", \"internal\", \"external\", \"full\"",
               "\"" + c + "\"");
      }
      x.corrections.push_back(parsed);
    }
    if (x.corrections.empty()) {
      e.Fail("corrections", "at least one correction configuration", "an empty array");
    }
    const auto resolved = Resolve(x.scenarios);
    if (!std::filesystem::exists(resolved)) {
      std::string found = "\"";
      found += x.scenarios.string();
      found += "\" (looked for ";
      found += resolved.string();
      found += ")";
      e.Fail("scenarios", "an existing scenario file or folder", found);
    }
    const auto set_dir = std::filesystem::is_directory(resolved) ? resolved : resolved.parent_path();
    x.scenario_set = std::filesystem::weakly_canonical(set_dir).filename().string();
    e.Finish();
    g.experiments.push_back(std::move(x));
  }
  if (g.experiments.empty()) r.Fail("experiments", "at least one experiment", "an empty array");
  if (r.Has("loop")) {
    JsonReader l = r.Object("loop");
    g.loop = ParseLoopOptions(l);
  }
  if (r.Has("pricing")) {
    JsonReader p = r.Object("pricing");
    g.pricing = store::ReadPricing(p);
  }
  r.Finish();
  return g;
}

Grid LoadGrid(const std::filesystem::path& file) {
  return ParseGrid(ReadJsonFile(file), file.string());
}

std::string GridHash(const Grid& grid) { return Sha256Hex(grid.source.dump()); }

ScenarioLibrary LoadScenarioLibrary(const Grid& grid) {
  ScenarioLibrary lib;
  for (const Experiment& e : grid.experiments) {
    lib.push_back(loop::LoadScenarios(Resolve(e.scenarios)));
  }
  return lib;
}

std::vector<WorkUnit> ExpandGrid(const Grid& grid, const ScenarioLibrary& library) {
  std::vector<WorkUnit> units;
  for (std::uint64_t seed : grid.seeds) {
    for (std::size_t e = 0; e < grid.experiments.size(); ++e) {
      for (const std::string& vlm : grid.vlms) {
        for (loop::Corrections c : grid.experiments[e].corrections) {
          for (const loop::Scenario& s : library[e]) {
            WorkUnit u;
            u.index = static_cast<int>(units.size());
            u.vlm = vlm;
            u.corrections = c;
            u.experiment = &grid.experiments[e];
            u.seed = seed;
            u.scenario = &s;
            units.push_back(u);
          }
        }
      }
    }
  }
  return units;
}

Shard ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    s.index = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("index");
    const std::string n = text.substr(slash + 1);
    s.count = std::stoi(n, &used);
    if (used != n.size()) throw std::invalid_argument("count");
  } catch (const std::exception&) {
    throw InputError("--shard: expected K/N with integers 0 <= K < N, found \"" + text + "\"");
  }
  if (s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw InputError("--shard: expected K/N with integers 0 <= K < N, found \"" + text + "\"");
  }
  return s;
}

std::vector<WorkUnit> SelectShard(const std::vector<WorkUnit>& units, const Shard& shard) {
  std::vector<WorkUnit> out;
  for (const WorkUnit& u : units) {
    if (u.index % shard.count == shard.index) out.push_back(u);
  }
  return out;
}

}  // namespace replanbench::ablate
