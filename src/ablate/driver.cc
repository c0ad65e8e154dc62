#include "replanbench/ablate/driver.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <tuple>

#include "replanbench/ablate/workers.h"
#include "replanbench/common/check.h"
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

// CPU time of the calling thread, s
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// one grid of the process: its units, models, database, resume plan and summary
struct Part {
  const Grid* grid = nullptr;
  AblateOptions o;  // the shared options with this grid's run directory
  std::vector<WorkUnit> all, units;
  const loop::EnvironmentFactory* env = nullptr;
  CheckedVlms vlms;
  std::optional<store::Store> db;
  loop::ResumePlan plan;
  AblateSummary summary;
};

// an episode of the session: (part, unit index in that part)
using UnitRef = std::pair<std::size_t, std::size_t>;

// the order of play: each worker takes a trial group (one seed and scenario under every
// configuration of every grid) and plays its episodes one after another, so that what the
// configurations share is in the environments' memo when the next one needs it
// (env::MemoEnvironmentFactory) and two workers do not play it at once; the groups come in the
// first grid's order, those it lacks after them; results do not depend on the order
std::vector<std::vector<UnitRef>> TrialGroups(const std::vector<Part>& parts) {
  std::vector<std::vector<UnitRef>> groups;
  std::map<std::tuple<std::uint64_t, std::string, std::string>, std::size_t> of;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    for (std::size_t i = 0; i < parts[p].units.size(); ++i) {
      const WorkUnit& u = parts[p].units[i];
      auto [it, fresh] =
          of.emplace(std::make_tuple(u.seed, u.scenario->file, u.scenario->id), groups.size());
      if (fresh) groups.emplace_back();
      groups[it->second].emplace_back(p, i);
    }
  }
  return groups;
}

// the episodes of one session, played by the workers
class Session {
 public:
  Session(std::vector<Part>& parts, const std::function<void(const Progress&)>& progress)
      : parts_(parts), progress_(progress), groups_(TrialGroups(parts)), start_(Clock::now()) {
    for (const Part& part : parts) {
      units_total_ += static_cast<int>(part.units.size());
      for (const WorkUnit& u : part.units) steps_total_ += u.scenario->JudgedSteps();
    }
  }

  // one worker: trial groups until none is left, the run is stopped or another worker failed
  void Work() {
    Models models;
    for (;;) {
      const std::size_t g = next_.fetch_add(1);
      if (g >= groups_.size()) return;
      for (const auto& [p, i] : groups_[g]) Play(models, p, parts_[p].units[i]);
      if (Stopped()) return;
    }
  }

  std::atomic<bool>& failed() { return failed_; }
  int done(std::size_t part) const { return done_.count(part) ? done_.at(part) : 0; }

 private:
  using Models = std::map<UnitRef, std::unique_ptr<loop::VlmModelFactory>>;

  bool Stopped() const {
    const AblateOptions& o = parts_.front().o;
    return (o.stop && o.stop->load()) || failed_.load();
  }

  void Play(Models& models, std::size_t p, const WorkUnit& u) {
    if (Stopped()) return;
    Part& part = parts_[p];
    // one model factory per grid and VLM: two grids may resolve one name differently
    const std::size_t vlm_index =
        std::find(part.grid->vlms.begin(), part.grid->vlms.end(), u.vlm) - part.grid->vlms.begin();
    auto& factory = models[{p, vlm_index}];
    if (!factory) factory = MakeModels(*part.grid, u.vlm, part.o.client);
    loop::EpisodeRunner runner(CellConfig(*part.grid, u, part.vlms.inputs.at(u.vlm)), *part.env,
                               *factory, &*part.db);
    const std::string key = runner.EpisodeRow(*u.scenario).Key();
    loop::EpisodeResult r;
    const bool skip = part.plan.completed.count(key) > 0;
    const double cpu_start = ThreadCpuSeconds();
    if (!skip)
      r = runner.Run(*u.scenario, loop::ContinuationOf(*part.db, part.plan.continued, key));
    Count(p, u, skip, r, ThreadCpuSeconds() - cpu_start);
  }

  void Count(std::size_t part, const WorkUnit& u, bool skip, const loop::EpisodeResult& r,
             double cpu_s) {
    std::lock_guard<std::mutex> lock(mu_);
    AblateSummary& summary = parts_[part].summary;
    summary.cpu_s += cpu_s;
    const int steps = u.scenario->JudgedSteps();
    ++done_[part];
    ++done_all_;
    steps_done_ += steps;
    Progress p;
    if (skip) {
      ++summary.skipped;
      p.outcome = "skipped";
    } else {
      ++summary.played;
      steps_played_ += steps;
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
    p.done = done_all_;
    p.total = units_total_;
    p.steps_done = steps_done_;
    p.steps_total = steps_total_;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - start_).count();
    p.eta_s = steps_played_ > 0 ? p.elapsed_s / steps_played_ * (steps_total_ - steps_done_) : NAN;
    p.unit = &u;
    p.grid = parts_[part].grid;
    if (progress_) progress_(p);
  }

  std::vector<Part>& parts_;
  const std::function<void(const Progress&)>& progress_;
  const std::vector<std::vector<UnitRef>> groups_;
  const Clock::time_point start_;
  std::mutex mu_;
  std::map<std::size_t, int> done_;
  int done_all_ = 0, units_total_ = 0, steps_done_ = 0, steps_played_ = 0, steps_total_ = 0;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> failed_{false};
};

// a grid's part: its units (this shard), its database, new or resumed after checking it is
// this grid's
void OpenPart(const GridJob& job, const AblateOptions& o, const loop::EnvironmentFactory& env,
              Part* part) {
  part->grid = job.grid;
  part->o = o;
  part->o.out = job.out;
  part->env = &env;
  part->all = ExpandGrid(*job.grid, *job.library);
  part->units = SelectShard(part->all, o.shard);
  AblateSummary& summary = part->summary;
  summary.grid_units = static_cast<int>(part->all.size());
  summary.shard_units = static_cast<int>(part->units.size());
  const bool exists = std::filesystem::exists(job.out / store::kDatabaseFile);
  if (exists && !o.resume) {
    throw InputError(job.out.string() +
                     ": a run database exists already; pass --resume to "
                     "continue it or choose another --out");
  }
  part->vlms = CheckVlms(*job.grid, part->o, env);
  const loop::VlmModelFactory& sample = *part->vlms.models.at(job.grid->vlms.front());
  part->db.emplace(exists
                       ? store::Store::Open(job.out)
                       : store::Store::Create(job.out, MakeRun(*job.grid, part->o, env, sample)));
  if (exists) {
    part->plan = PlanGridResume(*job.grid, part->o, part->units, env, part->vlms, *part->db);
    summary.discarded = part->plan.discarded;
    summary.continued = static_cast<int>(part->plan.continued.size());
    summary.replayed_changed = part->plan.replayed_changed;
  }
  summary.run_id = part->db->Runs().empty() ? job.grid->name : part->db->Runs().front().run_id;
}

}  // namespace

std::vector<AblateSummary> RunAblations(const std::vector<GridJob>& jobs, const AblateOptions& o,
                                        const std::function<void(const Progress&)>& progress) {
  const auto start = Clock::now();
  RB_CHECK(!jobs.empty());
  if (o.jobs < 1)
    throw InputError("--jobs: expected an integer >= 1, found " + std::to_string(o.jobs));
  if (o.jobs > 1 && !o.client.cassette.empty() && o.client.record_mode != vlm::RecordMode::kNone) {
    throw InputError("--jobs " + std::to_string(o.jobs) +
                     ": a cassette that is being recorded needs --jobs 1 (one writer); replay "
                     "(--record-mode none) may use any number of jobs");
  }
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (std::filesystem::weakly_canonical(jobs[i].out) ==
          std::filesystem::weakly_canonical(jobs[k].out)) {
        throw InputError("--out " + jobs[i].out.string() + ": given for " +
                         jobs[k].grid->file.string() + " and " + jobs[i].grid->file.string() +
                         "; each grid needs its own run directory");
      }
    }
  }
  // one environment factory per world backend, shared by the grids (and so its memo)
  std::map<env::EnvKind, std::unique_ptr<loop::EnvironmentFactory>> envs;
  std::vector<Part> parts(jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    env::EnvironmentOptions world = o.world;
    world.kind = o.env_override.value_or(jobs[i].grid->env);
    auto& env = envs[world.kind];
    if (!env) env = env::MakeEnvironmentFactory(world);
    OpenPart(jobs[i], o, *env, &parts[i]);
  }

  // an exception (a scenario the world cannot play, a bad configuration) stops every worker
  // and is rethrown once they have finished their episodes
  Session session(parts, progress);
  RunWorkers(
      o.jobs, [&](int) { session.Work(); }, session.failed());

  loop::ReuseCounts executions, captures;
  for (const auto& [kind, env] : envs) {
    executions.made += env->ExecutionCounts().made;
    executions.reused += env->ExecutionCounts().reused;
    captures.made += env->CaptureCounts().made;
    captures.reused += env->CaptureCounts().reused;
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  std::vector<AblateSummary> out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    AblateSummary s = parts[i].summary;
    s.interrupted = session.done(i) < static_cast<int>(parts[i].units.size());
    s.executions_run = executions.made;
    s.executions_reused = executions.reused;
    s.captures_made = captures.made;
    s.captures_reused = captures.reused;
    s.wall_s = wall_s;
    out.push_back(std::move(s));
  }
  return out;
}

AblateSummary RunAblation(const Grid& grid, const ScenarioLibrary& library, const AblateOptions& o,
                          const std::function<void(const Progress&)>& progress) {
  return RunAblations({GridJob{&grid, &library, o.out}}, o, progress).front();
}

}  // namespace replanbench::ablate
