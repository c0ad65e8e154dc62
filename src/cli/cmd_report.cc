#include <cstdio>

#include "commands.h"
#include "replanbench/report/report.h"
#include "replanbench/store/store.h"

namespace replanbench::cli {

namespace {

struct ReportCommandOptions {
  std::string db;
  std::string out;
  report::ReportOptions report;
  bool quiet = false;
};

Exit RunReport(const ReportCommandOptions& o) {
  store::Store s = store::Store::OpenReadOnly(o.db);
  const auto files = report::WriteReport(s, o.out, o.report);
  if (!o.quiet) {
    const report::RunData run = report::LoadRun(s);
    const report::ReportTables tables = report::BuildTables(run);
    std::printf("%s\n%s\n%s\n", report::ToMarkdown(tables.table3).c_str(),
                report::ToMarkdown(tables.comparison).c_str(),
                report::ToMarkdown(tables.findings).c_str());
  }
  std::printf("report: wrote %zu files to %s (open %s/report.html)\n", files.size(), o.out.c_str(),
              o.out.c_str());
  return Exit::kDone;
}

}  // namespace

void AddReportCommand(CLI::App& app) {
  auto opts = std::make_shared<ReportCommandOptions>();
  auto* sub = app.add_subcommand(
      "report",
      "Rebuild the paper's tables (Table 1, Table 3, adversarial detection), the comparison "
      "with the paper's published values, metrics with clustered Wilson intervals, checker "
      "confusion matrices, latency, tokens, clustered paired tests, failure causes and a "
      "self-contained report.html from a results database. Reads only the database; reruns "
      "nothing. Results of synthetic models are labelled [synthetic].");
  sub->add_option("--db", opts->db, "run directory or its run.sqlite")->required();
  sub->add_option("--out", opts->out,
                  "folder for the tables (.md .csv .tex .json) and "
                  "report.html")
      ->required();
  sub->add_option("--max-timeline-episodes", opts->report.max_timeline_episodes,
                  "episodes shown in the HTML timeline, failures first")
      ->capture_default_str();
  sub->add_option("--thumbnail-width", opts->report.thumbnail_width,
                  "width in pixels of the inlined before/after images")
      ->capture_default_str();
  sub->add_flag("--quiet", opts->quiet, "do not print Table 3 and the paper comparison");
  sub->callback([opts] { CommandExit() = RunReport(*opts); });
}

}  // namespace replanbench::cli
