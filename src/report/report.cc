#include "replanbench/report/report.h"

#include <optional>

#include "replanbench/common/output_files.h"
#include "replanbench/report/checks.h"
#include "replanbench/report/completeness.h"

namespace replanbench::report {

namespace fs = std::filesystem;

namespace {

nlohmann::json ProportionJson(const ClusteredProportion& cp) {
  return {{"successes", cp.successes},
          {"n", cp.n},
          {"clusters", cp.clusters},
          {"p", cp.p},
          {"ci_lo", cp.ci.lo},
          {"ci_hi", cp.ci.hi},
          {"icc", cp.icc},
          {"design_effect", cp.design_effect}};
}

nlohmann::json SummaryJson(const RunData& run) {
  nlohmann::json cells = nlohmann::json::array();
  for (const CellMetrics& m : ComputeCellMetrics(run)) {
    nlohmann::json outcomes = nlohmann::json::object();
    for (const auto& [o, n] : m.outcomes) outcomes[store::OutcomeName(o)] = n;
    cells.push_back({{"vlm_config", m.key.vlm_config},
                     {"scenario_set", m.key.scenario_set},
                     {"variant", m.key.variant},
                     {"corrections", store::CorrectionModeName(m.key.corrections)},
                     {"synthetic", m.synthetic},
                     {"episodes", m.episodes},
                     {"task_success", ProportionJson(m.task)},
                     {"selection_success", ProportionJson(m.selection)},
                     {"outcomes", outcomes},
                     {"infra_steps", m.infra_steps},
                     {"attempts_per_step", m.attempts_per_step},
                     {"internal",
                      {{"tp", m.internal.tp},
                       {"fn", m.internal.fn},
                       {"fp", m.internal.fp},
                       {"tn", m.internal.tn}}},
                     {"external",
                      {{"tp", m.external.tp},
                       {"fn", m.external.fn},
                       {"fp", m.external.fp},
                       {"tn", m.external.tn}}},
                     {"selection_latency_mean_s", m.selection_latency_mean_s},
                     {"selection_latency_modelled", m.selection_latency_modelled}});
  }
  nlohmann::json j;
  j["run_ids"] = nlohmann::json::array();
  for (const auto& r : run.runs) j["run_ids"].push_back(r.run_id);
  j["episodes"] = run.episodes.size();
  j["incomplete_episodes"] = run.incomplete_episodes;
  j["cells"] = cells;
  j["interval_method"] =
      "Wilson 95% at n/deff, deff = 1 + (m-1) ICC, ICC by one-way ANOVA within scenarios "
      "(a scenario's steps under every seed form one cluster)";
  j["scoring"] = ScoringName(Scoring::kEpisodeEnds);
  return j;
}

// report.md's motion strips of the timeline's attempts (those with media)
std::string MotionStrips(const RunData& run, const ReportOptions& options) {
  if (options.media.empty()) return "";
  std::string md = "## Motion of the timeline's attempts\n\n";
  for (const std::string& key : TimelineEpisodes(run, options)) {
    for (const EpisodeRow& e : run.episodes) {
      if (e.key != key) continue;
      for (const StepRow& s : e.steps) {
        for (const AttemptRow& a : s.attempts) {
          const auto it = options.media.find(AttemptMediaKey(e.key, s.step_index, a.attempt_index));
          if (it == options.media.end() || it->second.strip.empty()) continue;
          md += "- `" + e.key + "` step " + std::to_string(s.step_index) + " attempt " +
                std::to_string(a.attempt_index) + " ([video](" + it->second.video + "))\n\n  ![](" +
                it->second.strip + ")\n\n";
        }
      }
    }
  }
  return md;
}

}  // namespace

std::vector<fs::path> WriteReport(store::Store& store, const fs::path& out_dir,
                                  const ReportOptions& options) {
  const RunData run = LoadRun(store);
  std::optional<RunData> continue_run;
  if (!options.scoring_run.empty()) {
    store::Store other = store::Store::OpenReadOnly(options.scoring_run);
    continue_run = LoadRun(other);
  }
  const ReportTables tables = BuildTables(run, continue_run ? &*continue_run : nullptr);
  // every file is written in full before any lands in out_dir
  OutputFiles files(out_dir);
  std::string all_md = "# replanbench report\n\n" + CompletenessMarkdown(run);
  for (const Table* t : tables.All()) {
    files.Add(t->id + ".md", ToMarkdown(*t));
    files.Add(t->id + ".csv", ToCsv(*t));
    files.Add(t->id + ".tex", ToLatex(*t));
    files.Add(t->id + ".json", ToJson(*t).dump(2) + "\n");
    all_md += ToMarkdown(*t) + "\n";
  }
  all_md += MotionStrips(run, options);
  files.Add("report.md", all_md);
  nlohmann::json summary = SummaryJson(Rescore(run, Scoring::kEpisodeEnds));
  summary["harness_checks"] = HarnessChecksJson(ComputeCellChecks(run));  // every attempt played
  files.Add("summary.json", summary.dump(2) + "\n");
  files.Add("report.html", RenderHtml(run, tables, options));
  return files.Commit();
}

}  // namespace replanbench::report
