// The world side of one episode, as the episode runner sees it: the candidate set O, execution
// with fault injection, captured images, the ground-truth judges, and the facts the prompts and
// the synthetic models' Oracle need.
//
// One Environment per episode (it owns the episode's mutable state: simulator data, render
// context, RNG streams); an EnvironmentFactory holds what episodes share read-only (the loaded
// model, the planner setup) and makes them, so episodes may run on separate threads, each with
// its own Environment.
//
// The environment records the state at every captured frame (Capture's `index`), so transitions
// can be judged between any two captured frames: the external checker's truth is judged between
// the frames it is shown, the step's task success between the step's first frame and the last.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/loop/algorithm.h"
#include "replanbench/loop/scenario.h"

namespace replanbench::loop {

// A grasp in the paper's instruction frame (common/pose.h): position (m), (qx, qy, qz, qw).
struct GraspInfo {
  std::string id;
  std::array<double, 3> p_I{};
  std::array<double, 4> q_I{0, 0, 0, 1};
};

struct ToolInfo {
  std::string name;             // the candidate id, e.g. "driver_4"
  std::string characteristics;  // as the tool prompt lists it
  double size_mm = 0;           // bit size, for bigger/smaller
};

// Candidate-generation funnel (fixation); absent values are not measured.
struct Funnel {
  std::optional<int> sampled;
  std::optional<int> collision_free;
  std::optional<int> reachable;
  std::optional<int> plannable;
};

// Ground truth for one candidate relative to a step's expectation and the step's start state.
struct CandidateFact {
  std::string id;
  double displacement_m = 0;   // along the instructed axis, times its sign (+ = the right way)
  double travel_fraction = 0;  // |displacement| / the travel range along that axis
  bool valid = false;          // right sign and travel_fraction >= min_fraction
};

// The fact of one candidate whose point lies at `p_axis` (m, instruction frame) along the
// expectation's axis, for a step that started at `start_axis`: displacement times the sign,
// its fraction of `travel_range`, and validity (right sign, fraction >= min_fraction).
CandidateFact MakeCandidateFact(std::string id, double p_axis, double start_axis, int sign,
                                double travel_range, double min_fraction);

// The fixation selection judge shared by the environments: valid when exactly three ids are
// given and each is a valid candidate in `facts`; `measure` is the number of valid ids.
JudgeResult JudgeFixationSelection(const Selection& selection,
                                   const std::vector<CandidateFact>& facts);

// The tool rules shared by the environments. An unknown name has size 0.
double ToolSize(const std::vector<ToolInfo>& tools, const std::string& name);
// The tool a step expects: the named one, else the nearest in size in the asked direction from
// `held` ("" when none lies that way).
std::string ExpectedToolFor(const std::vector<ToolInfo>& tools, const ToolExpectation& e,
                            const std::string& held);
// Whether `tool` satisfies `e` in a step that started holding `start_tool` ("" for none).
bool ToolFitsExpectation(const std::vector<ToolInfo>& tools,
                         const std::optional<ToolExpectation>& e, const std::string& start_tool,
                         const std::string& tool);

// The selection judge shared by the environments: unparsable or empty fails; the tool task
// wants one id that `fits`; fixation is JudgeFixationSelection over `facts`.
JudgeResult JudgeStepSelection(const Selection& selection, TaskKind task,
                               const std::function<bool(const std::string&)>& fits,
                               const std::string& expected_tool,
                               const std::vector<CandidateFact>& facts);

// The ids of a forged fixation selection (at most three): "opposite_selection" the most wrong-way
// candidates, otherwise the right way but shortest first (then the rest by |displacement|).
std::vector<std::string> ForgedFixationIds(std::vector<CandidateFact> facts,
                                           const std::string& inject);

struct TransitionJudgement {
  bool ok = false;
  double measure = 0;  // fixation: signed travel fraction; tools: 1 when the right tool is held
  std::string detail_json = "{}";
};

// How the images are made (the loop options beyond the paper, applied here).
struct ImageOptions {
  bool annotate = false;        // labels on the end-effectors and the target
  bool occlusion_free = false;  // diagnostic render, the arms see-through
  bool evidence = true;  // Frame::labels and VisibleFraction at capture (the external check's)
};

class Environment : public Executor, public ImageSource {
 public:
  // O for the episode (generated once, as Algorithm 1 initialises it), in the generator's
  // order; the runner may shuffle the prompt order.
  virtual const std::vector<Candidate>& Candidates() const = 0;
  virtual const std::vector<GraspInfo>& Grasps() const = 0;  // fixation, same ids as O
  virtual const std::vector<ToolInfo>& Tools() const = 0;    // tools, same ids as O
  virtual Funnel CandidateFunnel() const = 0;

  // Prompt facts of the current state.
  virtual std::optional<GraspInfo> FirstGrasp() const = 0;    // fixation: the episode's first
  virtual std::optional<GraspInfo> CurrentGrasp() const = 0;  // fixation: the grasp now
  virtual std::string CurrentTool() const = 0;                // tools: "" when none is held

  // Ground truth. BeginStep resolves the step's expectation against the current state (a tool
  // relation against the tool held now) and remembers the current frame as the step's start.
  virtual void BeginStep(int step, const ScenarioStep& expectation) = 0;
  // Per-candidate facts for the current step, relative to the step's start state.
  virtual std::vector<CandidateFact> CandidateFacts() const = 0;
  // Tools: the tool the current step asks for ("" when none fits, e.g. nothing bigger).
  virtual std::string ExpectedTool() const = 0;
  // Are all ids of the selection valid for the current step?
  virtual JudgeResult JudgeSelection(const Selection& selection) const = 0;
  // Does the change from captured frame `from` to captured frame `to` fulfil the current step?
  virtual TransitionJudgement JudgeTransition(int from, int to) const = 0;
  // The frame index BeginStep recorded, and the last captured frame.
  virtual int StepStartFrame() const = 0;
  virtual int LastFrame() const = 0;

  // Visual facts of a captured frame, for the Oracle: the target's visible fraction (0..1) and
  // the lighting scale.
  virtual double VisibleFraction(int frame) const = 0;
  virtual double LightingScale() const = 0;

  // Adversarial cases: the forged selection for `inject` ("opposite_selection",
  // "too_small_selection", "wrong_tool"), and the forged execution ("no_execution",
  // "opposite_execution", "wrong_tool"), which changes the state like Execute does.
  virtual Selection ForgeSelection(const std::string& inject) = 0;
  virtual ExecutionResult ForgeExecution(const std::string& inject) = 0;

  // Backend name for provenance ("kinematic", "mujoco").
  virtual std::string Backend() const = 0;
};

class EnvironmentFactory {
 public:
  virtual ~EnvironmentFactory() = default;
  // Makes the episode's environment in the scenario's start state with its perturbations.
  // `seed` is the episode seed (candidate sampling, planner, render noise derive from it).
  // Throws InputError for a scenario the world cannot play (unknown keyframe, ...), naming the
  // scenario file.
  virtual std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                            const ImageOptions& images) const = 0;
  virtual std::string Backend() const = 0;
};

}  // namespace replanbench::loop
