// The candidate funnel of the fixation task per arm: grasps sampled -> collision-free ->
// reachable (IK) -> plannable (the candidate set O), over the run's played fixation steps
// (steps.funnel_*), beside the paper's feasible-candidate count (15.1 +- 3.3, 10-20, of 100
// sampled; configs/paper_values.json "funnel"). Pure and thread-safe; no errors.
#pragma once

#include <string>
#include <vector>

#include "replanbench/report/metrics.h"
#include "replanbench/report/table.h"

namespace replanbench::report {

// The paper's published funnel: the candidates left of `samples` sampled.
struct PaperFunnel {
  int samples = 0;  // grasps generated per candidate-generation run
  double mean = 0, sd = 0;
  int min = 0, max = 0;
};

// One stage over a set of steps: the count's mean, sample standard deviation and range.
struct FunnelStage {
  int n = 0;  // steps
  double mean = 0, sd = 0;
  int min = 0, max = 0;
};

struct ArmFunnel {
  std::string arm;  // "left", "right"
  FunnelStage sampled, collision_free, reachable, plannable;
};

// Per arm (left, then right; an arm without a played fixation step has no entry): every
// recorded step of a complete fixation episode whose four funnel counts are stored.
std::vector<ArmFunnel> ComputeFunnel(const RunData& run);

// The table `funnel`: one row per arm and stage, the paper's count beside each plannable row;
// a note says why when an arm's mean plannable count lies outside the paper's range.
Table BuildFunnelTable(const RunData& run, const PaperFunnel& paper);

}  // namespace replanbench::report
