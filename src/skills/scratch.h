// The scratch data every skill of one Executor reuses (an mjData costs more to make than a
// skill's IK): IK and transit kinematics per arm, the planning worlds per padding. Made on first
// use. Not thread-safe: one per Executor.
#pragma once

#include <map>
#include <memory>

#include "replanbench/plan/collision_world.h"
#include "replanbench/robot/arm.h"

namespace replanbench::skills {

struct ExecutorScratch {
  using KinematicsByArm = std::map<int, std::unique_ptr<robot::Kinematics>>;  // by TCP site
  KinematicsByArm ik, transit;
  std::map<double, std::unique_ptr<plan::CollisionWorld>> worlds;  // by padding
  robot::Kinematics& Kin(KinematicsByArm& k, const mjModel* m, const robot::ArmModel& arm) {
    auto& slot = k[arm.tcp_site()];
    if (!slot) slot = std::make_unique<robot::Kinematics>(m, arm);
    return *slot;
  }
  // The world for `padding`, with nothing attached.
  plan::CollisionWorld& World(const mjModel* m, double padding) {
    auto& w = worlds[padding];
    if (!w) w = std::make_unique<plan::CollisionWorld>(m, padding);
    w->DetachAll();
    return *w;
  }
};

}  // namespace replanbench::skills
