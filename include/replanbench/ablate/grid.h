// An ablation grid: VLM configurations × correction configurations × scenario sets × seeds,
// loaded strictly from JSON (grids/README.md documents the format), expanded into episodes
// (work units) in one deterministic order, and split into shards.
//
// Errors: every malformed grid, a cell listed twice, an unknown VLM and a bad --shard are
// InputErrors naming the grid file and the JSON path. A loaded Grid is a plain value (thread-safe
// to read).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/env/registry.h"
#include "replanbench/loop/options.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/store/reader.h"

namespace replanbench::ablate {

// One block of the grid: a scenario set run under some correction configurations.
struct Experiment {
  std::filesystem::path scenarios;             // folder or file, relative to the source root
  std::vector<loop::Corrections> corrections;  // Table 3's rows
  std::string scenario_set;                    // folder name (table1, table3, adversarial)
  // Visual variants (grids/README.md, "visual"): each scenario is played once per variant, as
  // "ID@NAME" with the variant's visual factors; none = each scenario as its file has it.
  struct VisualVariant {
    std::string name;
    loop::Perturbations factors;  // lighting and visual only
  };
  std::vector<VisualVariant> visual;
};

// Price of a model, US dollars per million tokens (for --plan and the report's cost column):
// the store's type, so that the run's echo is read back typed (store/reader.h).
using Price = store::Price;

// A sensitivity sweep (grids/README.md, "sweep"): one synthetic-profile parameter over a list
// of values. Each (VLM, value) is its own VLM configuration, named by common/profile_label.h
// ("synthetic:o4-mini{fn_logit_base=-1.5}") and appended to Grid::vlms in (vlm, value) order, so
// it is a column of every table and a configuration of the run record like any other.
struct Sweep {
  std::vector<std::string> vlms;  // "synthetic:PROFILE" names without overrides
  std::string parameter;          // a vlm::ProfileParameters() name, e.g. "fn_logit_base"
  std::vector<double> values;     // distinct, each within the parameter's range
  // The configuration name of one sweep point.
  static std::string Label(const std::string& vlm, const std::string& parameter, double value);
};

struct Grid {
  std::string name;  // "paper"
  std::string description;
  std::filesystem::path file;        // where it was loaded from
  std::vector<std::string> vlms;     // --vlm names: "synthetic:o4-mini", or names in vlm_config
  std::filesystem::path vlm_config;  // VLM configuration file ("" when all are synthetic)
  env::EnvKind env = env::EnvKind::kMujoco;  // world backend (env/registry.h)
  std::vector<std::uint64_t> seeds;          // run seeds; each seed is one repetition of the grid
  std::vector<Experiment> experiments;
  loop::LoopOptions loop;         // the loop options of every cell (corrections per cell)
  std::string variant = "paper";  // name of this loop-option variant
  store::Pricing pricing;         // model id or VLM name -> price
  std::optional<Sweep> sweep;     // its points are in vlms too
  nlohmann::json source;          // the file's JSON, for the configuration echo
};

// Loads a grid; every error names the file, the JSON path, what was expected and found (a sweep:
// an unknown parameter at $.sweep.parameter, an empty or non-numeric list or a value outside the
// parameter's range at $.sweep.values[i], a VLM that is not a synthetic profile at
// $.sweep.vlms[i]). "vlms" may be omitted when a sweep names the VLMs.
// Scenario paths are resolved against the source root (common/provenance.h) when relative.
// Every cell is played once: a seed, a VLM or a correction of an experiment listed twice, or an
// experiment repeating another's scenarios under the same correction, is an InputError naming
// both JSON paths. The VLMs are checked as ValidateVlms does.
Grid LoadGrid(const std::filesystem::path& file);
Grid ParseGrid(const nlohmann::json& j, const std::string& origin);

// Every VLM name resolves (in the grid's vlm_config, or as synthetic:PROFILE with a profile the
// synthetic backend knows); an InputError naming the grid file and $.vlms[i] otherwise.
void ValidateVlms(const Grid& grid);

// SHA-256 of the grid's canonical JSON: shards of one grid share it, and merge checks it.
std::string GridHash(const Grid& grid);

// One episode of the grid.
struct WorkUnit {
  int index = 0;  // position in the grid's canonical order
  std::string vlm;
  loop::Corrections corrections = loop::Corrections::kFull;
  const Experiment* experiment = nullptr;
  std::uint64_t seed = 0;
  const loop::Scenario* scenario = nullptr;
};

// Loaded scenarios of every experiment, by experiment index; they back the WorkUnits. A scenario
// that two experiments of one scenario set play under the same correction (a file and its
// folder) is an InputError naming both experiments' JSON paths.
using ScenarioLibrary = std::vector<std::vector<loop::Scenario>>;
ScenarioLibrary LoadScenarioLibrary(const Grid& grid);

// Expands the grid in its canonical order: seed, experiment, vlm, corrections, scenario.
std::vector<WorkUnit> ExpandGrid(const Grid& grid, const ScenarioLibrary& library);

// "K/N" with 0 <= K < N: shard K of N. Unit i belongs to shard i mod N.
struct Shard {
  int index = 0;
  int count = 1;
};
Shard ParseShard(const std::string& text);  // InputError on a malformed value
std::vector<WorkUnit> SelectShard(const std::vector<WorkUnit>& units, const Shard& shard);

}  // namespace replanbench::ablate
