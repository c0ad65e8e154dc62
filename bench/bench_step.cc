// One complete synthetic action step in the MuJoCo cell: selection by a synthetic model, the
// internal check, the regrasp (retreat, RRT-Connect transfer, approach, grasp; physics all the
// way), two webcam renders at 640x480 (before and after, each with its visibility pass), the
// external check, the judges and the step's database transaction. Table 3 trials are played
// through Algorithm 1 on one thread (what `replanbench run --jobs 1` does); the step times are
// the store's own per-step wall times (steps.wall_s), NotReached steps left out. Reports the
// median (target <= 0.08 s on the 2-core machine), p90 and mean, the median of the steps
// that took one attempt (with corrections a step may execute up to three times), and the
// per-episode set-up (the candidate funnel) beside them, in both physics modes
// (skills::PhysicsMode: full, the reference, and hybrid, the default), and the median divided by
// 1,000 bare mj_steps of the cell from its fixation keyframe measured in the same run (target <=
// 0.5): after the trials (the best of three), and, since the host's slow phases last seconds,
// also before each trial (ratio_interleaved: the median over steps of each step divided by the
// yardstick taken just before its trial; the trials are played one by one). Benchmarks are
// not tests.
//
// Run: build/bench/bench_step [--benchmark_filter=...]   (RB_BENCH_KEEP=DIR keeps the databases)
#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_util.h"
#include "replanbench/ablate/parallel_run.h"
#include "replanbench/env/mujoco_environment.h"
#include "replanbench/loop/scenario.h"
#include "replanbench/loop/vlm_models.h"
#include "replanbench/vlm/client.h"
#include "replanbench/vlm/config.h"
#include "replanbench/vlm/prompts.h"

namespace {

using namespace replanbench;
namespace fs = std::filesystem;

constexpr int kTrials = 8;  // Table 3 trials 1..8, 5 steps each

struct StepTimes {
  std::vector<double> steps;   // executed steps' wall times, s
  std::vector<double> single;  // those of steps with one attempt (one selection, one execution)
  double episodes_s = 0;       // sum of episode wall times
};

StepTimes ReadStepTimes(const fs::path& db) {
  StepTimes t;
  sqlite3* h = nullptr;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) return t;
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(h, "SELECT wall_s, n_attempts FROM steps WHERE outcome != 'NotReached'", -1,
                     &st, nullptr);
  while (sqlite3_step(st) == SQLITE_ROW) {
    t.steps.push_back(sqlite3_column_double(st, 0));
    if (sqlite3_column_int(st, 1) == 1) t.single.push_back(sqlite3_column_double(st, 0));
  }
  sqlite3_finalize(st);
  sqlite3_prepare_v2(h, "SELECT COALESCE(SUM(wall_s), 0) FROM episodes", -1, &st, nullptr);
  if (sqlite3_step(st) == SQLITE_ROW) t.episodes_s = sqlite3_column_double(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(h);
  return t;
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// 1,000 bare mj_step calls of the cell from its fixation keyframe (no gravity feed-forward, no
// wrapper), s: the yardstick the step is divided by, measured in the same run
double BareMjSteps(int repeats = 3) {
  static const auto world = sim::World::LoadCell();
  const mjModel* m = world->model();
  mjData* d = mj_makeData(m);
  const int key = world->KeyframeId("fixation");
  double best = 1e30;
  for (int repeat = 0; repeat < repeats; ++repeat) {
    mj_resetDataKeyframe(m, d, key);
    mj_forward(m, d);
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < 1000; ++i) mj_step(m, d);
    best = std::min(
        best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  mj_deleteData(d);
  return best;
}

// range(0): corrections (0 none, 1 full); range(1): physics (0 full, 1 hybrid)
void BM_SyntheticActionStep(benchmark::State& state) {
  const bool full = state.range(0) != 0;
  const bool hybrid = state.range(1) != 0;
  const std::vector<loop::Scenario> scenarios = bench::Table3Trials(kTrials);
  loop::RunConfig rc;
  rc.scenario_set = "table3";
  rc.loop.corrections = full ? loop::Corrections::kFull : loop::Corrections::kNone;
  env::MujocoEnvironmentOptions mo;
  mo.width = 640;
  mo.height = 480;
  mo.physics = hybrid ? skills::PhysicsMode::kHybrid : skills::PhysicsMode::kFull;
  // every step played: the figure is the step's own cost (an ablation grid also reuses what its
  // configurations share; bench/RESULTS.md)
  const env::MujocoEnvironmentFactory env(sim::World::LoadCell(), mo);
  const vlm::VlmConfig config = vlm::ParseVlmSpec("synthetic:o4-mini", "");
  const vlm::PromptSet prompts = vlm::PromptSet::Load();
  auto maker = [&]() -> std::unique_ptr<loop::ModelFactory> {
    return std::make_unique<loop::VlmModelFactory>("synthetic:o4-mini", vlm::MakeClient(config),
                                                   prompts);
  };
  StepTimes times;
  std::vector<double> interleaved;  // each step over the bare yardstick taken just before its trial
  std::vector<double> bare_before;
  double run_s = 0;
  for (auto _ : state) {
    // one trial at a time, each after its own yardstick: the host's slow phases last seconds,
    // so a yardstick taken once, after every trial, misses the phase a trial ran in
    const fs::path base =
        fs::temp_directory_path() / ("rb_bench_step_" + std::to_string(::getpid()) +
                                     (full ? "_f" : "_n") + (hybrid ? "h" : "p"));
    run_s = 0;
    times = {};
    for (std::size_t k = 0; k < scenarios.size(); ++k) {
      const fs::path out = base.string() + "_" + std::to_string(k + 1);
      fs::remove_all(out);
      const double bare = BareMjSteps(1);
      bare_before.push_back(bare);
      const auto start = std::chrono::steady_clock::now();
      ablate::RunScenariosParallel({scenarios[k]}, rc, env, maker, out, false, 1);
      run_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const StepTimes t = ReadStepTimes(out / "run.sqlite");
      times.steps.insert(times.steps.end(), t.steps.begin(), t.steps.end());
      times.single.insert(times.single.end(), t.single.begin(), t.single.end());
      times.episodes_s += t.episodes_s;
      for (double w : t.steps) interleaved.push_back(w / bare);
      // RB_BENCH_KEEP=DIR keeps each trial's database there (DIR/<label>.sqlite)
      if (const char* keep = std::getenv("RB_BENCH_KEEP")) {
        fs::create_directories(keep);
        fs::copy_file(out / "run.sqlite", fs::path(keep) / (out.filename().string() + ".sqlite"),
                      fs::copy_options::overwrite_existing);
      }
      fs::remove_all(out);
    }
    state.SetIterationTime(run_s);
  }
  double sum = 0;
  for (double s : times.steps) sum += s;
  const double n = static_cast<double>(times.steps.size());
  state.counters["steps"] = n;
  state.counters["median_s"] = Quantile(times.steps, 0.5);
  state.counters["p90_s"] = Quantile(times.steps, 0.9);
  state.counters["mean_s"] = n > 0 ? sum / n : 0;
  state.counters["median_one_attempt_s"] = Quantile(times.single, 0.5);
  state.counters["target_s"] = 0.08;
  // the median step over 1,000 bare mj_steps of the cell, measured after the episodes
  const double bare = BareMjSteps();
  state.counters["bare_1000_mj_step_s"] = bare;
  state.counters["ratio_to_1000_mj_steps"] = Quantile(times.steps, 0.5) / bare;
  // the median of each step over the yardstick taken just before its trial (1,000 steps, once)
  state.counters["ratio_interleaved"] = Quantile(interleaved, 0.5);
  state.counters["bare_before_trials_min_s"] = Quantile(bare_before, 0);
  state.counters["bare_before_trials_max_s"] = Quantile(bare_before, 1);
  // episode wall outside its steps: the funnel, the environment, the initial capture's context
  state.counters["setup_per_episode_s"] = (times.episodes_s - sum) / kTrials;
  state.SetLabel(std::string(full ? "corrections full" : "corrections none") + ", physics " +
                 (hybrid ? "hybrid" : "full"));
}
BENCHMARK(BM_SyntheticActionStep)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
