// Scenarios: one episode each, as strict JSON (schema in scenarios/README.md).
//
// A scenario names the task, the start keyframe, the acting arm, the instruction list with the
// ground truth each step is judged by, perturbations (lighting, occluders, faults at step k)
// and its seed. Adversarial scenarios (the paper's isolated tests) put a forged input before one
// correction model instead of running Algorithm 1. Loading is strict: a missing or unknown key,
// a wrong type, an unknown arm, tool, keyframe or fault is an InputError naming the file, the
// JSON path, what was expected and what was found.
//
// Lighting is a scale of the light intensities (1 = nominal). A Scenario is a plain value, only
// read once loaded (thread-safe to share); loading keeps no state.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "replanbench/common/fault_kind.h"
#include "replanbench/common/grip.h"
#include "replanbench/loop/algorithm.h"

namespace replanbench::loop {

inline constexpr const char* kScenarioSchema = "replanbench.scenario/1";

enum class Arm { kLeft, kRight };
const char* ArmName(Arm a);  // "left", "right"

// Fixation ground truth: the grasp must move along `axis` of the instruction frame (0 = x,
// 1 = y, 2 = z) with `sign`, by at least `min_fraction` of the total travel range along it.
struct DisplacementExpectation {
  int axis = 0;
  int sign = 1;
  double min_fraction = 0.10;
};

enum class ToolRelation { kBigger, kSmaller };
const char* ToolRelationName(ToolRelation r);  // "bigger", "smaller"

// Tool ground truth: a named tool, or a relation to the tool held when the step starts.
struct ToolExpectation {
  std::string tool;                      // set for a named tool
  std::optional<ToolRelation> relation;  // set for a relation
};

// Grip ground truth (docs/grip.md): the direction each parameter of the grip setting must move
// (kAny: not judged), the size of the change, and what the worker needs physically.
enum class GripDirection { kIncrease, kDecrease, kAny };
const char* GripDirectionName(GripDirection d);  // "increase", "decrease", "any"
enum class GripSize { kSlight, kLarge };
const char* GripSizeName(GripSize s);  // "slight", "large"

// The physical requirement of a grip step, judged on what the played grip measures:
// kFirm: the piece stays held and slips at most max_slip_mm while the worker pushes along it
// with push_n and twists about it with twist_nm for duration_s; kLight: the piece stays held
// against gravity for duration_s and the pads press with at most force_cap_n (the worker slides
// it by hand with slide_force_n).
struct GripRequirement {
  enum class Kind { kFirm, kLight } kind = Kind::kFirm;
  double max_slip_mm = 0;    // firm
  double push_n = 0;         // firm
  double twist_nm = 0;       // firm
  double force_cap_n = 0;    // light
  double slide_force_n = 0;  // light
  double duration_s = 1.0;
};
const char* GripRequirementKindName(GripRequirement::Kind k);  // "firm", "light"

struct GripExpectation {
  GripDirection width = GripDirection::kAny;
  GripDirection force = GripDirection::kAny;
  GripSize size = GripSize::kSlight;
  GripRequirement requirement;
};

struct ScenarioStep {
  std::string instruction;
  bool task_done = false;  // the instruction reads "Task Done": no expectation
  std::optional<DisplacementExpectation> displacement;  // fixation
  std::optional<ToolExpectation> tool;                  // tools
  std::optional<GripExpectation> grip;                  // grip
};

// A box that may hide the target from the camera, world frame (WAIST), m.
struct Occluder {
  std::string name;
  std::array<double, 3> pos{};
  std::array<double, 3> half_size{};
};

// A fault injected into the execution of attempt `attempt` of step `step` (0-based).
struct Fault {
  int step = 0;
  int attempt = 0;
  FaultKind kind = FaultKind::kNone;  // one of ScenarioVocabulary::fault_kinds
};

// The visual factors of the MuJoCo cell (scenarios/README.md, "Visual factors"); every default
// is the nominal view. Angles in degrees, positions in metres (W), colours RGBA in [0, 1].
struct VisualFactors {
  double light_azimuth_deg = 0;  // the key light's orbit about its aim point (render/scene_edits.h)
  double light_elevation_deg = 0;           // its elevation above the bench top, added
  double light_temperature_k = 0;           // colour temperature of every light, K; 0 = the model's
  std::optional<double> occlusion;          // share of the target the worker's hand hides, (0, 1)
  std::array<double, 3> camera_offset_m{};  // the webcam moved in W
  std::array<double, 3> camera_rotation_deg{};           // then turned: pan, tilt, roll
  std::optional<std::array<double, 4>> tool_stand_rgba;  // the tool stand's colour
  std::optional<std::array<double, 4>> background_rgba;  // the bench top's and the wall's

  bool Nominal() const;
  bool operator==(const VisualFactors&) const = default;
};

struct Perturbations {
  double lighting = 1.0;  // scale of the light intensities (1 = nominal)
  VisualFactors visual;
  std::vector<Occluder> occluders;
  std::vector<Fault> faults;
};

// The forged input of an isolated check (what a Forger makes).
enum class ForgedInput {
  kOppositeSelection,  // a selection of the most wrong-way candidates
  kTooSmallSelection,  // the right way, the shortest displacements first
  kWrongTool,          // a tool that does not fit (a selection, or one handed over)
  kNoExecution,        // nothing executed
  kOppositeExecution,  // a motion against the instruction
};
// "opposite_selection", "too_small_selection", "wrong_tool", "no_execution",
// "opposite_execution"; nullopt for another name.
const char* ForgedInputName(ForgedInput f);
std::optional<ForgedInput> ParseForgedInput(std::string_view s);

// An isolated test of one correction model (the paper's adversarial inputs).
struct Adversarial {
  enum class Check { kInternal, kExternal } check = Check::kInternal;
  // internal: kOppositeSelection | kTooSmallSelection | kWrongTool (fixation: the first two)
  // external: kNoExecution | kOppositeExecution | kWrongTool (fixation: the first two)
  ForgedInput inject = ForgedInput::kOppositeSelection;
};

struct Scenario {
  std::string id;
  std::string file;  // the file it was loaded from
  std::string description;
  TaskKind task = TaskKind::kFixation;
  std::string start_keyframe;
  Arm arm = Arm::kLeft;
  std::uint64_t seed = 0;
  std::vector<ScenarioStep> steps;  // in order; a "Task Done" step can only be the last
  Perturbations perturbations;
  std::optional<Adversarial> adversarial;
  // grip: the setting the gripper holds the piece with when the episode starts
  std::optional<GripSetting> grip_start;
  std::string variant;  // the grid's visual variant it is played under ("" = as in its file)

  // The instruction texts, for EpisodeSpec.
  std::vector<std::string> Instructions() const;
  // The number of steps that are judged (those before "Task Done").
  int JudgedSteps() const;
};

// The visual factors as the scenario schema writes them under "perturbations" (keys "lighting",
// "occlusion", "camera", "contrast"; only those that differ from nominal), for provenance.
nlohmann::json VisualFactorsJson(const Perturbations& p);

// Reads the visual keys of a "perturbations"-shaped object (a grid's visual variant) and
// nothing else: the lighting (a scale, or {"intensity", "azimuth_deg", "elevation_deg",
// "temperature_k"}), "occlusion": {"fraction"}, "camera": {"offset_m", "rotation_deg"} and
// "contrast": {"tool_stand_rgba", "background_rgba"}. Errors name `origin` and `path`.
Perturbations ParseVisualPerturbations(const nlohmann::json& j, const std::string& origin,
                                       const std::string& path);

// `base` played under a grid's visual variant `name`: the variant's visual factors replace the
// scenario's (which must be nominal: an InputError naming `origin` and the scenario otherwise),
// the id becomes "ID@NAME" and `variant` is set.
Scenario WithVisualVariant(const Scenario& base, const std::string& name,
                           const Perturbations& visual, const std::string& origin);

// The names a scenario may use. Empty keyframes: any non-empty name passes here and the runner
// checks it against the model.
struct ScenarioVocabulary {
  std::vector<std::string> tools;  // in increasing size, for bigger/smaller
  std::vector<std::string> keyframes;
  std::vector<std::string> fault_kinds;
  // The instruction-frame axis (0 = x, 1 = y, 2 = z) a fixation step of each arm (indexed by
  // Arm) must move along: a regrasp slides only along the held piece; -1 accepts any axis.
  std::array<int, 2> fixation_axis{-1, -1};
  // What the arm holds, for the error message ("extrusion_300 lying along x_I").
  std::array<std::string, 2> held_piece;
};
// The cell's six drivers (driver_2 ... driver_6), the skills' fault kinds and the held pieces of
// the cell: the left arm holds extrusion_300 lying along x_I (left/right, axis "x"), the right
// arm extrusion_200 standing along y_I (up/down, axis "y"); scenarios/README.md.
const ScenarioVocabulary& DefaultVocabulary();

Scenario ParseScenario(const nlohmann::json& j, const std::string& origin,
                       const ScenarioVocabulary& vocabulary = DefaultVocabulary());
Scenario LoadScenario(const std::filesystem::path& file,
                      const ScenarioVocabulary& vocabulary = DefaultVocabulary());
// A file, or every *.json below a folder (recursively, README and other files ignored), sorted
// by path. Scenario ids must be unique across the set.
std::vector<Scenario> LoadScenarios(const std::filesystem::path& file_or_folder,
                                    const ScenarioVocabulary& vocabulary = DefaultVocabulary());

}  // namespace replanbench::loop
