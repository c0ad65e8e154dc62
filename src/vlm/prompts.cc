#include "replanbench/vlm/prompts.h"

#include <cstdio>
#include <fstream>
#include <kainjow/mustache.hpp>
#include <sstream>

#include "replanbench/common/error.h"
#include "replanbench/common/hash.h"
#include "replanbench/common/provenance.h"
#include "replanbench/vlm/answer.h"

namespace replanbench::vlm {
namespace {

namespace mus = kainjow::mustache;

const char* kRequired[] = {"selection_fixation", "selection_tools", "internal_fixation",
                           "internal_tools", "external"};
constexpr std::string_view kMarker = "[[image:";

std::string ReadText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot open prompt template");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

mus::mustache Compile(const std::string& text, const std::filesystem::path& file) {
  mus::mustache t{text};
  if (!t.is_valid()) {
    throw InputError(file.string() + ": invalid mustache template: " + t.error_message());
  }
  t.set_custom_escape([](const std::string& s) { return s; });  // prompts are not HTML
  return t;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  std::string s = buf;
  if (s == "-0.000") s = "0.000";
  return s;
}

mus::data GraspData(const GraspText& g) {
  mus::data d;
  d.set("id", g.id);
  d.set("text", FormatGrasp(g));
  return d;
}

std::string Mm(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

mus::data GripData(const GripSetting& g) {
  mus::data d;
  d.set("width_mm", Mm(g.width_mm));
  d.set("force_n", Mm(g.force_n));
  return d;
}

mus::data StringList(const std::vector<std::string>& v) {
  mus::data list{mus::data::type::list};
  for (const auto& s : v) list.push_back(mus::data{s});
  return list;
}

mus::data MakeData(const PromptInputs& in) {
  mus::data d;
  d.set("instruction", in.instruction);
  if (in.first_grasp) d.set("first_grasp", GraspData(*in.first_grasp));
  if (in.current_grasp) d.set("current_grasp", GraspData(*in.current_grasp));
  mus::data candidates{mus::data::type::list};
  for (const auto& c : in.candidates) candidates.push_back(GraspData(c));
  d.set("candidates", candidates);
  mus::data tools{mus::data::type::list};
  for (std::size_t i = 0; i < in.tools.size(); ++i) {
    mus::data t;
    t.set("name", in.tools[i].name);
    t.set("characteristics", in.tools[i].characteristics);
    t.set("last",
          i + 1 == in.tools.size() ? mus::data::type::bool_true : mus::data::type::bool_false);
    tools.push_back(t);
  }
  d.set("tools", tools);
  d.set("current_tool", in.current_tool);
  d.set("history", StringList(in.history));
  d.set("feedback", StringList(in.feedback));
  for (std::size_t k = 0; k < 3; ++k) {
    d.set("proposal_" + std::to_string(k + 1),
          k < in.proposal.ids.size() ? in.proposal.ids[k] : std::string("(none)"));
  }
  d.set("proposal_tool", in.proposal.tool.empty() ? std::string("(none)") : in.proposal.tool);
  d.set("proposal_reason", in.proposal.reason);
  if (in.current_grip) d.set("current_grip", GripData(*in.current_grip));
  if (in.proposal.grip) d.set("proposal_grip", GripData(*in.proposal.grip));
  if (in.grip_limits) {
    mus::data l;
    l.set("width_min_mm", Mm(in.grip_limits->width_min_mm));
    l.set("width_max_mm", Mm(in.grip_limits->width_max_mm));
    l.set("force_min_n", Mm(in.grip_limits->force_min_n));
    l.set("force_max_n", Mm(in.grip_limits->force_max_n));
    l.set("piece_width_mm", Mm(in.grip_limits->piece_width_mm));
    d.set("grip_limits", l);
  }
  return d;
}

}  // namespace

std::string FormatGrasp(const GraspText& g) {
  return "(position[" + Num(g.p_I[0]) + ", " + Num(g.p_I[1]) + ", " + Num(g.p_I[2]) +
         "], orientation[" + Num(g.q_I[0]) + ", " + Num(g.q_I[1]) + ", " + Num(g.q_I[2]) + ", " +
         Num(g.q_I[3]) + "])";
}

PromptSet PromptSet::Load(const std::filesystem::path& dir) {
  PromptSet set;
  set.dir_ = dir.empty() ? DataPath("prompts") : dir;
  if (!std::filesystem::is_directory(set.dir_)) {
    throw InputError(set.dir_.string() + ": prompt directory not found");
  }
  std::vector<std::string> names(std::begin(kRequired), std::end(kRequired));
  for (const auto& entry : std::filesystem::directory_iterator(set.dir_)) {
    const std::string f = entry.path().filename().string();
    const std::string suffix = ".system.mustache";
    if (f.size() > suffix.size() && f.ends_with(suffix)) {
      const std::string name = f.substr(0, f.size() - suffix.size());
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  for (const std::string& name : names) {
    const auto sys = set.dir_ / (name + ".system.mustache");
    const auto user = set.dir_ / (name + ".user.mustache");
    Template t;
    t.system_text = ReadText(sys);
    t.user_text = ReadText(user);
    Compile(t.system_text, sys);
    Compile(t.user_text, user);
    set.hashes_[name] = Sha256Hex(t.system_text + std::string(1, '\0') + t.user_text);
    set.templates_[name] = std::move(t);
  }
  return set;
}

std::string PromptSet::NameFor(Role role, const std::string& task) {
  switch (role) {
    case Role::kSelectFixation:
      return "selection_fixation";
    case Role::kSelectTools:
      return "selection_tools";
    case Role::kSelectGrip:
      return "selection_grip";
    case Role::kInternal:
      return task == "tools"  ? "internal_tools"
             : task == "grip" ? "internal_grip"
                              : "internal_fixation";
    case Role::kExternal:
      return "external";
  }
  return "";
}

Request PromptSet::Render(const std::string& name, Role role, const PromptInputs& inputs) const {
  auto it = templates_.find(name);
  if (it == templates_.end()) {
    throw InputError((dir_ / (name + ".system.mustache")).string() + ": no such prompt");
  }
  const mus::data data = MakeData(inputs);
  Request r;
  r.role = role;
  r.system_prompt =
      Compile(it->second.system_text, dir_ / (name + ".system.mustache")).render(data);
  const std::string user =
      Compile(it->second.user_text, dir_ / (name + ".user.mustache")).render(data);
  // split the user text at image markers
  std::size_t pos = 0;
  while (true) {
    const std::size_t at = user.find(kMarker, pos);
    const std::string text =
        user.substr(pos, at == std::string::npos ? std::string::npos : at - pos);
    if (!text.empty()) r.user_content.push_back(ContentPart::Text(text));
    if (at == std::string::npos) break;
    const std::size_t close = user.find("]]", at);
    if (close == std::string::npos) {
      throw InputError((dir_ / (name + ".user.mustache")).string() + ": unclosed image marker");
    }
    const std::string which = user.substr(at + kMarker.size(), close - at - kMarker.size());
    std::shared_ptr<const Image> img = which == "current"  ? inputs.current_image
                                       : which == "before" ? inputs.before_image
                                       : which == "after"  ? inputs.after_image
                                                           : nullptr;
    if (!img) {
      throw InputError((dir_ / (name + ".user.mustache")).string() +
                       ": image marker [[image:" + which +
                       "]] has no image (expected current, before or after, set in "
                       "PromptInputs)");
    }
    r.user_content.push_back(ContentPart::Picture(img));
    pos = close + 2;
    if (pos < user.size() && user[pos] == '\n') ++pos;
  }
  r.schema_name = AnswerSchemaName(role);
  r.response_schema = AnswerSchema(role);
  if (role == Role::kSelectFixation || (role == Role::kInternal && !inputs.candidates.empty())) {
    for (const auto& c : inputs.candidates) r.allowed_ids.push_back(c.id);
  }
  if (role == Role::kSelectTools || (role == Role::kInternal && !inputs.tools.empty())) {
    for (const auto& t : inputs.tools) r.allowed_ids.push_back(t.name);
  }
  if (role == Role::kSelectGrip) r.grip_limits = inputs.grip_limits;
  r.template_name = name;
  r.template_hash = hashes_.at(name);
  // the same facts, structured, for synthetic models
  r.shown.instruction = inputs.instruction;
  r.shown.history = inputs.history;
  r.shown.feedback = inputs.feedback;
  r.shown.proposal_ids = inputs.proposal.ids;
  r.shown.proposal_tool = inputs.proposal.tool;
  r.shown.current_tool = inputs.current_tool;
  for (const auto& t : inputs.tools) r.shown.tools.emplace_back(t.name, t.characteristics);
  r.shown.current_grip = inputs.current_grip;
  r.shown.grip_limits = inputs.grip_limits;
  r.shown.proposal_grip = inputs.proposal.grip;
  return r;
}

}  // namespace replanbench::vlm
