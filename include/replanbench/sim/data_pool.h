// mjData made once and kept: a process-wide pool of MuJoCo data.
//
// Making an mjData faults in its pages afresh (about 5 MB for the cell, nstack): on the 2-core
// host 17-23 ms each, more than the physics of an episode's first step. MakeData hands out a
// data given back earlier for a model of the same sizes (every size field of mjModel, nq to
// nbuffer: MuJoCo lays out an mjData from those alone), reset with mj_resetData, which is what
// mj_makeData does to a new one; else it makes one. ReleaseData keeps up to kKeptData of them
// and deletes the rest; a data that MakeData did not hand out is deleted.
//
// Threads: both are thread-safe. Errors: MakeData returns nullptr where mj_makeData would (call
// it inside a GuardedCall); the pool is never destroyed (its data go with the process).
#pragma once

#include <mujoco/mujoco.h>

#include <cstddef>

namespace replanbench::sim {

inline constexpr std::size_t kKeptData = 12;

mjData* MakeData(const mjModel* m);
void ReleaseData(mjData* d);
// Deletes `d` (made by MakeData) instead of keeping it: a data after a MuJoCo error.
void DiscardData(mjData* d);

}  // namespace replanbench::sim
