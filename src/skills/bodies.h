// Small model lookups the skills' files share: names, body poses, the gripper's bodies. Pure
// reads of the model and data; thread-safe.
#pragma once

#include <mujoco/mujoco.h>

#include <algorithm>
#include <string>
#include <vector>

#include "replanbench/common/pose.h"
#include "replanbench/robot/arm.h"

namespace replanbench::skills {

inline std::string BodyName(const mjModel* m, int b) {
  const char* n = mj_id2name(m, mjOBJ_BODY, b);
  return n ? n : "body" + std::to_string(b);
}

inline std::string GeomLabel(const mjModel* m, int g) {
  const char* n = mj_id2name(m, mjOBJ_GEOM, g);
  return n ? n : BodyName(m, m->geom_bodyid[g]);
}

// X_WB of body b, from the data's xpos/xquat.
inline Pose BodyPose(const mjData* d, int b) {
  return MakePose(Vec3(d->xpos + 3 * b), QuatFromWxyz(d->xquat + 4 * b));
}

inline bool Contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// The finger bodies of a gripper: gripper bodies that carry a joint.
inline std::vector<int> FingerBodies(const mjModel* m, const robot::ArmModel& arm) {
  std::vector<int> out;
  for (int b : arm.gripper_bodies()) {
    if (m->body_jntnum[b] > 0) out.push_back(b);
  }
  return out;
}

// The gripper's base: its first body without a joint, else the flange.
inline int GripperBase(const mjModel* m, const robot::ArmModel& arm) {
  for (int b : arm.gripper_bodies()) {
    if (m->body_jntnum[b] == 0) return b;
  }
  return arm.flange_body();
}

}  // namespace replanbench::skills
