// The simulated cell as an Environment: MuJoCo (sim), the grasp funnel (grasp), the skills with
// fault injection and the ground-truth judges (skills), and the webcam renders (render). One
// sim::Sim per episode and one saved sim::State per captured frame; O generated once per
// episode. It offers Memoizable (memo.h), so MemoEnvironmentFactory can take over its
// executions and captures; the factory keeps each candidate set by (start keyframe, arm, seed,
// samples). The scenario's visual factors are drawn into the renders (env/visual_factors.h);
// not supported (an InputError naming the scenario file): box occluders (the cell's occluder is
// the worker's hand, `occlusion`) and the occlusion-free render.
//
// Threads: Make is thread-safe (the caches lock themselves); an environment belongs to one
// episode and thread, its renderer to the thread. Errors: InputError for what the cell cannot
// play; SimError for the simulator, the funnel's safety net or the renderer.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "replanbench/loop/environment.h"
#include "replanbench/sim/world.h"
#include "replanbench/skills/executor.h"

namespace replanbench::env {

struct MujocoEnvironmentOptions {
  std::string camera = "webcam";
  int width = 640;  // px, the webcam's 16:9
  int height = 360;
  bool high_quality = false;  // shadows and MSAA (about 5x slower on llvmpipe)
  int num_samples = 100;      // grasps sampled per candidate generation (the paper's 100)
  // the skills' physics: hybrid (kinematic free-space transit, resting bystanders frozen) or
  // full (dynamics throughout, the reference)
  skills::PhysicsMode physics = skills::PhysicsMode::kHybrid;
};

class FunnelCache;
class CoveredCache;

class MujocoEnvironmentFactory : public loop::EnvironmentFactory {
 public:
  explicit MujocoEnvironmentFactory(std::shared_ptr<const sim::World> world,
                                    MujocoEnvironmentOptions options = {});
  std::unique_ptr<loop::Environment> Make(const loop::Scenario& scenario, std::uint64_t seed,
                                          const loop::ImageOptions& images) const override;
  std::string Backend() const override;
  // the model file's hash and the physics mode (a resume in another mode is refused)
  loop::InputHashes Inputs() const override;
  std::map<std::string, std::string> Settings() const override;
  const MujocoEnvironmentOptions& options() const { return options_; }

 private:
  // a grip scenario's environment (env/mujoco_grip.h)
  std::unique_ptr<loop::Environment> MakeGrip(const loop::Scenario& scenario,
                                              const loop::ImageOptions& images) const;
  std::shared_ptr<const sim::World> world_;
  MujocoEnvironmentOptions options_;
  std::shared_ptr<FunnelCache> funnels_;
  std::shared_ptr<CoveredCache> covered_;
};

}  // namespace replanbench::env
