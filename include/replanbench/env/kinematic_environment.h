// A kinematic stand-in for the simulated cell: no physics, no planning, 160x120 drawn images. It
// plays the same scenarios through the same interface in milliseconds (tests, CI, quick checks);
// its numbers say nothing about the robot (its backend is in the provenance). Fixation: 10-20
// candidates per episode seed on the frame's face, x in [-0.12, 0.12] m, y in [-0.08, 0.08] m
// (instruction frame); executing moves the grasp to the first id. Tools: driver_2 ... driver_6.
// Faults as the skills name them (grasp_slip, missed_pick, blocked_motion, wrong_candidate).
//
// Threads: the factory is stateless (Make is thread-safe); an environment belongs to one
// episode. Errors: a start keyframe the cell does not have is an InputError naming the file.
#pragma once

#include <array>

#include "replanbench/loop/environment.h"

namespace replanbench::env {

class KinematicEnvironmentFactory : public loop::EnvironmentFactory {
 public:
  // The cell's keyframes (models/keyframes.xml), the start states the stand-in accepts.
  static constexpr std::array<const char*, 3> kKeyframes = {"home", "fixation", "tools"};

  std::unique_ptr<loop::Environment> Make(const loop::Scenario& scenario, std::uint64_t seed,
                                          const loop::ImageOptions& images) const override;
  std::string Backend() const override;
};

}  // namespace replanbench::env
