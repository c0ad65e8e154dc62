// replanbench run: plays scenarios through Algorithm 1 and writes a results database.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <map>

#include "commands.h"
#include "replanbench/ablate/parallel_run.h"
#include "replanbench/common/error.h"
#include "replanbench/env/registry.h"
#include "replanbench/loop/episode_runner.h"
#include "replanbench/loop/resume.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"
#include "replanbench/vlm/throttle.h"

namespace replanbench::cli {
namespace {

struct RunOptions {
  std::string scenario;
  std::string vlm;
  std::string vlm_config;
  std::string corrections = "full";
  std::string cassette;
  std::string record_mode = "none";
  std::string out;
  std::uint64_t seed = 0;
  bool resume = false;
  bool replay_changed = false;
  std::string env = env::EnvKindName(env::EnvKind::kMujoco);
  bool high_quality = false;
  std::string physics = "hybrid";
  bool no_reuse = false;
  int funnel_samples = env::kPaperFunnelSamples;
  std::string after_failure = "end_episode";
  std::string unexecutable = "no_op";
  std::string before_image = "replace";
  bool external_sees_history = false;
  bool annotate_images = false;
  bool shuffle_candidates = false;
  bool occlusion_free = false;
  std::string variant = "paper";
  bool quiet = false;
  int jobs = 1;
  int max_in_flight = 0;
  std::string command_line;  // as given, for the resume hint
};

std::uintmax_t TreeBytes(const std::filesystem::path& dir) {
  std::uintmax_t total = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec)) total += e.file_size(ec);
  }
  return total;
}

template <class E>
E ParseOption(const std::string& flag, const std::string& value,
              std::optional<E> (*parse)(std::string_view), const char* allowed) {
  const std::optional<E> e = parse(value);
  if (!e) {
    throw InputError("--" + flag + ": expected one of " + allowed + ", found \"" + value + "\"");
  }
  return *e;
}

// infrastructure errors are not results: say how many and why, and exit 3
Exit ReportInfrastructureErrors(const std::vector<loop::EpisodeResult>& episodes,
                                const std::string& out) {
  std::map<std::string, int> why;
  int n = 0;
  for (const loop::EpisodeResult& e : episodes) {
    if (e.skipped || e.outcome != store::Outcome::kInfraError) continue;
    ++n;
    ++why[e.error.substr(0, 200)];
  }
  std::fprintf(stderr,
               "run: %d episode(s) ended in infrastructure errors; they are not results (the "
               "report leaves them out) and 'run ... --out %s --resume' plays them again:\n",
               n, out.c_str());
  for (const auto& [text, count] : why) std::fprintf(stderr, "  %d x %s\n", count, text.c_str());
  return Exit::kInfrastructure;
}

// the loop's options, each parsed at the edge
loop::RunConfig MakeRunConfig(const RunOptions& o) {
  loop::RunConfig config;
  config.seed = o.seed;
  config.variant = o.variant;
  config.loop.corrections = ParseOption<loop::Corrections>(
      "corrections", o.corrections, loop::ParseCorrections, "none, internal, external, full");
  config.loop.after_failure = ParseOption<loop::AfterFailure>(
      "after-failure", o.after_failure, loop::ParseAfterFailure, "end_episode, continue");
  config.loop.unexecutable = ParseOption<loop::Unexecutable>(
      "unexecutable", o.unexecutable, loop::ParseUnexecutable, "no_op, fail_step");
  config.loop.before_image =
      ParseOption<loop::BeforeImage>("before-image", o.before_image, loop::ParseBeforeImage,
                                     "replace, keep_initial, initial_only");
  config.loop.external_sees_history = o.external_sees_history;
  config.loop.annotate_images = o.annotate_images;
  config.loop.shuffle_candidates = o.shuffle_candidates;
  config.loop.occlusion_free_render = o.occlusion_free;
  return config;
}

// the model clients' options: the cassette, its record mode and the request limit
vlm::ClientOptions MakeClientOptions(const RunOptions& o) {
  vlm::ClientOptions client_options;
  client_options.seed = o.seed;
  if (!o.cassette.empty()) {
    client_options.cassette = o.cassette;
    client_options.record_mode = ParseOption<vlm::RecordMode>(
        "record-mode", o.record_mode, vlm::ParseRecordMode, "none, once, new_episodes, all");
  }
  if (o.jobs > 1 && !o.cassette.empty() && client_options.record_mode != vlm::RecordMode::kNone) {
    throw InputError("--jobs " + std::to_string(o.jobs) +
                     ": a cassette that is being recorded needs --jobs 1 (one writer); replay "
                     "(--record-mode none) may use any number of jobs");
  }
  if (o.max_in_flight < 0) {
    throw InputError("--max-in-flight: expected an integer >= 0, found " +
                     std::to_string(o.max_in_flight));
  }
  return client_options;
}

// the world: the simulated cell, or the physics-free stand-in
std::unique_ptr<loop::EnvironmentFactory> MakeEnvironments(const RunOptions& o) {
  env::EnvironmentOptions world;
  world.kind = env::ParseEnvKindOrThrow(o.env, "--env");
  world.physics = env::ParsePhysicsOrThrow(o.physics, "--physics");
  world.high_quality = o.high_quality;
  world.reuse = !o.no_reuse;
  if (o.funnel_samples < 1 || o.funnel_samples > 1000) {
    throw InputError("--funnel-samples: expected an integer in [1, 1000], found " +
                     std::to_string(o.funnel_samples));
  }
  world.funnel_samples = o.funnel_samples;
  return env::MakeEnvironmentFactory(world);
}

// the console summary: result steps apart from the steps of infrastructure-error episodes
Exit PrintSummary(const loop::RunSummary& summary, const RunOptions& o, bool interrupted) {
  std::map<std::string, int> outcomes;
  int steps = 0, success = 0, attempts = 0, calls = 0, episodes = 0, infra = 0, infra_steps = 0;
  int not_begun = 0, resumed_steps = 0;
  for (const loop::EpisodeResult& e : summary.episodes) {
    if (e.episode_key.empty()) ++not_begun;
    if (e.skipped || e.episode_key.empty()) continue;
    ++episodes;
    attempts += e.attempts;
    calls += e.model_calls;
    resumed_steps += e.resumed_steps;
    if (e.outcome == store::Outcome::kInfraError) {
      ++infra;
      infra_steps += e.steps;
      continue;
    }
    steps += e.steps;
    success += e.steps_success;
    for (const auto& [name, n] : e.step_outcomes) outcomes[name] += n;
  }
  std::printf(
      "summary: %d episode(s) played, %d skipped (complete), %d continued from their "
      "first open step (%d after an infrastructure error), %d replayed (inputs changed)\n",
      episodes, summary.skipped, summary.continued, summary.retried, summary.replayed_changed);
  if (not_begun > 0) std::printf("  %d episode(s) not begun (interrupted)\n", not_begun);
  if (resumed_steps > 0) {
    std::printf("  %d finished step(s) rebuilt from the database without model calls\n",
                resumed_steps);
  }
  std::printf("  steps %d, task success %d (%.1f%%; Algorithm 1 Success and the judge agrees)",
              steps, success, steps ? 100.0 * success / steps : 0.0);
  if (infra > 0) {
    std::printf("; %d step(s) ended in infrastructure errors (%d episode(s); not results)",
                infra_steps, infra);
  }
  std::printf("\n  step outcomes:");
  for (const auto& [name, n] : outcomes) std::printf(" %s %d", name.c_str(), n);
  std::printf("\n  attempts %d, model calls %d, infrastructure errors %d\n", attempts, calls,
              infra);
  const std::uintmax_t bytes = TreeBytes(o.out);
  std::printf("  wall %.2f s; database %s: %.1f KiB (%.1f KiB per step)\n", summary.wall_s,
              o.out.c_str(), bytes / 1024.0, steps ? bytes / 1024.0 / steps : 0.0);
  if (interrupted) {
    std::printf(
        "run: interrupted; every finished step is in %s/run.sqlite. Continue with the same "
        "command and --resume:\n  %s%s\n",
        o.out.c_str(), o.command_line.c_str(), o.resume ? "" : " --resume");
    return Exit::kInterrupted;
  }
  if (infra > 0) return ReportInfrastructureErrors(summary.episodes, o.out);
  return Exit::kDone;
}

Exit Run(const RunOptions& o) {
  namespace fs = std::filesystem;
  loop::RunConfig config = MakeRunConfig(o);
  // scenarios: a file or a folder; the set is named after the folder
  const fs::path scenario_path(o.scenario);
  const std::vector<loop::Scenario> scenarios = loop::LoadScenarios(scenario_path);
  fs::path set_dir = fs::is_directory(scenario_path) ? scenario_path : scenario_path.parent_path();
  config.scenario_set = fs::weakly_canonical(set_dir).filename().string();
  if (config.scenario_set.empty()) config.scenario_set = "scenarios";

  // models: one model factory (and so one client) per worker thread
  const vlm::ClientOptions client_options = MakeClientOptions(o);
  const vlm::VlmConfig vlm_config = vlm::ParseVlmSpec(o.vlm, o.vlm_config);
  vlm::SetMaxInFlight(o.max_in_flight);
  const vlm::PromptSet prompts = vlm::PromptSet::Load();
  auto make_models = [&]() -> std::unique_ptr<loop::ModelFactory> {
    return std::make_unique<loop::VlmModelFactory>(
        o.vlm, vlm::MakeClient(vlm_config, client_options), prompts);
  };
  const bool synthetic = vlm_config.provider == vlm::Provider::kSynthetic;

  const std::unique_ptr<loop::EnvironmentFactory> environments_owner = MakeEnvironments(o);
  const loop::EnvironmentFactory& environments = *environments_owner;
  // what every episode's results depend on besides its scenario and the prompts (resume.h)
  config.inputs = loop::VlmInputs(o.vlm, o.vlm_config);
  config.inputs.merge(environments.Inputs());

  std::printf(
      "run: %zu scenario(s) from %s, vlm %s%s, corrections %s, env %s, seed %llu, "
      "%d job(s) -> %s\n",
      scenarios.size(), o.scenario.c_str(), o.vlm.c_str(),
      synthetic ? " (synthetic: results are synthetic)" : "", o.corrections.c_str(),
      environments.Backend().c_str(), static_cast<unsigned long long>(o.seed), o.jobs,
      o.out.c_str());
  std::fflush(stdout);
  auto printer = [&](const loop::AttemptLine& l) {
    if (o.quiet) return;
    std::printf("%s s%d a%d | %s | choice %s | internal %s | external %s | judge %s\n",
                l.scenario_id.c_str(), l.step, l.attempt, l.instruction.c_str(), l.choice.c_str(),
                l.internal.c_str(), l.external.c_str(), l.judge.c_str());
    std::fflush(stdout);
  };
  // SIGINT / SIGTERM: the episodes in progress finish, no other begins
  const std::atomic<bool>* stop = StopOnSignals();
  const loop::RunSummary summary =
      ablate::RunScenariosParallel(scenarios, config, environments, make_models, o.out, o.resume,
                                   o.jobs, printer, o.replay_changed, stop);
  return PrintSummary(summary, o, stop->load());
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  auto* sub = app.add_subcommand(
      "run",
      "Play scenarios through Algorithm 1 (selection, internal and external correction) and "
      "write every call, verdict, image and judge result to OUT/run.sqlite (one transaction per "
      "step). Synthetic models (--vlm synthetic:PROFILE) give synthetic results, labelled so. "
      "--env kinematic is a physics-free stand-in for the cell (see docs/ARCHITECTURE.md#loop).");
  sub->add_flag("--high-quality", opts->high_quality,
                "mujoco: render with shadows and MSAA (about 5x slower on llvmpipe)");
  sub->add_option("--physics", opts->physics,
                  "mujoco: the skills' physics: hybrid (free-space transit kinematic, contact in "
                  "dynamics, resting "
                  "bystanders frozen) or full (dynamics throughout, for validation)")
      ->capture_default_str();
  sub->add_option("--funnel-samples", opts->funnel_samples,
                  "mujoco: grasps sampled per candidate set (the paper's 100; 65 thins the "
                  "cell's funnel to the paper's 15.1 +- 3.3 plannable candidates)")
      ->capture_default_str();
  sub->add_flag("--no-reuse", opts->no_reuse,
                "mujoco: play every execution and render every capture, even one already made in "
                "this run from the same state with the same inputs (the results are the same; "
                "for validation)");
  sub->add_option("--scenario", opts->scenario, "scenario file or folder (every *.json below it)")
      ->required();
  sub->add_option("--vlm", opts->vlm, "VLM configuration name, or synthetic:PROFILE")->required();
  sub->add_option("--vlm-config", opts->vlm_config,
                  "VLM configuration file (configs/vlm.json); not needed for synthetic:PROFILE");
  sub->add_option("--corrections", opts->corrections, "none | internal | external | full")
      ->capture_default_str();
  auto* cassette =
      sub->add_option("--cassette", opts->cassette, "record/replay cassette file (JSON lines)");
  sub->add_option("--record-mode", opts->record_mode,
                  "none | once | new_episodes | all (needs --cassette)")
      ->capture_default_str()
      ->needs(cassette);
  sub->add_option("--out", opts->out, "run directory (run.sqlite + images/)")->required();
  AddSeedOption(sub, "--seed", &opts->seed, "run seed (an unsigned 64-bit integer)");
  sub->add_flag("--resume", opts->resume,
                "continue an interrupted run in OUT: complete episodes are skipped, incomplete "
                "ones (interrupted, or ended in an infrastructure error) continue from their "
                "first unfinished step; refused when a scenario, prompt, profile or model file "
                "changed");
  sub->add_flag("--replay-changed", opts->replay_changed,
                "with --resume: play again the episodes whose inputs changed, instead of "
                "refusing");
  sub->add_option("--env", opts->env,
                  "world backend: mujoco (the simulated cell) | kinematic (physics-free stand-in "
                  "for quick checks; its numbers say nothing about the robot)")
      ->capture_default_str();
  sub->add_option("--after-failure", opts->after_failure,
                  "after a SelectionFailure/ExecutionFailure: end_episode (Algorithm 1 returns) "
                  "| continue")
      ->capture_default_str();
  sub->add_option("--unexecutable", opts->unexecutable,
                  "an unexecutable selection with internal correction off: no_op | fail_step")
      ->capture_default_str();
  sub->add_option("--before-image", opts->before_image,
                  "the external check's before image on a retry: replace (the paper) | "
                  "keep_initial | initial_only")
      ->capture_default_str();
  sub->add_flag("--external-sees-history", opts->external_sees_history,
                "give the external model the reasoning context (the paper: instruction only)");
  sub->add_flag("--annotate-images", opts->annotate_images,
                "label the end-effectors and the target in the images");
  sub->add_flag("--shuffle-candidates", opts->shuffle_candidates,
                "shuffle the candidate order per episode seed");
  sub->add_flag("--occlusion-free", opts->occlusion_free,
                "diagnostic render with the arms see-through");
  sub->add_option("--variant", opts->variant, "name of this loop-option variant")
      ->capture_default_str();
  sub->add_flag("--quiet", opts->quiet, "no per-attempt lines");
  sub->add_option("--jobs,-j", opts->jobs,
                  "episodes played in parallel threads (results are the same for any number)")
      ->capture_default_str();
  sub->add_option("--max-in-flight", opts->max_in_flight,
                  "process-wide limit on concurrent model requests (0 = no limit); per-"
                  "configuration limits are the VLM configuration's max_concurrent, rpm, tpm")
      ->capture_default_str();
  sub->callback([opts] {
    opts->command_line = CommandLine();
    CommandExit() = Run(*opts);
  });
}

}  // namespace replanbench::cli
