// Recording the motion of a simulated skill and drawing it as frames.
//
//   video::MotionRecorder recorder(/*period_s=*/0.1);
//   {
//     sim::ScopedStepObserver observe(&recorder);  // every Sim stepped on this thread
//     recorder.Start(sim);                          // the state before the motion
//     executor.ExecuteRegrasp(sim, arm, candidate);
//     recorder.Stop();                              // the state after it
//   }
//   std::vector<Image> frames = video::RenderMotion(world, recorder.Take(), "webcam", 320, 240);
//
// The recorder keeps the joint positions (qpos) of the Sim it was started on, one sample per
// `period_s` of simulated time (the kinematic transit advances several timesteps at once, so a
// sample is the first state at or after each period's end); it only reads the Sim, so a skill
// recorded gives the results of one that is not. RenderMotion sets each sample's qpos into a
// scratch mjData (mj_forward) and renders it; velocities are not kept (nothing drawn needs them).
//
// Units: s of simulated time, pixels. Threads: a recorder and its samples belong to one thread
// (the observer is per thread, see sim::StepObserver). Errors: RenderMotion throws SimError
// when MuJoCo or the GL context fails and InputError for an unknown camera or a bad size.
#pragma once

#include <string>
#include <vector>

#include "replanbench/common/image.h"
#include "replanbench/sim/world.h"

namespace replanbench::video {

// One recorded state.
struct MotionSample {
  double time = 0;           // s, the Sim's time
  std::vector<mjtNum> qpos;  // the model's nq positions
};

class MotionRecorder : public sim::StepObserver {
 public:
  explicit MotionRecorder(double period_s = 0.1);

  // Starts recording `sim` (other Sims stepped meanwhile are ignored) with its current state as
  // the first sample; StartOnNextStep records the first Sim that steps next, from the state
  // after that step. Stop adds the last state and stops. Samples accumulate over several
  // Start/Stop spans until Take; a span in which nothing stepped adds nothing.
  void Start(const sim::Sim& sim);
  void StartOnNextStep();
  void Stop();
  bool recording() const { return sim_ != nullptr; }
  std::vector<MotionSample> Take();
  const std::vector<MotionSample>& samples() const { return samples_; }

  void OnStep(const sim::Sim& sim) noexcept override;

 private:
  void Keep(const sim::Sim& sim);
  double period_;
  double next_ = 0;
  const sim::Sim* sim_ = nullptr;
  bool waiting_ = false;  // StartOnNextStep: the next Sim to step is the one recorded
  std::vector<MotionSample> samples_;
};

// Draws each sample from `camera` at `width` x `height` (fast quality).
std::vector<Image> RenderMotion(const sim::World& world, const std::vector<MotionSample>& samples,
                                const std::string& camera, int width, int height);

}  // namespace replanbench::video
