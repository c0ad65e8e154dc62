#include "replanbench/vlm/pixel_model.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "pixel_vision.h"
#include "replanbench/vlm/lexicon.h"
#include "replanbench/vlm/perfect_model.h"

namespace replanbench::vlm {
namespace {

using json = nlohmann::json;

// the user message's text parts
std::string UserText(const Request& r) {
  std::string text;
  for (const ContentPart& p : r.user_content) {
    if (!p.is_image()) text += p.text;
  }
  return text;
}

// "- Key: value" in the user message
std::string Field(const std::string& user, const std::string& key) {
  const std::string prefix = "- " + key + ":";
  std::istringstream in(user);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) {
      std::string v = line.substr(prefix.size());
      while (!v.empty() && v.front() == ' ') v.erase(v.begin());
      return v;
    }
  }
  return "";
}

// the images of the message by the figure tag the text before each names (<figure_1> before,
// <figure_2> after, <figure_0> the step's initial image)
struct Figures {
  const Image* initial = nullptr;
  const Image* before = nullptr;
  const Image* after = nullptr;
};

Figures FiguresOf(const Request& r) {
  static const std::regex tag(R"(<figure_([0-9]+)>)");
  Figures f;
  int last = -1;
  std::vector<const Image*> images;
  for (const ContentPart& p : r.user_content) {
    if (!p.is_image()) {
      for (std::sregex_iterator it(p.text.begin(), p.text.end(), tag), end; it != end; ++it) {
        last = std::stoi((*it)[1].str());
      }
      continue;
    }
    images.push_back(p.image.get());
    if (last == 0) f.initial = p.image.get();
    if (last == 1) f.before = p.image.get();
    if (last == 2) f.after = p.image.get();
  }
  // untagged images: the last two are before and after
  if ((!f.before || !f.after) && images.size() >= 2) {
    f.before = images[images.size() - 2];
    f.after = images.back();
  }
  return f;
}

const PixelTool* ToolNamed(const PixelCalibration& cal, const std::string& name) {
  for (const PixelTool& t : cal.tools) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

PixelVerdict ExternalTools(const Figures& f, const std::string& instruction,
                           const PixelCalibration& cal) {
  PixelVerdict v;
  v.held_after = PixelHeldTool(*f.after, cal);
  v.held_before = PixelHeldTool(*f.before, cal);
  if (v.held_before.empty() && f.initial) v.held_before = PixelHeldTool(*f.initial, cal);
  const std::string seen = "held before: " + (v.held_before.empty() ? "none" : v.held_before) +
                           ", after: " + (v.held_after.empty() ? "none" : v.held_after);
  if (v.held_after.empty()) {
    v.reason = seen + ": no driver is held at the handover pose";
    return v;
  }
  const PixelTool* after = ToolNamed(cal, v.held_after);
  if (auto size = ReadSizeMm(instruction)) {
    for (const PixelTool& t : cal.tools) {
      if (std::abs(t.size_mm - *size) < 1e-6) v.expected = t.name;
    }
    v.yes = v.expected == v.held_after;
    v.reason = seen + (v.yes ? ": the driver asked for is held" : ": not the driver asked for");
    return v;
  }
  const int comparative = ReadComparative(instruction);
  const PixelTool* before = ToolNamed(cal, v.held_before);
  if (comparative == 0 || !before) {
    // nothing to compare with: a driver handed over is all the images can confirm
    v.yes = v.held_after != v.held_before;
    v.reason = seen + (v.yes ? ": a driver is handed over" : ": the same driver as before");
    return v;
  }
  v.yes = comparative > 0 ? after->size_mm > before->size_mm : after->size_mm < before->size_mm;
  v.reason = seen + (v.yes ? ": the driver handed over is " : ": the driver handed over is not ") +
             (comparative > 0 ? "bigger" : "smaller");
  return v;
}

json Verdict(bool yes, const std::string& reason) {
  return {{"verdict", yes ? "YES" : "NO"}, {"reason", reason}};
}

// the prompt-only consistency check of a proposal against the instruction
json InternalContent(const Request& r) {
  const bool tools = !r.shown.tools.empty() || !r.shown.proposal_tool.empty();
  Request as_selection = r;
  as_selection.role = tools ? Role::kSelectTools : Role::kSelectFixation;
  const PerfectChoice c = PerfectSelection(as_selection);
  if (!c.solved) return Verdict(false, "the prompt cannot be checked: " + c.reason);
  if (tools) {
    const bool yes = !c.ids.empty() && r.shown.proposal_tool == c.ids.front();
    return Verdict(yes,
                   yes ? "the proposal is the tool the instruction names (" + c.reason + ")"
                       : "the proposal is not the tool the instruction names (" + c.reason + ")");
  }
  std::vector<std::string> ids = r.shown.proposal_ids;
  std::sort(ids.begin(), ids.end());
  const bool distinct = std::adjacent_find(ids.begin(), ids.end()) == ids.end();
  std::string bad;
  for (const std::string& id : r.shown.proposal_ids) {
    if (std::find(c.adequate.begin(), c.adequate.end(), id) == c.adequate.end()) {
      bad += (bad.empty() ? "" : ", ") + id;
    }
  }
  if (r.shown.proposal_ids.size() != 3 || !distinct) {
    return Verdict(false, "the proposal is not three distinct grasps");
  }
  if (!bad.empty()) {
    return Verdict(false, "grasps " + bad +
                              " do not move the instructed way by the minimum fraction of the "
                              "travel range shown");
  }
  return Verdict(true, "every proposed grasp moves the instructed way by the minimum fraction");
}

json ContentFor(const Request& r, const PixelCalibration& cal) {
  switch (r.role) {
    case Role::kSelectFixation: {
      const PerfectChoice c = PerfectSelection(r);
      json j = json::object();
      for (std::size_t k = 0; k < c.ids.size(); ++k) {
        const std::string& id = c.ids[k];
        const bool numeric = !id.empty() && id.size() < 10 &&
                             id.find_first_not_of("0123456789") == std::string::npos;
        j["new_grasp_" + std::to_string(k + 1)] = numeric ? json(std::stoll(id)) : json(id);
      }
      j["reason"] = c.reason;
      return j;
    }
    case Role::kSelectTools: {
      const PerfectChoice c = PerfectSelection(r);
      return {{"new_tool", c.ids.empty() ? "" : c.ids.front()}, {"reason", c.reason}};
    }
    case Role::kInternal:
      return InternalContent(r);
    case Role::kExternal:
      break;
  }
  const PixelVerdict v = PixelExternal(r, cal);
  return Verdict(v.yes, v.reason);
}

}  // namespace

PixelVerdict PixelExternal(const Request& r, const PixelCalibration& cal) {
  PixelVerdict v;
  const Figures f = FiguresOf(r);
  if (!f.before || !f.after) {
    v.reason = "the request shows fewer than two images";
    return v;
  }
  const std::string instruction = Field(UserText(r), "Instruction");
  const ReadDirection dir = ReadInstructionDirection(instruction, cal.convention);
  if (dir.axis >= 0) {
    const auto& row = cal.instruction_rows[static_cast<std::size_t>(dir.axis)];
    const Vec3 d_W = dir.sign * Vec3(row[0], row[1], row[2]).normalized();
    return internal::CheckFixation(*f.before, *f.after, dir.axis, d_W,
                                   cal.min_shift_m[static_cast<std::size_t>(dir.axis)], dir.word,
                                   cal);
  }
  if (ReadSizeMm(instruction) || ReadComparative(instruction) != 0) {
    return ExternalTools(f, instruction, cal);
  }
  v.reason = "the instruction names no direction, bit size or comparative";
  return v;
}

std::string PixelModelBody(const Request& request, const PixelCalibration& calibration) {
  const std::string text = ContentFor(request, calibration).dump();
  std::size_t prompt_chars = request.system_prompt.size();
  for (const ContentPart& p : request.user_content)
    prompt_chars += p.is_image() ? 0 : p.text.size();
  const auto prompt_tokens = static_cast<std::int64_t>(prompt_chars / 4);
  const auto completion_tokens = static_cast<std::int64_t>(text.size() / 4);
  json body = {
      {"id", "pixel"},
      {"object", "chat.completion"},
      {"created", 0},
      {"model", "pixel"},
      {"system_fingerprint", "pixel-classical-perception"},
      {"choices",
       json::array({{{"index", 0},
                     {"message", {{"role", "assistant"}, {"content", text}, {"refusal", nullptr}}},
                     {"logprobs", nullptr},
                     {"finish_reason", "stop"}}})},
      {"usage",
       {{"prompt_tokens", prompt_tokens},
        {"completion_tokens", completion_tokens},
        {"total_tokens", prompt_tokens + completion_tokens},
        {"completion_tokens_details", {{"reasoning_tokens", 0}}}}}};
  return body.dump();
}

}  // namespace replanbench::vlm
