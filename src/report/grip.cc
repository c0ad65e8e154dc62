// The grip task's tables: Task and Selection Success by instruction class (grip), and what the
// played grips measured (grip_figures).
#include "replanbench/report/grip.h"

#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "replanbench/report/stats.h"
#include "table_parts.h"

namespace replanbench::report {
namespace {

using namespace internal;

constexpr const char* kClasses[] = {"firmer", "looser", "slight", "large"};

// the step's instruction classes from its expectation: firmer / looser (the force's direction,
// else the width's: a narrower opening is firmer) and slight / large
std::vector<std::string> ClassesOf(const StepRow& s) {
  const nlohmann::json e = nlohmann::json::parse(s.expectation_json, nullptr, false);
  if (!e.is_object() || !e.contains("grip") || !e["grip"].is_object()) return {};
  const nlohmann::json& g = e["grip"];
  const std::string force = g.value("force", "any"), width = g.value("width", "any");
  std::vector<std::string> out;
  if (force == "increase" || (force == "any" && width == "decrease")) out.push_back("firmer");
  if (force == "decrease" || (force == "any" && width == "increase")) out.push_back("looser");
  out.push_back(g.value("size", "slight"));
  return out;
}

bool IsGrip(const EpisodeRow& e) { return e.task == "grip"; }

// the grip cells: (vlm, corrections) of the episodes of the grip task
std::set<std::pair<std::string, CorrectionMode>> GripCells(const RunData& run,
                                                           std::map<std::string, bool>* synth) {
  std::set<std::pair<std::string, CorrectionMode>> cells;
  for (const EpisodeRow& e : run.episodes) {
    if (!IsGrip(e)) continue;
    const ConfigRow& c = run.configs.at(e.config_key);
    cells.insert({c.vlm_config, c.corrections});
    (*synth)[c.vlm_config] = (*synth)[c.vlm_config] || c.synthetic;
  }
  return cells;
}

// Task (or Selection) Success of one class in one cell, clustered by episode
ClusteredProportion ClassProportion(const RunData& run, const std::string& vlm, CorrectionMode m,
                                    const std::string& cls, bool selection) {
  std::vector<Cluster> clusters;
  for (const EpisodeRow& e : run.episodes) {
    const ConfigRow& c = run.configs.at(e.config_key);
    if (!IsGrip(e) || c.vlm_config != vlm || c.corrections != m) continue;
    Cluster cl;
    for (const StepRow& s : e.steps) {
      if (e.InfraStep(s)) continue;
      const std::vector<std::string> classes = ClassesOf(s);
      if (std::find(classes.begin(), classes.end(), cls) == classes.end()) continue;
      ++cl.size;
      cl.successes += selection ? StepSelectionSuccess(s) : StepTaskSuccess(s);
    }
    if (cl.size) clusters.push_back(cl);
  }
  return ClusteredWilson(clusters);
}

}  // namespace

Table BuildGripTable(const RunData& run) {
  const std::string title =
      "Language-guided grip: Task and Selection Success by instruction class.";
  std::map<std::string, bool> synthetic;
  const auto cells = GripCells(run, &synthetic);
  if (cells.empty()) return EmptyTable("grip", title, "no grip episodes in this run");
  std::set<std::string> vlm_set;
  for (const auto& [vlm, mode] : cells) vlm_set.insert(vlm);
  const std::vector<std::string> vlms = OrderedVlms(vlm_set);
  Table t;
  t.id = "grip";
  t.title = title;
  std::vector<Cell> top = {{"Correction Modules"}, {"Instruction"}}, sub = {{""}, {""}};
  for (const std::string& vlm : vlms) {
    top.push_back({VlmName(vlm, synthetic[vlm]), 2});
    sub.push_back({"Task Succ."});
    sub.push_back({"Sel. Succ."});
  }
  t.header = {top, sub};
  t.align = "ll" + std::string(2 * vlms.size(), 'c');
  for (CorrectionMode mode : kTable3Rows) {
    bool any = false;
    for (const std::string& vlm : vlms) any = any || cells.count({vlm, mode});
    if (!any) continue;
    t.rule_before.push_back(static_cast<int>(t.rows.size()));
    for (const char* cls : kClasses) {
      std::vector<Cell> r = {{Table3RowLabel(mode)}, {cls}};
      for (const std::string& vlm : vlms) {
        if (!cells.count({vlm, mode})) {
          r.push_back({"n/a"});
          r.push_back({"n/a"});
          continue;
        }
        r.push_back({PropCell(ClassProportion(run, vlm, mode, cls, false))});
        r.push_back({PropCountCell(ClassProportion(run, vlm, mode, cls, true))});
      }
      t.rows.push_back(r);
    }
  }
  t.notes.push_back(
      "Classes: firmer / looser by the direction the step asks of the force (of the width where "
      "the force is free: narrower is firmer), slight / large by the size of the change; every "
      "step is in one of each pair. Task Succ.: Algorithm 1's Success and the judge's (direction, "
      "size and the physical requirement on the played grip); Sel. Succ.: the step's last "
      "executed setting passes the direction and size rules (env/grip_rules.h).");
  t.notes.push_back(kIntervalNote);
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

Table BuildGripFigures(const RunData& run) {
  const std::string title = "Language-guided grip: what the played grips measured per step.";
  std::map<std::string, bool> synthetic;
  const auto cells = GripCells(run, &synthetic);
  if (cells.empty()) return EmptyTable("grip_figures", title, "no grip episodes in this run");
  struct Sum {
    int steps = 0, held = 0, met = 0;
    double slip = 0, slip_max = 0, force = 0, force_max = 0;
  };
  std::map<std::tuple<std::string, int, std::string>, Sum> sums;
  for (const EpisodeRow& e : run.episodes) {
    if (!IsGrip(e)) continue;
    const ConfigRow& c = run.configs.at(e.config_key);
    for (const StepRow& s : e.steps) {
      // the step's last judged attempt: the grip it ended with
      const nlohmann::json* last = nullptr;
      nlohmann::json d;
      for (const store::AttemptRecord& a : s.attempts) {
        nlohmann::json j = nlohmann::json::parse(a.judge_detail_json, nullptr, false);
        if (j.is_object() && j.contains("slip_mm")) d = std::move(j), last = &d;
      }
      if (!last) continue;
      Sum& x = sums[{c.vlm_config, Table3RowIndex(c.corrections), d.value("requirement", "")}];
      ++x.steps;
      x.held += d.value("held", false);
      x.met += d.value("requirement_ok", false);
      const double slip = d.value("slip_mm", 0.0), force = d.value("peak_force_n", 0.0);
      x.slip += slip;
      x.slip_max = std::max(x.slip_max, slip);
      x.force += force;
      x.force_max = std::max(x.force_max, force);
    }
  }
  Table t;
  t.id = "grip_figures";
  t.title = title;
  t.header = {{{"Model"},
               {"Correction Modules"},
               {"Requirement"},
               {"Steps"},
               {"Slip mean / max (mm)"},
               {"Peak pad force mean / max (N)"},
               {"Held"},
               {"Requirement met"}}};
  t.align = "lllrrrrr";
  for (const auto& [key, x] : sums) {
    const auto& [vlm, row, requirement] = key;
    t.rows.push_back({{VlmName(vlm, synthetic[vlm])},
                      {Table3RowLabel(kTable3Rows[row])},
                      {requirement},
                      {std::to_string(x.steps)},
                      {Fmt("%.1f", x.slip / x.steps) + " / " + Fmt("%.1f", x.slip_max)},
                      {Fmt("%.1f", x.force / x.steps) + " / " + Fmt("%.1f", x.force_max)},
                      {Pct(static_cast<double>(x.held) / x.steps)},
                      {Pct(static_cast<double>(x.met) / x.steps)}});
  }
  t.notes.push_back(
      "Per step, the last attempt whose grip was played and judged: the piece's slip relative to "
      "the pads and the peak pad force during the worker's action (firm: a push along the piece "
      "and a twist about it; light: its weight), whether it stayed held, and whether the step's "
      "requirement was met (firm: slip at most the allowed distance; light: the force under the "
      "cap).");
  if (AnySynthetic(run)) t.notes.push_back(kSyntheticNote);
  return t;
}

}  // namespace replanbench::report
