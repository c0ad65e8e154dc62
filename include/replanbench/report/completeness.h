// Whether a run holds every episode it set out to play, per configuration (a grid cell at one
// seed): incomplete episodes (status running or failed: interrupted, or ended by an
// infrastructure error) and missing ones (a scenario and trial that another configuration of
// the same scenario set and variant started, never started here). A scenario that no
// configuration started is unknown to the database and is not counted.
// Pure functions of a RunData: thread-safe; no errors.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "replanbench/report/metrics.h"

namespace replanbench::report {

struct CellCompleteness {
  std::string config_key;
  int complete = 0, incomplete = 0, missing = 0;
};

struct Completeness {
  std::vector<CellCompleteness> cells;  // the configurations with incomplete or missing episodes
  int incomplete = 0, missing = 0;
  bool Complete() const { return incomplete == 0 && missing == 0; }
};

Completeness CheckCompleteness(const RunData& run);
// The cells (seeds merged) with an incomplete or missing episode.
std::set<CellKey> AffectedCells(const RunData& run, const Completeness& c);
// "" for a complete run; else a warning paragraph with the counts per configuration, for the
// top of report.md and stdout.
std::string CompletenessMarkdown(const RunData& run);

}  // namespace replanbench::report
