// replanbench certify: does every step of the scenarios offer enough candidates that satisfy its
// instruction along the oracle's path, for every seed the grids use (env/certify.h)?
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "commands.h"
#include "replanbench/ablate/grid.h"
#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"
#include "replanbench/env/certify.h"
#include "replanbench/env/registry.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/sim/world.h"

namespace replanbench::cli {
namespace {

namespace fs = std::filesystem;

struct CertifyOptions {
  std::vector<std::string> scenarios;
  std::vector<std::string> grids;
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> envs;
  int min_valid = 3;
  std::string json;
  bool quiet = false;
};

nlohmann::json ToJson(const env::EpisodeCertificate& c) {
  nlohmann::json steps = nlohmann::json::array();
  for (const env::StepCertificate& s : c.steps) {
    steps.push_back({{"step", s.step},
                     {"instruction", s.instruction},
                     {"offered", s.offered},
                     {"valid_candidates", s.valid_candidates},
                     {"feasible", s.feasible},
                     {"oracle_choice", s.oracle_choice},
                     {"oracle_valid", s.oracle_valid},
                     {"detail", s.detail}});
  }
  return {{"scenario_id", c.scenario_id},
          {"scenario_file", c.scenario_file},
          {"backend", c.backend},
          {"run_seed", c.run_seed},
          {"episode_seed", std::to_string(c.episode_seed)},
          {"infeasible", c.Infeasible()},
          {"steps", steps}};
}

Exit Certify(const CertifyOptions& o) {
  // the seeds: those given, and every seed of every grid (default: the committed grids)
  std::set<std::uint64_t> seeds(o.seeds.begin(), o.seeds.end());
  std::vector<std::string> grids = o.grids;
  if (grids.empty() && o.seeds.empty()) {
    for (const auto& e : fs::directory_iterator(SourceRoot() / "grids")) {
      if (e.path().extension() == ".json") grids.push_back(e.path().string());
    }
  }
  for (const std::string& g : grids) {
    for (std::uint64_t s : ablate::LoadGrid(g).seeds) seeds.insert(s);
  }
  std::vector<std::string> paths = o.scenarios;
  if (paths.empty()) paths.push_back((SourceRoot() / "scenarios").string());
  std::vector<loop::Scenario> scenarios;
  for (const std::string& p : paths) {
    for (loop::Scenario& s : loop::LoadScenarios(p)) scenarios.push_back(std::move(s));
  }
  std::vector<std::string> envs = o.envs;
  if (envs.empty())
    envs = {env::EnvKindName(env::EnvKind::kKinematic), env::EnvKindName(env::EnvKind::kMujoco)};

  env::CertifyOptions options;
  options.min_valid = o.min_valid;
  nlohmann::json out = {{"min_valid", o.min_valid}, {"seeds", seeds}};
  int total_steps = 0, infeasible = 0;
  for (const std::string& name : envs) {
    env::EnvironmentOptions world;
    world.kind = env::ParseEnvKindOrThrow(name, "--env");
    const std::unique_ptr<loop::EnvironmentFactory> factory = env::MakeEnvironmentFactory(world);
    int env_steps = 0, env_bad = 0;
    for (std::uint64_t seed : seeds) {
      for (const loop::Scenario& s : scenarios) {
        const env::EpisodeCertificate c = env::CertifyEpisode(s, *factory, seed, options);
        out["episodes"].push_back(ToJson(c));
        env_steps += static_cast<int>(c.steps.size());
        env_bad += c.Infeasible();
        for (const env::StepCertificate& st : c.steps) {
          if (st.feasible && o.quiet) continue;
          std::string choice;
          for (const std::string& id : st.oracle_choice) choice += (choice.empty() ? "" : ",") + id;
          std::printf("%s %s seed %llu s%d | %s | valid %d/%d | oracle %s%s | %s%s\n", name.c_str(),
                      c.scenario_id.c_str(), static_cast<unsigned long long>(seed), st.step + 1,
                      st.instruction.c_str(), st.valid_candidates, st.offered, choice.c_str(),
                      st.oracle_valid ? "" : " (invalid)", st.feasible ? "feasible" : "INFEASIBLE",
                      ("; " + st.detail).c_str());
        }
      }
    }
    std::printf("certify %s: %d step(s) of %zu scenario(s) x %zu seed(s), %d infeasible\n",
                name.c_str(), env_steps, scenarios.size(), seeds.size(), env_bad);
    out["summary"][name] = {{"steps", env_steps}, {"infeasible", env_bad}};
    total_steps += env_steps;
    infeasible += env_bad;
  }
  if (!o.json.empty()) {
    std::ofstream f(o.json);
    if (!f) throw InputError(o.json + ": cannot write");
    f << out.dump(1) << "\n";
  }
  std::fflush(stdout);
  return infeasible == 0 ? Exit::kDone : Exit::kFailed;
}

}  // namespace

void AddCertifyCommand(CLI::App& app) {
  auto opts = std::make_shared<CertifyOptions>();
  auto* sub = app.add_subcommand(
      "certify",
      "Check that every step of the scenarios offers at least --min-valid candidates that "
      "satisfy its instruction along the oracle's path (fixation; tool steps: the asked-for "
      "tool exists and is not held), for every seed of the grids, in each environment. The "
      "path is the kinematic successor of the oracle's choices: no physics runs (see "
      "docs/ARCHITECTURE.md#loop). Exit 1 when a step is infeasible.");
  sub->add_option("--scenario", opts->scenarios,
                  "scenario file or folder (repeatable; default: scenarios/)");
  sub->add_option("--grid", opts->grids,
                  "grid whose seeds to certify (repeatable; default: grids/*.json unless --seed)");
  AddSeedsOption(sub, "--seed", &opts->seeds, "run seed to certify (repeatable)");
  sub->add_option("--env", opts->envs, "kinematic | mujoco (repeatable; default: both)");
  sub->add_option("--min-valid", opts->min_valid,
                  "satisfying candidates a fixation step must offer")
      ->capture_default_str();
  sub->add_option("--json", opts->json, "write every step's certificate to this JSON file");
  sub->add_flag("--quiet", opts->quiet, "print only infeasible steps and the summaries");
  sub->callback([opts] { CommandExit() = Certify(*opts); });
}

}  // namespace replanbench::cli
