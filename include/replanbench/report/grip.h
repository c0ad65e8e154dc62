// The grip task's report tables (src/report/grip.cc): "grip", Task and Selection Success per
// correction configuration and model by instruction class (firmer, looser, slight, large), and
// "grip_figures", the slip and pad force the played grips measured per step. Both read the
// episodes of task "grip" of any scenario set. Pure: thread-safe; no errors.
#pragma once

#include "replanbench/report/metrics.h"
#include "replanbench/report/table.h"

namespace replanbench::report {

Table BuildGripTable(const RunData& run);
Table BuildGripFigures(const RunData& run);

}  // namespace replanbench::report
