#include <cstdio>

#include "commands.h"
#include "replanbench/common/error.h"
#include "replanbench/common/output_files.h"
#include "replanbench/store/store.h"

namespace replanbench::cli {

namespace {

struct ExportOptions {
  std::string db;
  std::string out;
  std::string format = "csv";
};

Exit RunExport(const ExportOptions& o) {
  store::Store s = store::Store::OpenReadOnly(o.db);
  if (o.format == "canonical") {
    // every table in key order without what does not change a result: what two equal runs share
    auto dump = store::CanonicalDump(s.db(), /*ignore_volatile=*/true);
    if (!dump) throw StoreError(o.db + ": " + dump.error().message);
    OutputFiles out(o.out);
    out.Add("canonical.txt", *dump);
    for (const auto& f : out.Commit()) std::printf("%s\n", f.c_str());
    return Exit::kDone;
  }
  const auto format = o.format == "csv" ? store::ExportFormat::kCsv : store::ExportFormat::kJsonl;
  auto files = store::ExportTables(s.db(), o.out, format);
  if (!files) throw StoreError(o.db + ": " + files.error().message);
  for (const auto& f : *files) std::printf("%s\n", f.c_str());
  return Exit::kDone;
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto opts = std::make_shared<ExportOptions>();
  auto* sub = app.add_subcommand(
      "export",
      "Export every table of a results database, one file per table (CSV with a "
      "header row, or JSON lines), or canonical.txt: every table in key order without the "
      "volatile columns, for comparing two runs; docs/results-schema.md describes the "
      "columns.");
  sub->add_option("--db", opts->db, "run directory or its run.sqlite")->required();
  sub->add_option("--out", opts->out, "output folder")->required();
  sub->add_option("--format", opts->format, "csv, jsonl or canonical")
      ->check(CLI::IsMember({"csv", "jsonl", "canonical"}))
      ->capture_default_str();
  sub->callback([opts] { CommandExit() = RunExport(*opts); });
}

}  // namespace replanbench::cli
