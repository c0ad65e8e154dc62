#include "replanbench/loop/environment.h"

namespace replanbench::loop {

std::optional<int> CountValidCandidates(const Environment& env, TaskKind task) {
  int n = 0;
  if (task == TaskKind::kFixation) {
    if (!env.oracle_facts()) return std::nullopt;
    for (const CandidateFact& f : env.oracle_facts()->CandidateFacts()) n += f.valid ? 1 : 0;
    return n;
  }
  // grip: the model names values, there is no candidate set to count
  if (task == TaskKind::kGrip || !env.prompt_facts()) return std::nullopt;
  for (const ToolInfo& t : env.prompt_facts()->Tools()) {
    Selection s;
    s.ids = {t.name};
    n += env.JudgeSelection(s).ok ? 1 : 0;
  }
  return n;
}

}  // namespace replanbench::loop
