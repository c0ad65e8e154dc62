// The run record (provenance, configuration echo, the runs row), the create-or-resume prologue
// of a run directory, and RunScenarios, which plays a scenario list with resume (declared in
// episode_runner.h).
#include <algorithm>
#include <chrono>

#include "replanbench/common/hash.h"
#include "replanbench/common/provenance.h"
#include "replanbench/loop/episode_runner.h"

namespace replanbench::loop {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// a JSON value for a message, cut to 60 characters
std::string Short(const nlohmann::json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

}  // namespace

nlohmann::json RunProvenance(const RunConfig& config, const ModelFactory& models,
                             const EnvironmentFactory& environments) {
  nlohmann::json j = store::ProvenanceJson(CollectProvenance());
  j["run_seed"] = config.seed;
  j["threads"] = 1;
  j["prompt_template_hashes"] = models.PromptHashes();
  j["loop_options"] = ToJson(config.loop);
  j["environment"] = environments.Backend();
  j["synthetic_models"] = models.Synthetic();
  // the documented choices where the paper is loose, spelled out
  j["choices"] = {
      {"after_failure",
       config.loop.after_failure == AfterFailure::kEndEpisode
           ? "Algorithm 1 returns: the episode ends, its remaining steps count as failed"
           : "continue with the next instruction"},
      {"unexecutable_selection_without_internal",
       config.loop.unexecutable == Unexecutable::kNoOp
           ? "stored as o_target, nothing executed, x_new captured and checked as usual"
           : "the step fails at once"},
      {"before_image_after_failure", BeforeImageName(config.loop.before_image)},
      {"external_sees_history", config.loop.external_sees_history},
      {"candidate_set", "O generated once per episode, as Algorithm 1 initialises it"},
      {"unparsable_verdict", "counts as a failed check (not YES)"},
  };
  return j;
}

nlohmann::json RunConfiguration(const RunConfig& config, const ModelFactory& models,
                                const EnvironmentFactory& environments) {
  return nlohmann::json{{"vlm", models.Name()},
                        {"vlm_config", models.Describe()},
                        {"scenario_set", config.scenario_set},
                        {"seed", config.seed},
                        {"variant", config.variant},
                        {"trial", config.trial},
                        {"environment", environments.Backend()},
                        {"loop", ToJson(config.loop)}};
}

store::RunRecord MakeRunRecord(const RunConfig& config, const ModelFactory& models,
                               const EnvironmentFactory& environments) {
  store::RunRecord r;
  std::string vlm = models.Name();
  std::replace(vlm.begin(), vlm.end(), ':', '_');
  r.run_id = config.scenario_set + "-" + vlm + "-" + CorrectionsName(config.loop.corrections) +
             "-s" + std::to_string(config.seed);
  r.created_utc = store::NowUtcIso();
  const Provenance p = CollectProvenance();
  r.git_revision = p.git_revision;
  const nlohmann::json configuration = RunConfiguration(config, models, environments);
  r.grid_hash = Sha256Hex(configuration.dump());
  r.provenance_json = RunProvenance(config, models, environments).dump();
  r.config_json = configuration.dump();
  return r;
}

std::string ConfigurationDifference(const std::string& recorded, const std::string& now) {
  const nlohmann::json a = nlohmann::json::parse(recorded, nullptr, false);
  const nlohmann::json b = nlohmann::json::parse(now, nullptr, false);
  if (a.is_discarded() || b.is_discarded()) return "the recorded configuration does not parse";
  std::string out;
  int shown = 0, total = 0;
  for (const nlohmann::json& op : nlohmann::json::diff(a, b)) {
    ++total;
    if (shown == 5) continue;
    const nlohmann::json::json_pointer where(op.at("path").get<std::string>());
    const std::string path = where.to_string();
    const std::string name = path.empty() ? "the whole configuration" : path.substr(1);
    const std::string was = a.contains(where) ? Short(a.at(where)) : "absent";
    const std::string is = b.contains(where) ? Short(b.at(where)) : "absent";
    out += std::string(shown ? "; " : "") + name + " (recorded " + was + ", now " + is + ")";
    ++shown;
  }
  if (total > shown) out += "; and " + std::to_string(total - shown) + " more";
  return total == 0 ? "the configurations hash differently" : out;
}

OpenedRun OpenRunStore(const std::filesystem::path& out, const store::RunRecord& wanted,
                       bool resume, const std::vector<store::EpisodeRecord>& episodes,
                       bool replay_changed) {
  const bool exists = std::filesystem::exists(out / store::kDatabaseFile);
  if (!(resume && exists)) return OpenedRun{store::Store::Create(out, wanted), {}};
  OpenedRun r{store::Store::Open(out), {}};
  const std::vector<store::RunRecord> runs = r.db.Runs();
  if (runs.empty()) throw InputError(out.string() + ": --resume: the database holds no run");
  if (runs[0].grid_hash != wanted.grid_hash) {
    throw InputError(out.string() + ": --resume: the run was made with another configuration: " +
                     ConfigurationDifference(runs[0].config_json, wanted.config_json) +
                     "; resume with the run's own options or choose another --out");
  }
  r.plan = PlanResume(r.db, episodes, replay_changed, out);
  return r;
}

void OpenedRun::CountInto(RunSummary* summary) const {
  summary->discarded = plan.discarded;
  summary->continued = static_cast<int>(plan.continued.size());
  summary->retried = plan.retried;
  summary->replayed_changed = plan.replayed_changed;
}

RunSummary RunScenarios(const std::vector<Scenario>& scenarios, const RunConfig& config,
                        const EnvironmentFactory& environments, ModelFactory& models,
                        const std::filesystem::path& out, bool resume,
                        std::function<void(const AttemptLine&)> printer, bool replay_changed) {
  const auto start = Clock::now();
  RunSummary summary;
  std::vector<store::EpisodeRecord> rows;
  {
    const EpisodeRunner rows_of(config, environments, models, nullptr);
    for (const Scenario& s : scenarios) rows.push_back(rows_of.EpisodeRow(s));
  }
  OpenedRun opened =
      OpenRunStore(out, MakeRunRecord(config, models, environments), resume, rows, replay_changed);
  store::Store& db = opened.db;
  opened.CountInto(&summary);
  const std::set<std::string>& completed = opened.plan.completed;
  EpisodeRunner runner(config, environments, models, &db);
  runner.set_printer(std::move(printer));
  for (const Scenario& s : scenarios) {
    const std::string key = runner.EpisodeRow(s).Key();
    if (completed.count(key)) {
      EpisodeResult skipped;
      skipped.episode_key = key;
      skipped.scenario_id = s.id;
      skipped.skipped = true;
      summary.episodes.push_back(skipped);
      ++summary.skipped;
      continue;
    }
    summary.episodes.push_back(runner.Run(s, ContinuationOf(db, opened.plan.continued, key)));
  }
  summary.wall_s = Seconds(start, Clock::now());
  return summary;
}

}  // namespace replanbench::loop
