#include "replanbench/loop/context.h"

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"

namespace replanbench::loop {

constexpr auto kEntryKindNames =
    std::to_array<EnumName<EntryKind>>({{EntryKind::kInstruction, "instruction"},
                                        {EntryKind::kLogicFeedback, "logic"},
                                        {EntryKind::kTarget, "target"},
                                        {EntryKind::kPhysicalFeedback, "physical"},
                                        {EntryKind::kSuccess, "success"}});
static_assert(CoversEnum(kEntryKindNames));

const char* EntryKindName(EntryKind kind) { return NameOf(kEntryKindNames, kind); }

void ReasoningContext::AddInstruction(std::string text) {
  ++step_;
  current_begin_ = entries_.size();
  current_instruction_ = text;
  Add(EntryKind::kInstruction, std::move(text));
}

void ReasoningContext::AddLogicFeedback(std::string reason) {
  Add(EntryKind::kLogicFeedback, std::move(reason));
}

void ReasoningContext::AddTarget(std::string ids_text) {
  Add(EntryKind::kTarget, std::move(ids_text));
}

void ReasoningContext::AddPhysicalFeedback(std::string reason) {
  Add(EntryKind::kPhysicalFeedback, std::move(reason));
}

void ReasoningContext::AddSuccess() { Add(EntryKind::kSuccess, "Success"); }

void ReasoningContext::Add(EntryKind kind, std::string text) {
  // every entry but the first instruction belongs to a step that was started
  RB_CHECK_MSG(step_ >= 0, "context entry before the first instruction");
  entries_.push_back(ContextEntry{kind, std::move(text), step_});
}

std::string ReasoningContext::RenderEntry(const ContextEntry& entry) {
  switch (entry.kind) {
    case EntryKind::kInstruction:
      return "Instruction: " + entry.text;
    case EntryKind::kLogicFeedback:
      return "Internal correction feedback: " + entry.text;
    case EntryKind::kTarget:
      return "Selected Action Target: " + entry.text;
    case EntryKind::kPhysicalFeedback:
      return "External correction feedback: " + entry.text;
    case EntryKind::kSuccess:
      return "Success";
  }
  return entry.text;
}

std::string ReasoningContext::Render(std::size_t begin, std::size_t end) const {
  std::string out;
  for (std::size_t i = begin; i < end && i < entries_.size(); ++i) {
    if (!out.empty()) out += '\n';
    out += RenderEntry(entries_[i]);
  }
  return out;
}

std::vector<std::string> ReasoningContext::Lines(std::size_t begin, std::size_t end) const {
  std::vector<std::string> out;
  for (std::size_t i = begin; i < end && i < entries_.size(); ++i) {
    out.push_back(RenderEntry(entries_[i]));
  }
  return out;
}

std::string ReasoningContext::Render() const { return Render(0, entries_.size()); }

PromptView ReasoningContext::View() const {
  PromptView view;
  view.instruction = current_instruction_;
  if (step_ < 0) return view;
  view.history = Lines(0, current_begin_);
  view.feedback = Lines(current_begin_ + 1, entries_.size());
  return view;
}

}  // namespace replanbench::loop
