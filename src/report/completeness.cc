#include "replanbench/report/completeness.h"

#include <map>
#include <utility>

namespace replanbench::report {

Completeness CheckCompleteness(const RunData& run) {
  // the scenarios and trials each scenario set and variant started anywhere in the run
  using Group = std::pair<std::string, std::string>;
  std::map<Group, std::set<std::pair<std::string, int>>> expected;
  std::map<std::string, std::set<std::pair<std::string, int>>> present;
  std::map<std::string, CellCompleteness> cells;
  for (const store::EpisodeStatus& e : run.statuses) {
    auto config = run.configs.find(e.config_key);
    if (config == run.configs.end()) continue;
    expected[{config->second.scenario_set, config->second.variant}].insert(
        {e.scenario_id, e.trial});
    present[e.config_key].insert({e.scenario_id, e.trial});
    CellCompleteness& c = cells[e.config_key];
    c.config_key = e.config_key;
    (e.complete ? c.complete : c.incomplete) += 1;
  }
  Completeness out;
  for (auto& [key, c] : cells) {
    const ConfigRow& config = run.configs.at(key);
    const auto& want = expected[{config.scenario_set, config.variant}];
    c.missing = static_cast<int>(want.size() - present[key].size());
    out.incomplete += c.incomplete;
    out.missing += c.missing;
    if (c.incomplete > 0 || c.missing > 0) out.cells.push_back(c);
  }
  return out;
}

std::set<CellKey> AffectedCells(const RunData& run, const Completeness& c) {
  std::set<CellKey> keys;
  for (const CellCompleteness& cell : c.cells) {
    const ConfigRow& config = run.configs.at(cell.config_key);
    keys.insert({config.vlm_config, config.scenario_set, config.variant, config.corrections});
  }
  return keys;
}

std::string CompletenessMarkdown(const RunData& run) {
  const Completeness c = CheckCompleteness(run);
  if (c.Complete()) return "";
  std::string md = "**INCOMPLETE RUN**: " + std::to_string(c.incomplete) + " incomplete and " +
                   std::to_string(c.missing) +
                   " missing episode(s); they are left out of every table, and the cells they "
                   "belong to are marked (incomplete). Resume the run to complete it.\n\n";
  md += "| Configuration | Complete | Incomplete | Missing |\n|:---|---:|---:|---:|\n";
  for (const CellCompleteness& cell : c.cells) {
    std::string name;
    for (char ch : cell.config_key) name += ch == '|' ? std::string("\\|") : std::string(1, ch);
    md += "| " + name + " | " + std::to_string(cell.complete) + " | " +
          std::to_string(cell.incomplete) + " | " + std::to_string(cell.missing) + " |\n";
  }
  return md + "\n";
}

}  // namespace replanbench::report
