// The paper's tables: Table 1, Table 3 (and both of its scoring readings), adversarial detection.
#include "replanbench/common/enum_names.h"
#include "replanbench/report/completeness.h"
#include "table_parts.h"

namespace replanbench::report {

using store::CorrectionMode;

const char* Table3RowLabel(CorrectionMode mode) {
  static constexpr auto kLabels = std::to_array<EnumName<CorrectionMode>>({
      {CorrectionMode::kNone, "w/o Both (Baseline)"},
      {CorrectionMode::kInternal, "w/o External"},
      {CorrectionMode::kExternal, "w/o Internal"},
      {CorrectionMode::kFull, "Full (Internal + External)"},
  });
  static_assert(CoversEnum(kLabels));
  return NameOf(kLabels, mode);
}

namespace internal {

Table BuildTable1(const RunData& run) {
  std::set<std::tuple<std::string, CorrectionMode, std::string>> cells;
  std::map<std::string, bool> synthetic;
  for (const auto& [key, c] : run.configs) {
    if (c.scenario_set != "table1") continue;
    cells.insert({c.vlm_config, c.corrections, c.variant});
    synthetic[c.vlm_config] = synthetic[c.vlm_config] || c.synthetic;
  }
  const std::string title = "Success rates in simulation experiments (Table 1 layout).";
  if (cells.empty()) return EmptyTable("table1", title, "no table1 episodes in this run");
  Table t;
  t.id = "table1";
  t.title = title;
  std::vector<Cell> head = {{"Task"}, {"Instruction Category"}};
  for (const auto& [vlm, mode, variant] : cells) {
    std::string name =
        "Success Rate: " + VlmName(vlm, synthetic[vlm]) + ", " + store::CorrectionModeName(mode);
    if (variant != "paper") name += ", " + variant;
    head.push_back({name});
  }
  t.header = {head};
  t.align = "ll" + std::string(cells.size(), 'c');
  for (const Table1Row& row : kTable1Rows) {
    std::vector<Cell> r = {{row.task}, {row.label}};
    for (const auto& [vlm, mode, variant] : cells) {
      const std::string v = vlm, var = variant;
      const CorrectionMode m = mode;
      r.push_back({CountCell(CategoryProportion(run, row.category, [&](const ConfigRow& c) {
        return c.scenario_set == "table1" && c.vlm_config == v && c.corrections == m &&
               c.variant == var;
      }))});
    }
    t.rows.push_back(r);
  }
  t.notes.push_back("Cells: successful steps / steps of the category, 95 % interval in brackets.");
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildTable3(const RunData& run, const std::vector<CellMetrics>& cells) {
  const std::string variant = PaperVariant(run, "table3");
  std::set<std::string> vlm_set;
  std::map<std::string, bool> synthetic;
  for (const CellMetrics& m : cells) {
    if (m.key.scenario_set != "table3" || m.key.variant != variant) continue;
    vlm_set.insert(m.key.vlm_config);
    synthetic[m.key.vlm_config] = synthetic[m.key.vlm_config] || m.synthetic;
  }
  const std::string title =
      "Performance comparison across VLM configurations (Table 3 layout, variant " + variant + ").";
  if (vlm_set.empty()) return EmptyTable("table3", title, "no table3 episodes in this run");
  const auto vlms = OrderedVlms(vlm_set);
  Table t;
  t.id = "table3";
  t.title = title;
  std::vector<Cell> top = {{"Correction Modules"}}, sub = {{""}};
  for (const auto& vlm : vlms) {
    top.push_back({VlmName(vlm, synthetic[vlm]), 2});
    sub.push_back({"Task Succ."});
    sub.push_back({"Sel. Succ."});
  }
  t.header = {top, sub};
  t.align = "l" + std::string(2 * vlms.size(), 'c');
  int steps_min = -1, steps_max = -1;
  const std::set<CellKey> incomplete = AffectedCells(run, CheckCompleteness(run));
  for (CorrectionMode mode : kTable3Rows) {
    std::vector<Cell> r = {{Table3RowLabel(mode)}};
    for (const auto& vlm : vlms) {
      const CellMetrics* m = FindCell(cells, vlm, "table3", variant, mode);
      if (!m) {
        r.push_back({"n/a"});
        r.push_back({"n/a"});
        continue;
      }
      steps_min = steps_min < 0 ? m->task.n : std::min(steps_min, m->task.n);
      steps_max = std::max(steps_max, m->task.n);
      const bool marked = incomplete.count(m->key) > 0;
      r.push_back({PropCell(m->task) + (marked ? " (incomplete)" : "")});
      // the paper prints "-" for Sel. Succ. without internal correction
      r.push_back({mode == CorrectionMode::kExternal ? "-" : PropCountCell(m->selection)});
    }
    t.rows.push_back(r);
  }
  const auto latency = ComputeLatency(run, "table3");
  std::vector<Cell> lat = {{"Avg. Inference Time (Selection)"}};
  for (const auto& vlm : vlms) lat.push_back({LatencyText(SelectionLatency(latency, vlm)), 2});
  t.rows.push_back(lat);
  t.rule_before = {4};
  const std::string steps = steps_min == steps_max
                                ? std::to_string(steps_max)
                                : std::to_string(steps_min) + "-" + std::to_string(steps_max);
  t.notes.push_back(
      "Task Succ.: percentage of the " + steps +
      " action steps per cell (infrastructure errors left out), 95 % interval in brackets. "
      "Sel. Succ.: percentage of the steps the episode reached, since an unreached step "
      "selected nothing; successes / reached steps in parentheses. Sel. Succ. is \"-\" where "
      "the paper prints \"-\" (w/o Internal); the metrics table has it.");
  t.notes.push_back(kScoringNote);
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

namespace {

// the same counts: a cell of the second run cut at its first failure against this run's
bool SameCounts(const CellMetrics& a, const CellMetrics& b) {
  return a.task.successes == b.task.successes && a.task.n == b.task.n &&
         a.selection.successes == b.selection.successes && a.selection.n == b.selection.n &&
         a.outcomes == b.outcomes;
}

// the four cells of one convention: steps, Task Succ., NotReached, Sel. Succ.; n/a without one
void AddScoringCells(const CellMetrics* m, std::vector<Cell>* r) {
  if (!m) {
    for (int k = 0; k < 4; ++k) r->push_back({"n/a"});
    return;
  }
  auto it = m->outcomes.find(Outcome::kNotReached);
  r->push_back({std::to_string(m->task.n)});
  r->push_back({PropCountCell(m->task)});
  r->push_back({std::to_string(it == m->outcomes.end() ? 0 : it->second)});
  r->push_back({PropCountCell(m->selection)});
}

}  // namespace

// Table 3's cells under both scoring conventions, side by side.
Table BuildTable3Scoring(const RunData& ends_run, const std::vector<CellMetrics>& ends,
                         const ContinuedCells& continues) {
  const std::string variant = PaperVariant(ends_run, "table3");
  std::set<std::string> vlm_set;
  std::map<std::string, bool> synthetic;
  for (const CellMetrics& m : ends) {
    if (m.key.scenario_set != "table3" || m.key.variant != variant) continue;
    vlm_set.insert(m.key.vlm_config);
    synthetic[m.key.vlm_config] = synthetic[m.key.vlm_config] || m.synthetic;
  }
  const std::string title = "Table 3 under both scoring conventions (variant " + variant + ").";
  if (vlm_set.empty()) return EmptyTable("table3_scoring", title, "no table3 episodes in this run");
  Table t;
  t.id = "table3_scoring";
  t.title = title;
  t.header = {{{"VLM"}, {"Corrections"}, {"Episode ends (default)", 4}, {"Episode continues", 4}},
              {{""},
               {""},
               {"Steps"},
               {"Task Succ."},
               {"NotReached"},
               {"Sel. Succ."},
               {"Steps"},
               {"Task Succ."},
               {"NotReached"},
               {"Sel. Succ."}}};
  t.align = "ll" + std::string(8, 'c');
  bool missing = false;
  int compared = 0, same = 0;
  std::vector<std::string> differ;
  for (const std::string& vlm : OrderedVlms(vlm_set)) {
    for (CorrectionMode mode : kTable3Rows) {
      std::vector<Cell> r = {{VlmName(vlm, synthetic[vlm])}, {Table3RowLabel(mode)}};
      const CellMetrics* end = FindCell(ends, vlm, "table3", variant, mode);
      AddScoringCells(end, &r);
      const CellMetrics* cont = FindCell(continues.cells, vlm, "table3", continues.variant, mode);
      missing = missing || !cont;
      AddScoringCells(cont, &r);
      const CellMetrics* cut = FindCell(continues.cut, vlm, "table3", continues.variant, mode);
      if (end && cut) {
        ++compared;
        if (SameCounts(*end, *cut)) {
          ++same;
        } else {
          differ.push_back(vlm + " " + Table3RowLabel(mode));
        }
      }
      t.rows.push_back(r);
    }
  }
  t.notes.push_back(
      "Episode ends (the paper layout's default, Table 3): an episode ends at its first failed "
      "step and its unreached steps (NotReached) count as failed. Episode continues: the loop "
      "goes on with the next instruction after a failure, so every step is played and scored. "
      "A cell run with loop.after_failure = \"continue\" gives both readings (its episodes are "
      "cut at the first failed step for the first); a cell run with \"end_episode\" gives the "
      "first only.");
  if (!continues.run_id.empty()) {
    std::string note = "Episode continues: the cells of run " + continues.run_id + " (variant " +
                       continues.variant +
                       "), the same Table 3 grid played with loop.after_failure = "
                       "\"continue\". Cut at each episode's first failed step, its cells give "
                       "the same steps, outcomes and successes as this run's in " +
                       std::to_string(same) + " of " + std::to_string(compared) + " cells";
    if (!differ.empty()) {
      note += "; they differ in";
      for (std::size_t i = 0; i < differ.size(); ++i) note += (i ? ", " : " ") + differ[i];
    }
    t.notes.push_back(note + ".");
  }
  if (missing) {
    t.notes.push_back(
        "n/a under Episode continues: the cell ran with loop.after_failure = \"end_episode\", "
        "so its steps after a failure were never played. Run the grid again with \"loop\": "
        "{\"after_failure\": \"continue\"} (grids/table3_continue.json) and pass that run to "
        "replanbench report --scoring-run to fill them.");
  }
  t.notes.push_back(
      "Task Succ. over the counted steps, Sel. Succ. over the reached steps (successes / n in "
      "parentheses); infrastructure errors are left out of both.");
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(ends_run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildAdversarial(const RunData& run) {
  const auto rows = ComputeDetection(run);
  const std::string title = "Detection rates of the correction models on adversarial inputs.";
  if (rows.empty()) return EmptyTable("adversarial", title, "no adversarial episodes in this run");
  Table t;
  t.id = "adversarial";
  t.title = title;
  std::vector<Cell> head = {{"Correction Model"}};
  for (const auto& r : rows) head.push_back({"Detected: " + VlmName(r.vlm_config, r.synthetic)});
  t.header = {head};
  t.align = "l" + std::string(rows.size(), 'c');
  std::vector<Cell> internal = {{"Internal Correction Model"}},
                    external = {{"External Correction Model"}};
  for (const auto& r : rows) {
    internal.push_back({CountCell(r.internal)});
    external.push_back({CountCell(r.external)});
  }
  t.rows = {internal, external};
  t.notes.push_back(
      "A case is detected when the checker rejects (internal) or answers NO "
      "(external) on the first faulty attempt it judges.");
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace internal
}  // namespace replanbench::report
