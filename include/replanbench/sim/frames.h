// Poses of MuJoCo frames read from an mjData whose kinematics are current (after mj_kinematics,
// mj_forward, Sim::Forward or Sim::Step): the one place that turns site_xpos / site_xmat into a
// Pose. Frames: the world frame W (sim/world.h); units m. Read-only and thread-safe for a data
// no thread writes; no errors (the site id must be valid: 0 <= site < m->nsite).
#pragma once

#include <mujoco/mujoco.h>

#include "replanbench/common/pose.h"

namespace replanbench::sim {

// X_WS, the pose of site `site` in the world frame.
Pose SitePose(const mjData* d, int site);

}  // namespace replanbench::sim
