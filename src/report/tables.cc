// The table registry and BuildTables: every table of the report, in report order.
#include "replanbench/common/check.h"
#include "replanbench/report/checks.h"
#include "replanbench/report/funnel.h"
#include "replanbench/report/grip.h"
#include "replanbench/report/sweep.h"
#include "table_parts.h"

namespace replanbench::report {

using namespace internal;

const std::vector<TableEntry>& TableRegistry() {
  static const std::vector<TableEntry> kTables = {
      {"table3", &ReportTables::table3},
      {"table3_scoring", &ReportTables::table3_scoring},
      {"table1", &ReportTables::table1},
      {"adversarial", &ReportTables::adversarial},
      {"paper_comparison", &ReportTables::comparison},
      {"paper_findings", &ReportTables::findings},
      {"metrics", &ReportTables::metrics},
      {"failure_causes", &ReportTables::failure_causes},
      {"external_false_negatives", &ReportTables::external_fn},
      {"confusion", &ReportTables::confusion},
      {"confusion_by_turn", &ReportTables::confusion_turns},
      {"latency", &ReportTables::latency},
      {"tokens", &ReportTables::tokens},
      {"paired_tests", &ReportTables::paired},
      {"harness_checks", &ReportTables::harness_checks},
      {"funnel", &ReportTables::funnel},
      {"sweep", &ReportTables::sweep},
      {"grip", &ReportTables::grip},
      {"grip_figures", &ReportTables::grip_figures},
      {"visual_verification", &ReportTables::visual},
      {"visual_observability", &ReportTables::visual_observability},
  };
  return kTables;
}

std::vector<const Table*> ReportTables::All() const {
  std::vector<const Table*> tables;
  for (const TableEntry& e : TableRegistry()) tables.push_back(&(this->*e.table));
  return tables;
}

ReportTables BuildTables(const RunData& recorded, const RunData* continue_run) {
  // every table scores the episodes as ending at a failure, except table3_scoring's second half
  const RunData run = Rescore(recorded, Scoring::kEpisodeEnds);
  const RunData continued = Rescore(recorded, Scoring::kEpisodeContinues);
  const auto cells = ComputeCellMetrics(run);
  const bool synthetic = AnySynthetic(run);
  ReportTables t;
  t.table1 = BuildTable1(run);
  t.table3 = BuildTable3(run, cells);
  ContinuedCells continues;
  if (continue_run) {
    continues.cells = ComputeCellMetrics(Rescore(*continue_run, Scoring::kEpisodeContinues));
    continues.cut = ComputeCellMetrics(Rescore(*continue_run, Scoring::kEpisodeEnds));
    continues.variant = PaperVariant(*continue_run, "table3");
    continues.run_id = continue_run->runs.empty() ? "?" : continue_run->runs.front().run_id;
  } else {
    continues.cells = ComputeCellMetrics(continued);
    continues.variant = PaperVariant(run, "table3");
  }
  t.table3_scoring = BuildTable3Scoring(run, cells, continues);
  t.adversarial = BuildAdversarial(run);
  t.comparison = BuildComparison(run, cells);
  t.findings = BuildFindings(run, cells);
  t.metrics = BuildMetrics(cells, synthetic);
  t.failure_causes = BuildFailureCauses(run, synthetic);
  t.external_fn = BuildExternalFalseNegatives(run, synthetic);
  t.confusion = BuildConfusion(cells, synthetic);
  t.confusion_turns = BuildConfusionTurns(cells, synthetic);
  t.latency = BuildLatency(run, synthetic);
  t.tokens = BuildTokens(run, synthetic);
  t.paired = BuildPaired(run, synthetic);
  // the harness's own checks over every attempt played, under the paper tables too
  t.harness_checks = BuildHarnessChecks(recorded);
  t.funnel = BuildFunnelTable(recorded, PaperFunnelValue());
  t.sweep = BuildSweepTable(recorded);
  t.grip = BuildGripTable(run);
  t.grip_figures = BuildGripFigures(run);
  t.visual = BuildVisualVerification(recorded);
  t.visual_observability = BuildVisualObservability(recorded);
  auto has_set = [&](const std::string& set) {
    return std::any_of(run.configs.begin(), run.configs.end(),
                       [&](const auto& c) { return c.second.scenario_set == set; });
  };
  if (has_set("table1")) t.table1.notes.push_back(HarnessChecksNote(recorded, "table1", ""));
  if (has_set("table3")) {
    t.table3.notes.push_back(HarnessChecksNote(recorded, "table3", PaperVariant(run, "table3")));
  }
  // each builder names its table as the registry does
  for (const TableEntry& e : TableRegistry()) RB_CHECK_MSG((t.*e.table).id == e.id, e.id);
  return t;
}

}  // namespace replanbench::report
