#include "replanbench/ablate/driver.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include "replanbench/ablate/workers.h"
#include "replanbench/common/error.h"
#include "replanbench/common/provenance.h"
#include "replanbench/loop/episode_runner.h"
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

store::RunRecord MakeRun(const Grid& grid, const AblateOptions& o,
                         const loop::EnvironmentFactory& environments,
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
  prov["env_backend"] = environments.Backend();
  for (const auto& [name, value] : environments.Settings()) prov[name] = value;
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

namespace {

// every VLM's model factory, made once before the database exists (a missing API key, a missing
// cassette), and the input hashes each VLM's episodes record
struct CheckedVlms {
  std::map<std::string, std::unique_ptr<loop::VlmModelFactory>> models;
  std::map<std::string, loop::InputHashes> inputs;
};

CheckedVlms CheckVlms(const Grid& grid, const AblateOptions& o,
                      const loop::EnvironmentFactory& environments) {
  CheckedVlms c;
  for (const std::string& vlm : grid.vlms) {
    c.models[vlm] = MakeModels(grid, vlm, o.client);
    loop::InputHashes& in = c.inputs[vlm];
    in = loop::PromptInputs(c.models[vlm]->PromptHashes());
    in.merge(loop::VlmInputs(vlm, VlmConfigFile(grid)));
    // the model file and the physics mode: a resume in another mode is refused
    in.merge(environments.Inputs());
  }
  return c;
}

// the resume plan of an existing database, after checking it is this grid's
loop::ResumePlan PlanGridResume(const Grid& grid, const AblateOptions& o,
                                const std::vector<WorkUnit>& units,
                                const loop::EnvironmentFactory& environments,
                                const CheckedVlms& vlms, store::Store& db) {
  const auto runs = db.Runs();
  if (!runs.empty() && runs.front().grid_hash != GridHash(grid)) {
    throw InputError(o.out.string() + ": the run was made with another grid (hash " +
                     runs.front().grid_hash.substr(0, 12) + "), not " + grid.file.string() +
                     " (hash " + GridHash(grid).substr(0, 12) + ")");
  }
  std::vector<store::EpisodeRecord> rows;
  for (const WorkUnit& u : units) {
    loop::EpisodeRunner runner(CellConfig(grid, u, vlms.inputs.at(u.vlm)), environments,
                               *vlms.models.at(u.vlm), nullptr);
    rows.push_back(runner.EpisodeRow(*u.scenario));
  }
  return loop::PlanResume(db, rows, o.replay_changed, o.out);
}

// the order of play: each worker takes a trial group (one seed, experiment and scenario under
// every configuration of the grid) and plays its episodes one after another, so that what the
// configurations share is in the environments' memo when the next one needs it
// (env::MemoEnvironmentFactory) and two workers do not play it at once; results do not depend
// on the order
std::vector<std::vector<std::size_t>> TrialGroups(const std::vector<WorkUnit>& units) {
  std::vector<std::vector<std::size_t>> groups;
  std::map<std::tuple<std::uint64_t, const Experiment*, const loop::Scenario*>, std::size_t> of;
  for (std::size_t i = 0; i < units.size(); ++i) {
    const WorkUnit& u = units[i];
    auto [it, fresh] = of.emplace(std::make_tuple(u.seed, u.experiment, u.scenario), groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(i);
  }
  return groups;
}

// the episodes of one session, played by the workers
class Session {
 public:
  Session(const Grid& grid, const AblateOptions& o, const std::vector<WorkUnit>& units,
          const loop::EnvironmentFactory& environments, const CheckedVlms& vlms, store::Store& db,
          const loop::ResumePlan& plan, const std::function<void(const Progress&)>& progress,
          AblateSummary& summary)
      : grid_(grid),
        o_(o),
        units_(units),
        environments_(environments),
        vlms_(vlms),
        db_(db),
        plan_(plan),
        progress_(progress),
        summary_(summary),
        groups_(TrialGroups(units)),
        start_(Clock::now()) {
    for (const WorkUnit& u : units) steps_total_ += u.scenario->JudgedSteps();
  }

  // one worker: trial groups until none is left, the run is stopped or another worker failed
  void Work() {
    Models models;
    for (;;) {
      const std::size_t g = next_.fetch_add(1);
      if (g >= groups_.size()) return;
      for (std::size_t i : groups_[g]) Play(models, units_[i]);
      if (Stopped()) return;
    }
  }

  std::atomic<bool>& failed() { return failed_; }
  int done() const { return done_; }

 private:
  using Models = std::map<std::string, std::unique_ptr<loop::VlmModelFactory>>;

  bool Stopped() const { return (o_.stop && o_.stop->load()) || failed_.load(); }

  void Play(Models& models, const WorkUnit& u) {
    if (Stopped()) return;
    auto& factory = models[u.vlm];
    if (!factory) factory = MakeModels(grid_, u.vlm, o_.client);
    loop::EpisodeRunner runner(CellConfig(grid_, u, vlms_.inputs.at(u.vlm)), environments_,
                               *factory, &db_);
    const std::string key = runner.EpisodeRow(*u.scenario).Key();
    loop::EpisodeResult r;
    const bool skip = plan_.completed.count(key) > 0;
    if (!skip) r = runner.Run(*u.scenario, loop::ContinuationOf(db_, plan_.continued, key));
    Count(u, skip, r);
  }

  void Count(const WorkUnit& u, bool skip, const loop::EpisodeResult& r) {
    std::lock_guard<std::mutex> lock(mu_);
    const int steps = u.scenario->JudgedSteps();
    ++done_;
    steps_done_ += steps;
    Progress p;
    if (skip) {
      ++summary_.skipped;
      p.outcome = "skipped";
    } else {
      ++summary_.played;
      steps_played_ += steps;
      summary_.steps += r.steps;
      summary_.steps_success += r.steps_success;
      if (r.outcome == store::Outcome::kInfraError) {
        ++summary_.infra_errors;
        ++summary_.infra_reasons[r.error.substr(0, 200)];
      }
      p.outcome = store::OutcomeName(r.outcome);
      p.steps = r.steps;
      p.steps_success = r.steps_success;
    }
    p.done = done_;
    p.total = static_cast<int>(units_.size());
    p.steps_done = steps_done_;
    p.steps_total = steps_total_;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - start_).count();
    p.eta_s = steps_played_ > 0 ? p.elapsed_s / steps_played_ * (steps_total_ - steps_done_) : NAN;
    p.unit = &u;
    if (progress_) progress_(p);
  }

  const Grid& grid_;
  const AblateOptions& o_;
  const std::vector<WorkUnit>& units_;
  const loop::EnvironmentFactory& environments_;
  const CheckedVlms& vlms_;
  store::Store& db_;
  const loop::ResumePlan& plan_;
  const std::function<void(const Progress&)>& progress_;
  AblateSummary& summary_;
  const std::vector<std::vector<std::size_t>> groups_;
  const Clock::time_point start_;
  std::mutex mu_;
  int done_ = 0, steps_done_ = 0, steps_played_ = 0, steps_total_ = 0;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> failed_{false};
};

}  // namespace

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
  env::EnvironmentOptions world = o.world;
  world.kind = o.env_override.value_or(grid.env);
  const std::unique_ptr<loop::EnvironmentFactory> env = env::MakeEnvironmentFactory(world);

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
  const CheckedVlms vlms = CheckVlms(grid, o, *env);
  const loop::VlmModelFactory& sample = *vlms.models.at(grid.vlms.front());
  store::Store db = exists ? store::Store::Open(o.out)
                           : store::Store::Create(o.out, MakeRun(grid, o, *env, sample));
  loop::ResumePlan plan;
  if (exists) {
    plan = PlanGridResume(grid, o, units, *env, vlms, db);
    summary.discarded = plan.discarded;
    summary.continued = static_cast<int>(plan.continued.size());
    summary.replayed_changed = plan.replayed_changed;
  }
  summary.run_id = db.Runs().empty() ? grid.name : db.Runs().front().run_id;

  // an exception (a scenario the world cannot play, a bad configuration) stops every worker
  // and is rethrown once they have finished their episodes
  Session session(grid, o, units, *env, vlms, db, plan, progress, summary);
  RunWorkers(
      o.jobs, [&](int) { session.Work(); }, session.failed());

  summary.interrupted = session.done() < static_cast<int>(units.size());
  const loop::ReuseCounts executions = env->ExecutionCounts();
  summary.executions_run = executions.made;
  summary.executions_reused = executions.reused;
  const loop::ReuseCounts captures = env->CaptureCounts();
  summary.captures_made = captures.made;
  summary.captures_reused = captures.reused;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace replanbench::ablate
