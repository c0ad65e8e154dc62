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
// For the same reason most executions and captures recur across a trial's configurations: the
// same start state, the same selection (the models' draws are keyed by the episode seed, the
// step and the attempt), the same fault and the same seeds. The factory keeps what each played
// execution left behind (its final State, the skills' report, the driver held, the fault
// stream) by a SHA-256 key of everything the execution reads, and each capture (the picture,
// its evidence labels and pixel count) by a key of the State after mj_forward, the lighting,
// the camera and image options and the target; a later episode with the same key takes it over
// instead of playing or rendering it again. Both paths end in the same Sim state (an execution
// ends in Sim::Restore of its final State either way), so a result never depends on what was
// reused (tests/reuse.sh plays a grid both ways; an ablation plays each trial's configurations
// one after another so that the memo is small: ablate::RunAblation). Only quiescent Sims are
// keyed (no frozen body, no warning waiting: sim::Sim::Quiescent). `reuse_executions = false`
// (--no-reuse) plays and renders everything.
//
// Not supported here (an InputError naming the scenario file): occluders (the cell has no
// occluder bodies) and the occlusion-free render (the renderer has no geom-group switch).
//
// Threads: the factory's Make is thread-safe (the candidate-set cache and the memo are locked); an
// environment belongs to one episode and thread. Errors: InputError for what the cell cannot play
// (above); SimError for the simulator, the funnel's safety net or the renderer (the episode's
// InfraError).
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
  // take over an execution or a capture already made with the same key (see above); false
  // plays and renders each (the results are the same: tests/reuse.sh)
  bool reuse_executions = true;
};

// How many executions (captures) were played (rendered) and kept, and how many were taken over.
struct ReuseCounts {
  long made = 0;
  long reused = 0;
};

class FunnelCache;
class EpisodeMemo;

class MujocoEnvironmentFactory : public EnvironmentFactory {
 public:
  explicit MujocoEnvironmentFactory(std::shared_ptr<const sim::World> world,
                                    MujocoEnvironmentOptions options = {});
  std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                    const ImageOptions& images) const override;
  std::string Backend() const override { return "mujoco"; }
  const MujocoEnvironmentOptions& options() const { return options_; }
  ReuseCounts ExecutionCounts() const;
  ReuseCounts CaptureCounts() const;

 private:
  std::shared_ptr<const sim::World> world_;
  MujocoEnvironmentOptions options_;
  std::shared_ptr<FunnelCache> funnels_;
  std::shared_ptr<EpisodeMemo> memo_;
};

// The physics mode of a MuJoCo environment factory ("hybrid", "full"); "" for any other backend.
std::string PhysicsModeOf(const EnvironmentFactory& environments);

}  // namespace replanbench::loop
