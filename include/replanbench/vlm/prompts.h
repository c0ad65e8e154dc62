// Prompt templates (prompts/*.mustache, kainjow mustache) and their rendering into Requests.
//
// Each prompt NAME is two files, NAME.system.mustache and NAME.user.mustache; the user template
// may contain the image markers [[image:current]], [[image:before]] and [[image:after]], which
// become image parts of the user message at that position. Names: selection_fixation,
// selection_tools, internal_fixation, internal_tools, external; selection_grip and internal_grip
// (the grip task) where the directory has them. The structure follows the
// paper's Figures 3-5 (Task, Background information, Input description, Chain of thought,
// Output format); prompts/README.md describes the variables.
//
// Threads: a loaded PromptSet is read-only and may be shared. Errors: a missing prompt directory
// or required template, an invalid mustache template and a missing image for a marker are
// InputErrors naming the file.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "replanbench/common/image.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// A grasp written in the paper's instruction frame: position (m) and orientation (qx, qy, qz, qw).
struct GraspText {
  std::string id;
  std::array<double, 3> p_I{};
  std::array<double, 4> q_I{0, 0, 0, 1};
};

// A tool and its characteristics, as the tool prompt lists them.
struct ToolText {
  std::string name;             // id used in answers, e.g. "hex_4mm"
  std::string characteristics;  // e.g. "electric screwdriver with a 4 mm hex bit (for M5)"
};

// Everything a template can show. The loop fills what the role needs.
struct PromptInputs {
  std::string instruction;               // the current instruction
  std::optional<GraspText> first_grasp;  // fixation
  std::optional<GraspText> current_grasp;
  std::vector<GraspText> candidates;           // fixation: the Action Target candidate set
  std::vector<ToolText> tools;                 // tools: the candidate tools
  std::string current_tool;                    // tools: "" = none held
  std::optional<GripSetting> current_grip;     // grip: the setting now
  std::optional<GripLimits> grip_limits;       // grip: the gripper's ranges
  std::vector<std::string> history;            // previous instructions, targets and outcomes
  std::vector<std::string> feedback;           // e_logic / e_phys feedback for this instruction
  Answer proposal;                             // internal: the selection under review (grip:
                                               // proposal.grip)
  std::shared_ptr<const Image> current_image;  // selection, internal
  std::shared_ptr<const Image> before_image;   // external
  std::shared_ptr<const Image> after_image;    // external
};

class PromptSet {
 public:
  // Loads every NAME.system.mustache / NAME.user.mustache pair in `dir` (default:
  // DataPath("prompts")). Throws InputError for a missing required prompt or a template that does
  // not compile (naming the file and mustache's message).
  static PromptSet Load(const std::filesystem::path& dir = {});

  // Renders prompt `name` into a Request for `role`: system prompt, user content with images at
  // their markers, schema, allowed ids (candidate ids or tool names), template name and hash.
  // Throws InputError when a marker's image is missing.
  Request Render(const std::string& name, Role role, const PromptInputs& inputs) const;
  // The default prompt name for a role and task ("fixation" | "tools" | "grip").
  static std::string NameFor(Role role, const std::string& task);

  // SHA-256 of each prompt's system and user template bytes (system, a NUL byte, user).
  const std::map<std::string, std::string>& hashes() const { return hashes_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  struct Template {
    std::string system_text;
    std::string user_text;
  };
  std::filesystem::path dir_;
  std::map<std::string, Template> templates_;
  std::map<std::string, std::string> hashes_;
};

// Formats a grasp the way the prompts show it: "(position[0.412, 0.105, 0.032],
// orientation[0.000, 0.707, 0.000, 0.707])", millimetre resolution.
std::string FormatGrasp(const GraspText& g);

}  // namespace replanbench::vlm
