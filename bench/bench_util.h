// Shared by the bench programs.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "replanbench/loop/scenario.h"

namespace replanbench::bench {

// Table 3 trials 1..n from the source tree's scenario library.
inline std::vector<loop::Scenario> Table3Trials(int n) {
  std::vector<loop::Scenario> scenarios;
  for (int i = 1; i <= n; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/scenarios/table3/trial_%02d.json", i);
    auto s = loop::LoadScenarios(std::string(RB_SOURCE_DIR) + name);
    scenarios.insert(scenarios.end(), s.begin(), s.end());
  }
  return scenarios;
}

}  // namespace replanbench::bench
