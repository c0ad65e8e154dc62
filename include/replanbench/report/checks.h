// Harness checks per cell: what the harness itself did wrong or could not offer, counted from
// the store so that a reader sees it beside the models' numbers.
//   - Physics warnings: attempts whose executed skills raised MuJoCo warnings
//     (attempts.physics_warnings_json, "mjWARN_BADQACC x3 (info 7)" or a warning-hook message).
//     Recorded, never judged: a warned attempt is scored as any other, and shown here.
//   - Infeasible steps: steps no model could pass from the state the run reached (causes.h,
//     StepInfeasibility: fewer than three candidates satisfying the instruction, or the
//     asked-for tool missing or held). The certified scenario library has none along the
//     oracle's path (loop/certify.h); a model's own earlier moves can lead to some.
// Counted over every played step (a row that is not NotReached) and its attempts, as recorded
// (both scoring conventions score the same attempts), per cell (VLM configuration, scenario
// set, variant, corrections).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "replanbench/report/causes.h"
#include "replanbench/report/metrics.h"
#include "replanbench/report/table.h"

namespace replanbench::report {

struct CellChecks {
  CellKey key;
  bool synthetic = false;
  int attempts = 0;                          // recorded attempts
  int warned_attempts = 0;                   // attempts with at least one physics warning
  int warnings = 0;                          // physics warning entries over all attempts
  std::map<std::string, int> warning_kinds;  // "mjWARN_BADQACC" -> entries
  int played_steps = 0;                      // steps with a row that is not NotReached
  int unknown_validity = 0;                  // played steps with valid_candidates NULL
  std::map<Infeasibility, int> infeasible;   // by reason; kFeasible not counted
  int Infeasible() const;                    // the sum over reasons
};

// One entry per cell that has episodes, in CellKey order.
std::vector<CellChecks> ComputeCellChecks(const RunData& run);

// The kind of a physics warning entry: its text up to " x<count>" or " (", e.g.
// "mjWARN_BADQACC" for "mjWARN_BADQACC x3 (info 7)"; a hook message is kept whole (at most 60
// characters).
std::string WarningKind(const std::string& warning);

// The table `harness_checks`: one row per cell with the counts above.
Table BuildHarnessChecks(const RunData& run);

// One line for the notes of a paper table (scenario set `set`; variant `variant`, or every
// variant when ""): physics warnings and infeasible steps over its cells, naming the cells
// where either is nonzero.
std::string HarnessChecksNote(const RunData& run, const std::string& set,
                              const std::string& variant);

// The attempts with physics warnings over `cells` (report.html's banner when nonzero).
int WarnedAttempts(const std::vector<CellChecks>& cells);

// Per cell as JSON (summary.json's "harness_checks").
nlohmann::json HarnessChecksJson(const std::vector<CellChecks>& cells);

}  // namespace replanbench::report
