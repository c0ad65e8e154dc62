#include "replanbench/report/checks.h"

#include <algorithm>

#include "replanbench/common/profile_label.h"

namespace replanbench::report {

namespace {

CellKey KeyOf(const ConfigRow& c) {
  return CellKey{c.vlm_config, c.scenario_set, c.variant, c.corrections};
}

std::string Label(const std::string& vlm, bool synthetic) {
  const VlmSpecName spec = SplitVlmSpec(vlm);
  // the built-in perfect model: the ceiling
  if (spec.kind == VlmSpecKind::kOracle) return "oracle [oracle]";
  // the built-in pixel agent: a classical perception baseline, not a model
  if (spec.kind == VlmSpecKind::kPixel) return "pixel [pixel]";
  const std::string& name = spec.profile;
  return synthetic ? name + " [synthetic]" : name;
}

std::string CellName(const CellChecks& c) {
  std::string name = Label(c.key.vlm_config, c.synthetic) + " " + c.key.scenario_set + " " +
                     store::CorrectionModeName(c.key.corrections);
  if (c.key.variant != "paper") name += " (" + c.key.variant + ")";
  return name;
}

std::string Kinds(const std::map<std::string, int>& kinds) {
  std::string out;
  for (const auto& [kind, n] : kinds) {
    out += (out.empty() ? "" : ", ") + kind + " x" + std::to_string(n);
  }
  return out.empty() ? "-" : out;
}

int Count(const std::map<Infeasibility, int>& m, Infeasibility i) {
  auto it = m.find(i);
  return it == m.end() ? 0 : it->second;
}

}  // namespace

int CellChecks::Infeasible() const {
  int n = 0;
  for (const auto& [reason, steps] : infeasible) n += steps;
  return n;
}

std::string WarningKind(const std::string& warning) {
  std::size_t end = warning.find(" x");
  end = std::min(end, warning.find(" ("));
  std::string kind = warning.substr(0, end);
  if (kind.size() > 60) kind = kind.substr(0, 57) + "...";
  return kind;
}

std::vector<CellChecks> ComputeCellChecks(const RunData& run) {
  std::map<CellKey, CellChecks> cells;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    CellChecks& cell = cells[KeyOf(c)];
    cell.key = KeyOf(c);
    cell.synthetic = cell.synthetic || c.synthetic;
    for (const StepRow& s : e.steps) {
      // a NotReached row (the steps after an end_episode failure) was never played
      if (!s.recorded || s.outcome == store::Outcome::kNotReached) continue;
      ++cell.played_steps;
      if (!s.valid_candidates) ++cell.unknown_validity;
      const Infeasibility why = StepInfeasibility(e, s);
      if (why != Infeasibility::kFeasible) ++cell.infeasible[why];
      for (const AttemptRow& a : s.attempts) {
        ++cell.attempts;
        if (a.physics_warnings.empty()) continue;
        ++cell.warned_attempts;
        for (const std::string& w : a.physics_warnings) {
          ++cell.warnings;
          ++cell.warning_kinds[WarningKind(w)];
        }
      }
    }
  }
  std::vector<CellChecks> out;
  for (auto& [key, cell] : cells) out.push_back(std::move(cell));
  return out;
}

int WarnedAttempts(const std::vector<CellChecks>& cells) {
  int n = 0;
  for (const CellChecks& c : cells) n += c.warned_attempts;
  return n;
}

Table BuildHarnessChecks(const RunData& run) {
  Table t;
  t.id = "harness_checks";
  t.title = "Harness checks per cell: physics warnings and infeasible steps.";
  t.header = {{{"VLM"},
               {"Set"},
               {"Variant"},
               {"Corrections"},
               {"Attempts"},
               {"Attempts with physics warnings"},
               {"Physics warnings"},
               {"Warning kinds"},
               {"Steps played"},
               {"Infeasible steps"},
               {"Fixation: < 3 in O"},
               {"Fixation: < 3 valid"},
               {"Tools: no such tool"},
               {"Tools: tool held"},
               {"Validity not recorded"}}};
  t.align = "llll" + std::string(3, 'c') + "l" + std::string(7, 'c');
  bool any_synthetic = false;
  for (const CellChecks& c : ComputeCellChecks(run)) {
    any_synthetic = any_synthetic || c.synthetic;
    t.rows.push_back({{Label(c.key.vlm_config, c.synthetic)},
                      {c.key.scenario_set},
                      {c.key.variant},
                      {store::CorrectionModeName(c.key.corrections)},
                      {std::to_string(c.attempts)},
                      {std::to_string(c.warned_attempts)},
                      {std::to_string(c.warnings)},
                      {Kinds(c.warning_kinds)},
                      {std::to_string(c.played_steps)},
                      {std::to_string(c.Infeasible())},
                      {std::to_string(Count(c.infeasible, Infeasibility::kTooFewCandidates))},
                      {std::to_string(Count(c.infeasible, Infeasibility::kTooFewValid))},
                      {std::to_string(Count(c.infeasible, Infeasibility::kNoSuchTool))},
                      {std::to_string(Count(c.infeasible, Infeasibility::kToolHeld))},
                      {std::to_string(c.unknown_validity)}});
  }
  if (t.rows.empty()) t.rows.push_back({{"no complete episodes", 15}});
  t.notes.push_back(
      "Physics warnings: MuJoCo's warnings during an attempt's executed skills "
      "(attempts.physics_warnings_json); recorded, never judged, so a warned attempt is scored "
      "as any other. Counted over every recorded attempt.");
  t.notes.push_back(
      "Infeasible steps: played steps no model could pass from the state this run reached. "
      "Fixation: the candidate set O held fewer than three candidates, or fewer than three of "
      "them satisfy the instruction from the step's start (steps.valid_candidates), so the "
      "strict Selection Success is out of reach. Tools: no tool satisfies the instruction, or "
      "the asked-for tool is the one held. The certified scenario library (replanbench certify) "
      "has none along the oracle's path; a model whose earlier moves took the grasp elsewhere "
      "(to the end of the piece, say) can meet some. Validity not recorded: played steps whose "
      "valid_candidates is NULL (judged by the funnel alone).");
  if (any_synthetic) {
    t.notes.push_back(
        "[synthetic] marks results of synthetic model profiles (configs/synthetic_profiles.json):"
        " simulated model behaviour calibrated to the paper, not measurements of a real model.");
  }
  return t;
}

std::string HarnessChecksNote(const RunData& run, const std::string& set,
                              const std::string& variant) {
  int attempts = 0, warned = 0, steps = 0, infeasible = 0;
  std::string warned_cells, infeasible_cells;
  for (const CellChecks& c : ComputeCellChecks(run)) {
    if (c.key.scenario_set != set || (!variant.empty() && c.key.variant != variant)) continue;
    attempts += c.attempts;
    warned += c.warned_attempts;
    steps += c.played_steps;
    infeasible += c.Infeasible();
    if (c.warned_attempts) {
      warned_cells += (warned_cells.empty() ? "" : "; ") + CellName(c) + " " +
                      std::to_string(c.warned_attempts);
    }
    if (c.Infeasible()) {
      infeasible_cells += (infeasible_cells.empty() ? "" : "; ") + CellName(c) + " " +
                          std::to_string(c.Infeasible());
    }
  }
  std::string note = "Harness checks (harness_checks table): MuJoCo's physics warned in " +
                     std::to_string(warned) + " of " + std::to_string(attempts) + " attempts";
  if (!warned_cells.empty()) note += " (" + warned_cells + ")";
  note += "; " + std::to_string(infeasible) + " of " + std::to_string(steps) +
          " played steps were infeasible";
  if (!infeasible_cells.empty()) note += " (" + infeasible_cells + ")";
  return note + ".";
}

nlohmann::json HarnessChecksJson(const std::vector<CellChecks>& cells) {
  nlohmann::json out = nlohmann::json::array();
  for (const CellChecks& c : cells) {
    nlohmann::json infeasible = nlohmann::json::object();
    for (const auto& [reason, n] : c.infeasible) infeasible[InfeasibilityName(reason)] = n;
    out.push_back({{"vlm_config", c.key.vlm_config},
                   {"scenario_set", c.key.scenario_set},
                   {"variant", c.key.variant},
                   {"corrections", store::CorrectionModeName(c.key.corrections)},
                   {"attempts", c.attempts},
                   {"warned_attempts", c.warned_attempts},
                   {"warnings", c.warnings},
                   {"warning_kinds", c.warning_kinds},
                   {"played_steps", c.played_steps},
                   {"infeasible_steps", c.Infeasible()},
                   {"infeasible_by_reason", infeasible},
                   {"unknown_validity", c.unknown_validity}});
  }
  return out;
}

}  // namespace replanbench::report
