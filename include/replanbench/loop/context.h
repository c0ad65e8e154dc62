// The persistent reasoning context l_current of Algorithm 1 (the paper, Section 3.1).
//
// One object per episode. Entries are kept in the order Algorithm 1 appends them: the
// instruction l (line "l_current <- l_current + l"), the logic feedback e_logic of an internal
// rejection, the stored Action Target o_target (appended before execution, so an attempt whose
// external check fails still leaves its target in the history), the physical feedback e_phys of
// an external NO, and the Success marker of a verified step. Not thread-safe; it belongs to one
// episode.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace replanbench::loop {

enum class EntryKind {
  kInstruction,       // the human instruction l
  kLogicFeedback,     // e_logic, the Internal Correction Model's reason
  kTarget,            // o_target, the selected Action Target
  kPhysicalFeedback,  // e_phys, the External Correction Model's reason
  kSuccess,           // the step was verified (or executed with external correction off)
};

// "instruction", "logic", "target", "physical", "success" (the store's context_json kinds).
const char* EntryKindName(EntryKind kind);

struct ContextEntry {
  EntryKind kind = EntryKind::kInstruction;
  std::string text;  // instruction text, feedback reason, target ids, or "Success"
  int step = 0;      // index of the instruction the entry belongs to (0-based)

  bool operator==(const ContextEntry&) const = default;
};

// The context cut the way the selection prompt reads it: the instruction, the previous action
// history (every entry before the current instruction), and the feedback since the current
// instruction (targets and verdict reasons of the current step's attempts, in order). Together
// the three hold every entry of l_current.
struct PromptView {
  std::string instruction;
  std::vector<std::string> history;   // one line per entry (RenderEntry)
  std::vector<std::string> feedback;  // one line per entry (RenderEntry)
};

class ReasoningContext {
 public:
  // Starts a new step: appends the instruction.
  void AddInstruction(std::string text);
  void AddLogicFeedback(std::string reason);
  void AddTarget(std::string ids_text);
  void AddPhysicalFeedback(std::string reason);
  void AddSuccess();

  const std::vector<ContextEntry>& entries() const { return entries_; }
  // Index of the current step (-1 before the first instruction).
  int step() const { return step_; }
  // The text of the latest instruction ("" before the first one).
  const std::string& current_instruction() const { return current_instruction_; }

  // One line per entry, in order (see RenderEntry).
  std::string Render() const;
  // Entries with index in [begin, end), one line each.
  std::string Render(std::size_t begin, std::size_t end) const;
  std::vector<std::string> Lines(std::size_t begin, std::size_t end) const;
  PromptView View() const;

  // "Instruction: ...", "Internal correction feedback: ...", "Selected Action Target: ...",
  // "External correction feedback: ...", "Success".
  static std::string RenderEntry(const ContextEntry& entry);

 private:
  void Add(EntryKind kind, std::string text);

  std::vector<ContextEntry> entries_;
  std::string current_instruction_;
  std::size_t current_begin_ = 0;  // index of the current instruction's entry
  int step_ = -1;
};

}  // namespace replanbench::loop
