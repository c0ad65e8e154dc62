#include "replanbench/ablate/parallel_run.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "replanbench/ablate/workers.h"
#include "replanbench/common/error.h"
#include "replanbench/store/store.h"

namespace replanbench::ablate {

loop::RunSummary RunScenariosParallel(const std::vector<loop::Scenario>& scenarios,
                                      const loop::RunConfig& config,
                                      const loop::EnvironmentFactory& environments,
                                      const ModelFactoryMaker& make_models,
                                      const std::filesystem::path& out, bool resume, int jobs,
                                      std::function<void(const loop::AttemptLine&)> printer,
                                      bool replay_changed, const std::atomic<bool>* stop) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  if (jobs < 1) {
    throw InputError("--jobs: expected an integer >= 1, found " + std::to_string(jobs));
  }
  std::unique_ptr<loop::ModelFactory> first = make_models();
  store::RunRecord wanted = loop::MakeRunRecord(config, *first, environments);
  {
    nlohmann::json prov = nlohmann::json::parse(wanted.provenance_json);
    prov["threads"] = jobs;
    for (const auto& [name, value] : environments.Settings()) prov[name] = value;
    wanted.provenance_json = prov.dump();
  }
  loop::RunSummary summary;
  std::vector<store::EpisodeRecord> rows;
  {
    const loop::EpisodeRunner rows_of(config, environments, *first, nullptr);
    for (const loop::Scenario& s : scenarios) rows.push_back(rows_of.EpisodeRow(s));
  }
  loop::OpenedRun opened = loop::OpenRunStore(out, wanted, resume, rows, replay_changed);
  store::Store& db = opened.db;
  opened.CountInto(&summary);
  const std::set<std::string>& completed = opened.plan.completed;
  const std::map<std::string, int>& continued = opened.plan.continued;

  summary.episodes.resize(scenarios.size());
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  auto locked_printer = [&](const loop::AttemptLine& l) {
    if (!printer) return;
    std::lock_guard<std::mutex> lock(mu);
    printer(l);
  };
  auto work = [&](int worker) {
    std::unique_ptr<loop::ModelFactory> models = worker == 0 ? std::move(first) : make_models();
    for (;;) {
      if (failed.load() || (stop && stop->load())) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= scenarios.size()) return;
      loop::EpisodeRunner runner(config, environments, *models, &db);
      runner.set_printer(locked_printer);
      const std::string key = runner.EpisodeRow(scenarios[i]).Key();
      if (completed.count(key)) {
        loop::EpisodeResult skipped;
        skipped.episode_key = key;
        skipped.scenario_id = scenarios[i].id;
        skipped.skipped = true;
        summary.episodes[i] = skipped;
        continue;
      }
      summary.episodes[i] = runner.Run(scenarios[i], loop::ContinuationOf(db, continued, key));
    }
  };
  RunWorkers(jobs, work, failed);
  for (const loop::EpisodeResult& e : summary.episodes) summary.skipped += e.skipped ? 1 : 0;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace replanbench::ablate
