// The simulated cell as an Environment: MuJoCo (sim), the grasp funnel (grasp), the skills with
// fault injection and the ground-truth judges (skills), and the webcam renders (render).
//
// Per episode: one sim::Sim reset to the scenario's keyframe, one skills::Executor, the
// candidate set O generated once (grasp::GenerateCandidates from the start state, as Algorithm 1
// initialises O; the tool task's O is the six drivers), and one saved sim::State per captured
// frame, so any two frames can be judged. The World and, per thread, the Renderer are shared
// (the GL context is made once per thread).
//
// The funnel depends only on the start keyframe, the arm, the episode seed and the sample count,
// and the episode seed does not depend on the VLM configuration or the corrections: the factory
// keeps each candidate set it generated and hands a copy to every later episode with the same
// four (an ablation grid plays each trial under every configuration; the set is the same one a
// fresh generation would give, only its stage times are those of the first generation).
//
// Not supported here (an InputError naming the scenario file): occluders (the cell has no
// occluder bodies) and the occlusion-free render (the renderer has no geom-group switch).
//
// Threads: the factory's Make is thread-safe (the candidate-set cache is locked); an environment
// belongs to one episode and thread. Errors: InputError for what the cell cannot play (above);
// SimError for the simulator, the funnel's safety net or the renderer (the episode's InfraError).
#pragma once

#include <memory>

#include "replanbench/loop/environment.h"
#include "replanbench/sim/world.h"

namespace replanbench::loop {

struct MujocoEnvironmentOptions {
  std::string camera = "webcam";
  int width = 640;  // px, the webcam's 16:9
  int height = 360;
  bool high_quality = false;  // shadows and MSAA (about 5x slower on llvmpipe)
  int num_samples = 100;      // grasps sampled per candidate generation (the paper's 100)
  // the skills' physics (skills::PhysicsMode): "hybrid" (kinematic free-space transit, resting
  // bystanders frozen) or "full" (dynamics throughout, the reference); InputError otherwise
  std::string physics = "hybrid";
};

class FunnelCache;

class MujocoEnvironmentFactory : public EnvironmentFactory {
 public:
  explicit MujocoEnvironmentFactory(std::shared_ptr<const sim::World> world,
                                    MujocoEnvironmentOptions options = {});
  std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                    const ImageOptions& images) const override;
  std::string Backend() const override { return "mujoco"; }
  const MujocoEnvironmentOptions& options() const { return options_; }

 private:
  std::shared_ptr<const sim::World> world_;
  MujocoEnvironmentOptions options_;
  std::shared_ptr<FunnelCache> funnels_;
};

// The physics mode of a MuJoCo environment factory ("hybrid", "full"); "" for any other backend.
std::string PhysicsModeOf(const EnvironmentFactory& environments);

}  // namespace replanbench::loop
