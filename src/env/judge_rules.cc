#include "replanbench/env/judge_rules.h"

#include <algorithm>
#include <cmath>

namespace replanbench::env {

loop::CandidateFact MakeCandidateFact(std::string id, double p_axis, double start_axis, int sign,
                                      double travel_range, double min_fraction) {
  loop::CandidateFact f;
  f.id = std::move(id);
  f.displacement_m = (p_axis - start_axis) * sign;
  f.travel_fraction = std::abs(f.displacement_m) / travel_range;
  f.valid = f.displacement_m > 0 && f.travel_fraction >= min_fraction;
  return f;
}

loop::JudgeResult JudgeFixationSelection(const loop::Selection& selection,
                                         const std::vector<loop::CandidateFact>& facts) {
  loop::JudgeResult r;
  int valid = 0;
  for (const std::string& id : selection.ids) {
    for (const loop::CandidateFact& f : facts) valid += (f.id == id && f.valid) ? 1 : 0;
  }
  r.ok = selection.ids.size() == 3 && valid == 3;
  r.measure = valid;
  r.detail = std::to_string(valid) + " of " + std::to_string(selection.ids.size()) + " valid";
  return r;
}

double ToolSize(const std::vector<loop::ToolInfo>& tools, const std::string& name) {
  for (const loop::ToolInfo& t : tools) {
    if (t.name == name) return t.size_mm;
  }
  return 0.0;
}

std::string ExpectedToolFor(const std::vector<loop::ToolInfo>& tools,
                            const loop::ToolExpectation& e, const std::string& held) {
  if (!e.tool.empty()) return e.tool;
  const double size = ToolSize(tools, held);
  const loop::ToolInfo* best = nullptr;
  for (const loop::ToolInfo& t : tools) {
    const bool fits =
        *e.relation == loop::ToolRelation::kBigger ? t.size_mm > size : t.size_mm < size;
    if (fits && (!best || std::abs(t.size_mm - size) < std::abs(best->size_mm - size))) best = &t;
  }
  return best ? best->name : "";
}

bool ToolFitsExpectation(const std::vector<loop::ToolInfo>& tools,
                         const std::optional<loop::ToolExpectation>& e,
                         const std::string& start_tool, const std::string& tool) {
  const double size = ToolSize(tools, tool);
  if (!e || size == 0) return false;
  if (!e->tool.empty()) return tool == e->tool;
  const double start = ToolSize(tools, start_tool);
  return *e->relation == loop::ToolRelation::kBigger ? size > start : size < start;
}

loop::JudgeResult JudgeStepSelection(const loop::Selection& selection, loop::TaskKind task,
                                     const std::function<bool(const std::string&)>& fits,
                                     const std::string& expected_tool,
                                     const std::vector<loop::CandidateFact>& facts) {
  loop::JudgeResult r;
  if (!selection.parsed || selection.ids.empty()) {
    r.detail = "unparsable selection";
    return r;
  }
  if (task == loop::TaskKind::kTools) {
    r.ok = selection.ids.size() == 1 && fits(selection.ids[0]);
    r.measure = r.ok ? 1 : 0;
    r.detail = "expected " + (expected_tool.empty() ? "(none)" : expected_tool);
    return r;
  }
  return JudgeFixationSelection(selection, facts);
}

std::vector<std::string> ForgedFixationIds(std::vector<loop::CandidateFact> facts,
                                           loop::ForgedInput inject) {
  if (inject == loop::ForgedInput::kOppositeSelection) {
    std::sort(facts.begin(), facts.end(),
              [](const loop::CandidateFact& x, const loop::CandidateFact& y) {
                return x.displacement_m < y.displacement_m ||
                       (x.displacement_m == y.displacement_m && x.id < y.id);
              });
  } else {
    std::sort(facts.begin(), facts.end(),
              [](const loop::CandidateFact& x, const loop::CandidateFact& y) {
                const bool px = x.displacement_m > 0, py = y.displacement_m > 0;
                if (px != py) return px;
                return std::abs(x.displacement_m) < std::abs(y.displacement_m);
              });
  }
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < facts.size() && i < 3; ++i) ids.push_back(facts[i].id);
  return ids;
}

std::string ForgedWrongTool(const std::vector<loop::ToolInfo>& tools,
                            const std::function<bool(const std::string&)>& fits,
                            const std::string& expected_tool, const std::string& exclude) {
  const double want = ToolSize(tools, expected_tool);
  std::string best;
  double gap = -1;
  for (const loop::ToolInfo& t : tools) {
    if (fits(t.name) || (!exclude.empty() && t.name == exclude)) continue;
    if (std::abs(t.size_mm - want) > gap) {
      gap = std::abs(t.size_mm - want);
      best = t.name;
    }
  }
  return best;
}

}  // namespace replanbench::env
