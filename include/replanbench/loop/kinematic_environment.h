// A kinematic stand-in for the simulated cell: no physics, no planning, flat synthetic images.
//
// It plays the same scenarios through the same Environment interface as the MuJoCo cell, so the
// episode runner, the store, resume and the CLI can be exercised in milliseconds (tests, CI,
// quick checks). Its numbers say nothing about the robot: every run made with it is labelled
// backend "kinematic" in the provenance.
//
// Fixation: 10-20 grasp candidates (the paper's funnel range) drawn per episode seed on the
// frame's face in the instruction frame, x in [-0.12, 0.12] m, y in [-0.08, 0.08] m; executing a
// selection moves the grasp to its first id. Tools: the six drivers driver_2 ... driver_6;
// executing returns the held tool and hands the selected one over. Faults (the skills' names):
// grasp_slip (the piece is no longer held / the tool is dropped), missed_pick (the gripper closes
// on nothing), blocked_motion (the grasp stops half-way / the tool is not handed over),
// wrong_candidate (the next candidate of O / the neighbouring tool). Images are 160x120 RGB
// drawings of the
// frame, the grippers, the arm, the tool stand and the occluders, scaled by the lighting.
//
// Units: m in the instruction frame. Threads: the factory is stateless (Make is thread-safe); an
// environment belongs to one episode. Errors: none of its own (no simulator, so never a
// SimError).
#pragma once

#include "replanbench/loop/environment.h"

namespace replanbench::loop {

class KinematicEnvironmentFactory : public EnvironmentFactory {
 public:
  std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                    const ImageOptions& images) const override;
  std::string Backend() const override { return "kinematic"; }
};

}  // namespace replanbench::loop
