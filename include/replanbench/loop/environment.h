// The world side of one episode as narrow capabilities (one small class each): Executor and
// ImageSource (algorithm.h), CandidateSource (O and its funnel), GroundTruth (the step judges),
// PromptFacts (what a real model's prompts state), OracleFacts (what only the synthetic Oracle
// reads), Forger (the adversarial checks' forged inputs). The implementations live in env/.
// Positions are in the instruction frame (common/pose.h), metres; frames are indexed as
// captured, so any two can be judged.
//
// Threads: one Environment per episode (not thread-safe); an EnvironmentFactory holds what
// episodes share read-only and its Make is thread-safe. Errors: a simulator failure in any
// method is a SimError (the episode's InfraError); Make throws InputError for a scenario the
// world cannot play; nothing here returns a Result.
#pragma once

#include <array>
#include <cstdint>
#include <map>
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

struct TransitionJudgement {
  bool ok = false;
  // fixation: signed travel fraction; tools: 1 when the right tool is held; grip: the slip (mm,
  // firm) or the peak pad force (N, light) measured at the later frame
  double measure = 0;
  std::string detail_json = "{}";
};

// How the images are made (the loop options beyond the paper, applied here).
struct ImageOptions {
  bool annotate = false;        // labels on the end-effectors and the target
  bool occlusion_free = false;  // diagnostic render, the arms see-through
  bool evidence = true;      // Frame::labels and VisibleFraction at capture (the external check's)
  bool second_view = false;  // Frame::second_image: the head camera's picture (MuJoCo cell)
};

// The candidate set O of the episode (generated once, as Algorithm 1 initialises it).
class CandidateSource {
 public:
  virtual ~CandidateSource() = default;
  // O in the generator's order; the runner may shuffle the prompt order.
  virtual const std::vector<Candidate>& Candidates() const = 0;
  // How O was made (fixation); nothing measured by default.
  virtual Funnel CandidateFunnel() const { return {}; }
};

// The ground-truth judges of the current step.
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  // Resolves the step's expectation against the current state (a tool relation against the
  // tool held now) and remembers the current frame as the step's start.
  virtual void BeginStep(int step, const ScenarioStep& expectation) = 0;
  // Are all ids of the selection valid for the current step?
  virtual JudgeResult JudgeSelection(const Selection& selection) const = 0;
  // Does the change from captured frame `from` to captured frame `to` fulfil the current step?
  virtual TransitionJudgement JudgeTransition(int from, int to) const = 0;
  // The frame index BeginStep recorded, and the last captured frame.
  virtual int StepStartFrame() const = 0;
  virtual int LastFrame() const = 0;
};

// What the prompts state about the cell (prompts/): the candidates' grasps or tools (same ids
// as O) and the grasp or tool now. A real model sees these and the images, nothing else.
class PromptFacts {
 public:
  virtual ~PromptFacts() = default;
  virtual const std::vector<GraspInfo>& Grasps() const = 0;   // fixation
  virtual const std::vector<ToolInfo>& Tools() const = 0;     // tools
  virtual std::optional<GraspInfo> FirstGrasp() const = 0;    // fixation: the episode's first
  virtual std::optional<GraspInfo> CurrentGrasp() const = 0;  // fixation: the grasp now
  virtual std::string CurrentTool() const = 0;                // tools: "" when none is held
  // grip: the gripper's ranges and the setting it holds the piece with now (nullopt for the
  // other tasks, or where the environment plays no grip)
  virtual std::optional<GripLimits> GripRanges() const { return std::nullopt; }
  virtual std::optional<GripSetting> CurrentGrip() const { return std::nullopt; }
};

// The facts the synthetic models' Oracle reads besides the GroundTruth verdicts (never shown to
// a real model), for the current step (after GroundTruth::BeginStep).
class OracleFacts {
 public:
  virtual ~OracleFacts() = default;
  // Per-candidate facts relative to the step's start state (fixation).
  virtual std::vector<CandidateFact> CandidateFacts() const = 0;
  // Tools: the tool the step asks for ("" when none fits, e.g. nothing bigger).
  virtual std::string ExpectedTool() const = 0;
  // The target's visible fraction (0..1) in a captured frame, and the lighting scale.
  virtual double VisibleFraction(int frame) const = 0;
  virtual double LightingScale() const = 0;
  // The visual factors of the episode and what they did in frames `before` and `after` (a JSON
  // object text: env/visual_factors.h), stored with the External evidence; "" when nominal.
  virtual std::string VisualJson(int /*before*/, int /*after*/) const { return ""; }
};

// The forged inputs of the adversarial checks, for the current step (after BeginStep).
class Forger {
 public:
  virtual ~Forger() = default;
  // The forged selection for `inject` (kOppositeSelection, kTooSmallSelection, kWrongTool).
  virtual Selection ForgeSelection(ForgedInput inject) = 0;
  // The forged execution (kNoExecution, kOppositeExecution, kWrongTool), which changes the
  // state as Executor::Execute does.
  virtual ExecutionResult ForgeExecution(ForgedInput inject) = 0;
};

// One episode's world: what Algorithm 1 needs, and the optional capabilities.
class Environment : public Executor,
                    public ImageSource,
                    public CandidateSource,
                    public GroundTruth {
 public:
  // Null where this environment does not offer the capability. The pointers live as long as
  // the environment.
  virtual const PromptFacts* prompt_facts() const { return nullptr; }
  virtual const OracleFacts* oracle_facts() const { return nullptr; }
  virtual Forger* forger() { return nullptr; }
};

// Input name -> SHA-256 (lower-case hex) or setting value, as an episode records them (resume.h).
using InputHashes = std::map<std::string, std::string>;

// How many executions (captures) were played (rendered) and kept, and how many were taken over.
struct ReuseCounts {
  long made = 0;
  long reused = 0;
};

class EnvironmentFactory {
 public:
  virtual ~EnvironmentFactory() = default;
  // Makes the episode's environment in the scenario's start state with its perturbations.
  // `seed` is the episode seed (candidate sampling, planner, render noise derive from it).
  // Throws InputError for a scenario the world cannot play (unknown keyframe, ...), naming the
  // scenario file, and SimError when the simulator fails (the episode's InfraError).
  // Thread-safe: the runner may call it from several threads.
  virtual std::unique_ptr<Environment> Make(const Scenario& scenario, std::uint64_t seed,
                                            const ImageOptions& images) const = 0;
  // Backend name for provenance (a name of env/registry.h).
  virtual std::string Backend() const = 0;
  // What every episode's results depend on besides its scenario, the prompts and the models
  // (a model file's hash, the settings below): a resume under other values is refused.
  virtual InputHashes Inputs() const { return {}; }
  // The settings the run's provenance records (e.g. the physics mode).
  virtual std::map<std::string, std::string> Settings() const { return {}; }
  // The executions and captures made and taken over so far (zero where nothing is reused).
  virtual ReuseCounts ExecutionCounts() const { return {}; }
  virtual ReuseCounts CaptureCounts() const { return {}; }
};

// The candidates of O (fixation: facts of the current step that are valid) or the tools (the
// selection judge accepts them alone) that satisfy the current step of `env` from its start
// state, as recorded in steps.valid_candidates; nullopt where the environment states no
// candidate facts (fixation) or no tools (tool preparation).
std::optional<int> CountValidCandidates(const Environment& env, TaskKind task);

}  // namespace replanbench::loop
