// replanbench ablate: a grid of VLM configurations x correction configurations x scenario sets
// x seeds, played into one results database.
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "replanbench/ablate/driver.h"
#include "replanbench/ablate/grid.h"
#include "replanbench/ablate/plan.h"
#include "replanbench/common/error.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/env/registry.h"
#include "replanbench/vlm/throttle.h"

namespace replanbench::cli {
namespace {

struct AblateCliOptions {
  std::vector<std::string> grids;  // --grid, one or more
  std::vector<std::string> outs;   // --out, one per grid
  std::string grid;                // the grid of this summary
  std::string out;                 // its run directory
  bool resume = false;
  bool replay_changed = false;
  int jobs = 1;
  std::string shard = "0/1";
  std::string env;
  std::vector<std::uint64_t> seeds;
  std::string physics = "hybrid";
  bool no_reuse = false;
  std::string cassette;
  std::string record_mode = "none";
  std::string dump_requests;
  bool quiet = false;
  bool plan = false;
  int max_in_flight = 0;
  ablate::PlanLimits limits;
};

// --env, when given (the grid's env otherwise)
std::optional<env::EnvKind> EnvOverride(const AblateCliOptions& c) {
  if (c.env.empty()) return std::nullopt;
  return env::ParseEnvKindOrThrow(c.env, "--env");
}

// the command line's checks, before anything is played (--plan runs them too)
void CheckOptions(const AblateCliOptions& c, ablate::Grid* grid) {
  if (!c.seeds.empty()) {
    for (std::size_t i = 0; i < c.seeds.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (c.seeds[j] == c.seeds[i]) {
          throw InputError("--seeds: seed " + std::to_string(c.seeds[i]) + " is given twice");
        }
      }
    }
    grid->seeds = c.seeds;
  }
  if (c.max_in_flight < 0) {
    throw InputError("--max-in-flight: expected an integer >= 0, found " +
                     std::to_string(c.max_in_flight));
  }
  if (c.jobs < 1) {
    throw InputError("--jobs: expected an integer >= 1, found " + std::to_string(c.jobs));
  }
  EnvOverride(c);
  env::ParsePhysicsOrThrow(c.physics, "--physics");
  if (!(c.limits.warn_cost_usd >= 0) || !(c.limits.warn_hours >= 0)) {
    throw InputError("--warn-cost-usd / --warn-hours: expected numbers >= 0");
  }
}

Exit PrintPlan(const AblateCliOptions& c, const ablate::Grid& grid,
               const ablate::ScenarioLibrary& library) {
  ablate::PlanOptions options;
  options.jobs = c.jobs;
  options.max_in_flight = c.max_in_flight;
  options.env = EnvOverride(c).value_or(grid.env);
  options.physics = env::ParsePhysicsOrThrow(c.physics, "--physics");
  options.reuse = !c.no_reuse;
  options.cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const ablate::Plan plan = ablate::MakePlan(grid, library, options);
  std::printf("%s", ablate::FormatPlan(plan).c_str());
  for (const std::string& w : ablate::PlanWarnings(plan, c.limits)) {
    std::printf("%s\n", w.c_str());
    std::fprintf(stderr, "%s\n", w.c_str());
  }
  return Exit::kDone;
}

ablate::AblateOptions MakeAblateOptions(const AblateCliOptions& c, const ablate::Shard& shard) {
  ablate::AblateOptions o;
  o.resume = c.resume;
  o.replay_changed = c.replay_changed;
  o.jobs = c.jobs;
  o.shard = shard;
  o.env_override = EnvOverride(c);
  o.world.physics = env::ParsePhysicsOrThrow(c.physics, "--physics");
  o.world.reuse = !c.no_reuse;
  o.client.dump_requests_dir = c.dump_requests;
  if (!c.cassette.empty()) {
    o.client.cassette = c.cassette;
    const std::optional<vlm::RecordMode> mode = vlm::ParseRecordMode(c.record_mode);
    if (!mode) {
      throw InputError("--record-mode: expected one of none, once, new_episodes, all, found \"" +
                       c.record_mode + "\"");
    }
    o.client.record_mode = *mode;
  }
  return o;
}

Exit PrintAblateSummary(const AblateCliOptions& c, const ablate::AblateSummary& s) {
  std::printf(
      "ablate: %d episode(s) played, %d skipped (complete), %d continued from their "
      "first open step, %d replayed (inputs changed), %d infrastructure error(s); steps "
      "%d, successful %d; wall %s; its episodes' CPU time %.1f s\n",
      s.played, s.skipped, s.continued, s.replayed_changed, s.infra_errors, s.steps,
      s.steps_success, ablate::FormatDuration(s.wall_s).c_str(), s.cpu_s);
  if (s.executions_run + s.executions_reused > 0) {
    std::printf(
        "ablate: executions: %ld played, %ld taken over from the same trial under another "
        "configuration (same start state, selection, fault and seeds; --no-reuse plays "
        "each)\n",
        s.executions_run, s.executions_reused);
    std::printf(
        "ablate: captures: %ld rendered, %ld taken over (same state, lighting, camera and "
        "target)\n",
        s.captures_made, s.captures_reused);
  }
  if (s.interrupted) {
    std::printf(
        "ablate: interrupted; every finished step is in %s/run.sqlite. Continue with:\n"
        "  replanbench ablate --grid %s --out %s --resume\n",
        c.out.c_str(), c.grid.c_str(), c.out.c_str());
    return Exit::kInterrupted;
  }
  std::printf("ablate: database %s/run.sqlite; tables: replanbench report --db %s --out DIR\n",
              c.out.c_str(), c.out.c_str());
  if (s.infra_errors > 0) {
    std::fprintf(stderr,
                 "ablate: %d episode(s) ended in infrastructure errors; they are not results "
                 "(the report leaves them out) and --resume plays them again:\n",
                 s.infra_errors);
    for (const auto& [why, n] : s.infra_reasons) {
      std::fprintf(stderr, "  %d x %s\n", n, why.c_str());
    }
    return Exit::kInfrastructure;
  }
  return Exit::kDone;
}

Exit RunAblate(const AblateCliOptions& c) {
  if (!c.outs.empty() && c.outs.size() != c.grids.size()) {
    throw InputError("--out: given " + std::to_string(c.outs.size()) + " time(s) for " +
                     std::to_string(c.grids.size()) +
                     " --grid(s); expected one run directory "
                     "per grid, in the same order");
  }
  // everything a run would refuse, --plan refuses too
  std::vector<ablate::Grid> grids;
  std::vector<ablate::ScenarioLibrary> libraries;
  for (const std::string& file : c.grids) {
    grids.push_back(ablate::LoadGrid(file));
    CheckOptions(c, &grids.back());
    libraries.push_back(ablate::LoadScenarioLibrary(grids.back()));
  }
  const ablate::Shard shard = ablate::ParseShard(c.shard);
  if (c.plan) {
    Exit exit = Exit::kDone;
    for (std::size_t i = 0; i < grids.size(); ++i) exit = PrintPlan(c, grids[i], libraries[i]);
    return exit;
  }
  if (c.outs.empty()) throw InputError("--out: required unless --plan");
  vlm::SetMaxInFlight(c.max_in_flight);
  ablate::AblateOptions o = MakeAblateOptions(c, shard);
  o.stop = StopOnSignals();

  std::vector<ablate::GridJob> jobs;
  for (std::size_t i = 0; i < grids.size(); ++i) {
    const ablate::Grid& grid = grids[i];
    jobs.push_back({&grid, &libraries[i], c.outs[i]});
    const auto units = ablate::ExpandGrid(grid, libraries[i]);
    bool synthetic = false;
    for (const auto& v : grid.vlms) synthetic |= SplitVlmSpec(v).kind == VlmSpecKind::kSynthetic;
    std::printf(
        "ablate: grid %s (%s): %zu VLM configuration(s) x %zu experiment(s) x %zu seed(s) "
        "= %zu episodes; shard %d/%d; %d job(s); env %s -> %s\n",
        grid.name.c_str(), c.grids[i].c_str(), grid.vlms.size(), grid.experiments.size(),
        grid.seeds.size(), units.size(), o.shard.index, o.shard.count, o.jobs,
        env::EnvKindName(o.env_override.value_or(grid.env)), c.outs[i].c_str());
    if (synthetic) {
      std::printf(
          "ablate: synthetic models (synthetic:PROFILE) give SYNTHETIC results, labelled "
          "so in the database and the report\n");
    }
  }
  if (grids.size() > 1) {
    std::printf(
        "ablate: %zu grids in one process: each into its own database, the same rows as "
        "alone; executions and captures they share are played once\n",
        grids.size());
  }
  std::fflush(stdout);
  auto progress = [&](const ablate::Progress& p) {
    if (c.quiet && p.done != p.total && p.done % 50 != 0) return;
    std::printf("[%4d/%d %5.1f%%] %-26s %-25s %-8s %-16s %d/%d steps | %s elapsed, ETA %s\n",
                p.done, p.total, 100.0 * p.steps_done / std::max(1, p.steps_total),
                p.unit->scenario->id.c_str(), p.unit->vlm.c_str(),
                loop::CorrectionsName(p.unit->corrections), p.outcome.c_str(), p.steps_success,
                p.steps, ablate::FormatDuration(p.elapsed_s).c_str(),
                ablate::FormatDuration(p.eta_s).c_str());
    std::fflush(stdout);
  };
  const auto summaries = ablate::RunAblations(jobs, o, progress);
  // the worst exit of the grids: interrupted, then infrastructure errors
  Exit exit = Exit::kDone;
  for (std::size_t i = 0; i < grids.size(); ++i) {
    AblateCliOptions one = c;
    one.grid = c.grids[i];
    one.out = c.outs[i];
    const Exit e = PrintAblateSummary(one, summaries[i]);
    if (e == Exit::kInterrupted || (e == Exit::kInfrastructure && exit == Exit::kDone)) exit = e;
  }
  return exit;
}

}  // namespace

void AddAblateCommand(CLI::App& app) {
  auto o = std::make_shared<AblateCliOptions>();
  auto* sub = app.add_subcommand(
      "ablate",
      "Run an ablation grid (VLM configurations x correction configurations x scenario sets x "
      "seeds, grids/README.md) through the episode runner into one results database, with "
      "progress and an ETA. Interrupt with Ctrl-C: finished steps are kept; --resume continues. "
      "grids/paper.json is the paper's evaluation (Tables 1 and 3, the adversarial checks).");
  sub->add_option("--grid", o->grids,
                  "grid file (JSON), e.g. grids/paper.json; repeat it to play several grids in "
                  "one process, each into its own --out (what they share is played once)")
      ->required();
  sub->add_option("--out", o->outs,
                  "run directory (run.sqlite + images/), one per --grid in the same order; not "
                  "needed with --plan");
  sub->add_flag("--plan", o->plan,
                "run nothing: print per VLM configuration the model calls, expected tokens, cost "
                "(the grid's pricing) and wall time at --jobs / --max-in-flight (estimates)");
  sub->add_option("--warn-cost-usd", o->limits.warn_cost_usd,
                  "--plan: warn when the expected cost is above this many US dollars")
      ->capture_default_str();
  sub->add_option("--warn-hours", o->limits.warn_hours,
                  "--plan: warn when the expected wall time is above this many hours")
      ->capture_default_str();
  sub->add_option("--max-in-flight", o->max_in_flight,
                  "process-wide limit on concurrent model requests (0 = no limit); per-"
                  "configuration limits are the VLM configuration's max_concurrent, rpm, tpm")
      ->capture_default_str();
  sub->add_flag("--resume", o->resume,
                "continue an interrupted run in OUT: incomplete episodes are replayed, complete "
                "ones skipped; the grid must be the same");
  sub->add_flag("--replay-changed", o->replay_changed,
                "with --resume: play again the recorded episodes whose inputs (scenario, "
                "prompts, profile, model files) changed, instead of refusing");
  sub->add_option("--jobs,-j", o->jobs, "episodes played in parallel threads")
      ->capture_default_str();
  sub->add_option("--shard", o->shard,
                  "K/N: play only shard K (0-based) of N; merge shard databases with "
                  "'replanbench merge'")
      ->capture_default_str();
  sub->add_option("--env", o->env, "override the grid's world backend: mujoco | kinematic");
  AddSeedsOption(sub, "--seeds", &o->seeds,
                 "override the grid's seeds, e.g. --seeds 0 for the paper's single pass with a "
                 "paid model (grids/paper.json runs seeds 0-4 for intervals over seeds)");
  sub->add_option("--physics", o->physics,
                  "mujoco: the skills' physics: hybrid (free-space transit kinematic, contact in "
                  "dynamics, resting "
                  "bystanders frozen) or full (dynamics throughout, for validation)")
      ->capture_default_str();
  sub->add_flag("--no-reuse", o->no_reuse,
                "mujoco: play every execution, even one already played in this run from the same "
                "start state with the same selection, fault and seeds (the results are the same; "
                "for validation)");
  auto* cassette =
      sub->add_option("--cassette", o->cassette, "record/replay cassette for every model call");
  sub->add_option("--record-mode", o->record_mode,
                  "none | once | new_episodes | all (needs --cassette)")
      ->capture_default_str()
      ->needs(cassette);
  sub->add_option("--dump-requests", o->dump_requests,
                  "write each request body as sent (without secrets) into this folder");
  sub->add_flag("--quiet", o->quiet, "one progress line per 50 episodes");
  sub->callback([o] { CommandExit() = RunAblate(*o); });
}

}  // namespace replanbench::cli
