#include "replanbench/ablate/driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/kinematic_environment.h"
#include "replanbench/loop/mujoco_environment.h"
#include "replanbench/loop/resume.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/store/store.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"

namespace replanbench::ablate {
namespace {

using Clock = std::chrono::steady_clock;

loop::RunConfig CellConfig(const Grid& grid, const WorkUnit& u, const loop::InputHashes& inputs) {
  loop::RunConfig c;
  c.loop = grid.loop;
  c.loop.corrections = u.corrections;
  c.scenario_set = u.experiment->scenario_set;
  c.seed = u.seed;
  c.variant = grid.variant;
  c.inputs = inputs;
  return c;
}

std::filesystem::path VlmConfigFile(const Grid& grid) {
  return grid.vlm_config.empty()
             ? std::filesystem::path()
             : (grid.vlm_config.is_absolute() ? grid.vlm_config : DataPath(grid.vlm_config));
}

std::unique_ptr<loop::VlmModelFactory> MakeModels(const Grid& grid, const std::string& vlm,
                                                  const vlm::ClientOptions& client) {
  const vlm::VlmConfig config = vlm::ParseVlmSpec(vlm, VlmConfigFile(grid));
  return std::make_unique<loop::VlmModelFactory>(vlm, vlm::MakeClient(config, client),
                                                 vlm::PromptSet::Load());
}

store::RunRecord MakeRun(const Grid& grid, const AblateOptions& o, const std::string& backend,
                         const loop::ModelFactory& sample_models) {
  store::RunRecord run;
  run.run_id = grid.name;
  if (o.shard.count > 1) {
    run.run_id += "-shard" + std::to_string(o.shard.index) + "of" + std::to_string(o.shard.count);
  }
  run.created_utc = store::NowUtcIso();
  const Provenance p = CollectProvenance();
  run.git_revision = p.git_revision;
  run.grid_hash = GridHash(grid);
  run.shard_index = o.shard.index;
  run.shard_count = o.shard.count;
  nlohmann::json prov = store::ProvenanceJson(p);
  prov["grid"] = grid.name;
  prov["grid_file"] = grid.file.string();
  prov["run_seeds"] = grid.seeds;
  prov["threads"] = o.jobs;
  prov["env_backend"] = backend;
  if (backend == "mujoco") prov["physics"] = o.physics;
  prov["prompt_template_hashes"] = sample_models.PromptHashes();
  prov["loop_options"] = loop::ToJson(grid.loop);
  prov["loop_options_note"] =
      "corrections vary per configuration; after_failure, unexecutable, before_image and "
      "external_sees_history are the documented choices where the paper is loose "
      "(docs/ARCHITECTURE.md, loop)";
  run.provenance_json = prov.dump();
  nlohmann::json config;
  config["grid"] = grid.source;
  config["pricing"] = store::PricingJson(grid.pricing);
  if (grid.sweep) {
    // the sweep's points, each a VLM configuration of this run (grid.h, Sweep)
    nlohmann::json points = nlohmann::json::array();
    for (const std::string& v : grid.sweep->vlms) {
      for (double value : grid.sweep->values) {
        points.push_back({{"vlm", v},
                          {"value", value},
                          {"configuration", Sweep::Label(v, grid.sweep->parameter, value)}});
      }
    }
    config["sweep"] = {{"parameter", grid.sweep->parameter}, {"points", points}};
  }
  run.config_json = config.dump();
  return run;
}

}  // namespace

std::unique_ptr<loop::EnvironmentFactory> MakeEnvironmentFactory(const std::string& backend,
                                                                 const std::string& physics,
                                                                 bool reuse) {
  if (backend == "kinematic") return std::make_unique<loop::KinematicEnvironmentFactory>();
  if (backend == "mujoco") {
    loop::MujocoEnvironmentOptions mo;
    mo.physics = physics;
    mo.reuse_executions = reuse;
    return std::make_unique<loop::MujocoEnvironmentFactory>(sim::World::LoadCell(), mo);
  }
  throw InputError("env: expected \"mujoco\" or \"kinematic\", found \"" + backend + "\"");
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  }
  return buf;
}

AblateSummary RunAblation(const Grid& grid, const ScenarioLibrary& library, const AblateOptions& o,
                          const std::function<void(const Progress&)>& progress) {
  const auto start = Clock::now();
  if (o.jobs < 1)
    throw InputError("--jobs: expected an integer >= 1, found " + std::to_string(o.jobs));
  if (o.jobs > 1 && !o.client.cassette.empty() && o.client.record_mode != vlm::RecordMode::kNone) {
    throw InputError("--jobs " + std::to_string(o.jobs) +
                     ": a cassette that is being recorded needs --jobs 1 (one writer); replay "
                     "(--record-mode none) may use any number of jobs");
  }
  const std::string backend = o.env_override.empty() ? grid.env : o.env_override;
  const std::unique_ptr<loop::EnvironmentFactory> env =
      MakeEnvironmentFactory(backend, o.physics, o.reuse_executions);

  const std::vector<WorkUnit> all = ExpandGrid(grid, library);
  const std::vector<WorkUnit> units = SelectShard(all, o.shard);
  AblateSummary summary;
  summary.grid_units = static_cast<int>(all.size());
  summary.shard_units = static_cast<int>(units.size());

  // the database: new, or resumed after checking it is this grid's
  const bool exists = std::filesystem::exists(o.out / store::kDatabaseFile);
  if (exists && !o.resume) {
    throw InputError(o.out.string() +
                     ": a run database exists already; pass --resume to "
                     "continue it or choose another --out");
  }
  // every VLM's client now (a missing API key, a missing cassette), before the database exists;
  // and the input hashes each VLM's episodes record
  std::map<std::string, std::unique_ptr<loop::VlmModelFactory>> checked;
  std::map<std::string, loop::InputHashes> inputs;
  for (const std::string& vlm : grid.vlms) {
    checked[vlm] = MakeModels(grid, vlm, o.client);
    loop::InputHashes& in = inputs[vlm];
    in = loop::PromptInputs(checked[vlm]->PromptHashes());
    in.merge(loop::VlmInputs(vlm, VlmConfigFile(grid)));
    in.merge(loop::EnvironmentInputs(backend));
    // the skills' physics mode changes executions: a resume in another mode is refused
    if (backend == "mujoco") in["physics"] = o.physics;
  }
  const loop::VlmModelFactory& sample = *checked.at(grid.vlms.front());
  store::Store db = exists ? store::Store::Open(o.out)
                           : store::Store::Create(o.out, MakeRun(grid, o, backend, sample));
  std::set<std::string> completed;
  std::map<std::string, int> continued;  // episode key -> steps kept
  if (exists) {
    const auto runs = db.Runs();
    if (!runs.empty() && runs.front().grid_hash != GridHash(grid)) {
      throw InputError(o.out.string() + ": the run was made with another grid (hash " +
                       runs.front().grid_hash.substr(0, 12) + "), not " + grid.file.string() +
                       " (hash " + GridHash(grid).substr(0, 12) + ")");
    }
    std::vector<store::EpisodeRecord> rows;
    for (const WorkUnit& u : units) {
      loop::EpisodeRunner runner(CellConfig(grid, u, inputs.at(u.vlm)), *env, *checked.at(u.vlm),
                                 nullptr);
      rows.push_back(runner.EpisodeRow(*u.scenario));
    }
    const loop::ResumePlan plan = loop::PlanResume(db, rows, o.replay_changed, o.out);
    summary.discarded = plan.discarded;
    summary.continued = static_cast<int>(plan.continued.size());
    summary.replayed_changed = plan.replayed_changed;
    completed = plan.completed;
    continued = plan.continued;
  }
  summary.run_id = db.Runs().empty() ? grid.name : db.Runs().front().run_id;

  // the order of play: each worker takes a trial group (one seed, experiment and scenario under
  // every configuration of the grid) and plays its episodes one after another, so that what the
  // configurations share is in the environments' memo when the next one needs it
  // (loop::MujocoEnvironmentFactory) and two workers do not play it at once; results do not
  // depend on the order
  std::vector<std::vector<std::size_t>> groups;
  {
    std::map<std::tuple<std::uint64_t, const Experiment*, const loop::Scenario*>, std::size_t> of;
    for (std::size_t i = 0; i < units.size(); ++i) {
      const WorkUnit& u = units[i];
      auto [it, fresh] =
          of.emplace(std::make_tuple(u.seed, u.experiment, u.scenario), groups.size());
      if (fresh) groups.emplace_back();
      groups[it->second].push_back(i);
    }
  }

  // progress bookkeeping
  int steps_total = 0;
  for (const WorkUnit& u : units) steps_total += u.scenario->JudgedSteps();
  std::mutex mu;
  int done = 0, steps_done = 0, steps_played = 0;
  std::atomic<std::size_t> next{0};

  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  using Models = std::map<std::string, std::unique_ptr<loop::VlmModelFactory>>;
  auto play = [&](Models& models, const WorkUnit& u) {
    if ((o.stop && o.stop->load()) || failed.load()) return;
    auto& factory = models[u.vlm];
    if (!factory) factory = MakeModels(grid, u.vlm, o.client);
    loop::EpisodeRunner runner(CellConfig(grid, u, inputs.at(u.vlm)), *env, *factory, &db);
    const std::string key = runner.EpisodeRow(*u.scenario).Key();
    loop::EpisodeResult r;
    const bool skip = completed.count(key) > 0;
    if (!skip) r = runner.Run(*u.scenario, loop::ContinuationOf(db, continued, key));
    std::lock_guard<std::mutex> lock(mu);
    const int steps = u.scenario->JudgedSteps();
    ++done;
    steps_done += steps;
    Progress p;
    if (skip) {
      ++summary.skipped;
      p.outcome = "skipped";
    } else {
      ++summary.played;
      steps_played += steps;
      summary.steps += r.steps;
      summary.steps_success += r.steps_success;
      if (r.outcome == store::Outcome::kInfraError) {
        ++summary.infra_errors;
        ++summary.infra_reasons[r.error.substr(0, 200)];
      }
      p.outcome = store::OutcomeName(r.outcome);
      p.steps = r.steps;
      p.steps_success = r.steps_success;
    }
    p.done = done;
    p.total = static_cast<int>(units.size());
    p.steps_done = steps_done;
    p.steps_total = steps_total;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
    p.eta_s = steps_played > 0 ? p.elapsed_s / steps_played * (steps_total - steps_done) : NAN;
    p.unit = &u;
    if (progress) progress(p);
  };
  auto work = [&]() {
    Models models;
    for (;;) {
      const std::size_t g = next.fetch_add(1);
      if (g >= groups.size()) return;
      for (std::size_t i : groups[g]) play(models, units[i]);
      if ((o.stop && o.stop->load()) || failed.load()) return;
    }
  };
  // an exception (a scenario the world cannot play, a bad configuration) stops every worker
  // and is rethrown once they have finished their episodes
  auto worker = [&]() {
    try {
      work();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu);
      if (!failure) failure = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < o.jobs; ++t) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);

  summary.interrupted = done < static_cast<int>(units.size());
  if (const auto* mujoco = dynamic_cast<const loop::MujocoEnvironmentFactory*>(env.get())) {
    const loop::ReuseCounts executions = mujoco->ExecutionCounts();
    summary.executions_run = executions.made;
    summary.executions_reused = executions.reused;
    const loop::ReuseCounts captures = mujoco->CaptureCounts();
    summary.captures_made = captures.made;
    summary.captures_reused = captures.reused;
  }
  summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace replanbench::ablate
