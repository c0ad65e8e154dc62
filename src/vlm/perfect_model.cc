#include "replanbench/vlm/perfect_model.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "replanbench/vlm/lexicon.h"

namespace replanbench::vlm {
namespace {

using json = nlohmann::json;

// positions are printed with 3 decimals (mm); a displacement between two printed points is
// off by up to 1 mm, the travel range by up to 1 mm: clear the minimum by 1.5 mm
constexpr double kRoundingMargin = 0.0015;  // m

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// the text a real model reads: the system prompt and the user message's text parts
struct PromptText {
  std::string system;
  std::string user;
};

PromptText TextOf(const Request& r) {
  PromptText t{r.system_prompt, ""};
  for (const ContentPart& p : r.user_content) {
    if (!p.is_image()) t.user += p.text;
  }
  return t;
}

// "- Key: value" in the user message
std::optional<std::string> Field(const std::string& user, const std::string& key) {
  const std::string prefix = "- " + key + ":";
  for (const std::string& line : Lines(user)) {
    if (line.rfind(prefix, 0) == 0) {
      std::string v = line.substr(prefix.size());
      while (!v.empty() && v.front() == ' ') v.erase(v.begin());
      return v;
    }
  }
  return std::nullopt;
}

std::optional<std::array<double, 3>> Position(const std::string& text) {
  static const std::regex re(R"(position\[\s*(-?[0-9.]+)\s*,\s*(-?[0-9.]+)\s*,\s*(-?[0-9.]+)\])");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return std::nullopt;
  return std::array<double, 3>{std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
}

struct Grasp {
  std::string id;
  std::array<double, 3> p{};
};

std::vector<Grasp> CandidateGrasps(const std::string& user) {
  static const std::regex re(R"(^\s*id\s+(\S+):\s*(.*)$)");
  std::vector<Grasp> out;
  for (const std::string& line : Lines(user)) {
    std::smatch m;
    if (!std::regex_match(line, m, re)) continue;
    if (auto p = Position(m[2].str())) out.push_back({m[1].str(), *p});
  }
  return out;
}

double MinFraction(const std::string& system) {
  static const std::regex re(R"(at least\s+([0-9.]+)\s*(percent|%))", std::regex::icase);
  std::smatch m;
  if (!std::regex_search(system, m, re)) return 0.0;
  return std::stod(m[1]) / 100.0;
}

std::string IdList(const std::vector<std::string>& ids) {
  std::string s;
  for (const std::string& id : ids) s += (s.empty() ? "" : ", ") + id;
  return s;
}

std::string Mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", 1000.0 * m);
  return buf;
}

PerfectChoice SelectFixation(const PromptText& t) {
  PerfectChoice c;
  const std::vector<Grasp> cands = CandidateGrasps(t.user);
  for (const Grasp& g : cands) {
    if (c.ids.size() < 3) c.ids.push_back(g.id);  // the guess when nothing can be read
  }
  const std::string instruction = Field(t.user, "Instruction").value_or("");
  const ReadDirection dir = ReadInstructionDirection(instruction, t.system);
  std::optional<std::array<double, 3>> current, first;
  if (auto f = Field(t.user, "Current object")) current = Position(*f);
  if (auto f = Field(t.user, "First object")) first = Position(*f);
  if (!current) current = first;
  if (dir.axis < 0 || !current || cands.size() < 3) {
    c.reason = dir.axis < 0 ? "no direction word in the instruction"
                            : "no current grasp or fewer than three candidates";
    return c;
  }
  // the total travel range along the axis: the extent of every grasp point shown
  const int a = dir.axis;
  double lo = (*current)[a], hi = (*current)[a];
  if (first) {
    lo = std::min(lo, (*first)[a]);
    hi = std::max(hi, (*first)[a]);
  }
  for (const Grasp& g : cands) {
    lo = std::min(lo, g.p[a]);
    hi = std::max(hi, g.p[a]);
  }
  const double range = hi - lo;
  const double min_move = MinFraction(t.system) * range;
  // the smallest adequate moves first: clear of the minimum by the rounding margin, then
  // those within the margin, then (never adequate) the rest of the right way
  struct Move {
    std::string id;
    double d;
    int tier;
  };
  std::vector<Move> moves;
  for (const Grasp& g : cands) {
    const double d = (g.p[a] - (*current)[a]) * dir.sign;
    const int tier = d >= min_move + kRoundingMargin ? 0 : (d >= min_move && d > 0 ? 1 : 2);
    moves.push_back({g.id, d, tier});
    if (tier < 2) c.adequate.push_back(g.id);
  }
  std::stable_sort(moves.begin(), moves.end(), [](const Move& x, const Move& y) {
    if (x.tier != y.tier) return x.tier < y.tier;
    return x.tier < 2 ? x.d < y.d : x.d > y.d;
  });
  c.ids.clear();
  std::string moved;
  int adequate = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    c.ids.push_back(moves[i].id);
    adequate += moves[i].tier < 2 ? 1 : 0;
    moved += (i ? ", " : "") + Mm(moves[i].d);
  }
  c.solved = true;
  const char axis_name[] = {'x', 'y', 'z'};
  c.reason = "\"" + dir.word + "\" is " + (dir.sign > 0 ? "+" : "-") + axis_name[a] +
             "; travel range " + Mm(range) + ", minimum move " + Mm(min_move) +
             "; the smallest adequate moves: ids " + IdList(c.ids) + " move " + moved +
             (adequate < 3 ? " (fewer than three candidates move far enough)" : "");
  return c;
}

struct ToolRead {
  std::string name;
  double size_mm = 0;
};

PerfectChoice SelectTool(const PromptText& t) {
  PerfectChoice c;
  // the candidate names from the user message, their characteristics from the system prompt
  std::vector<ToolRead> tools;
  std::string list = Field(t.user, "Action Target candidate").value_or("");
  list.erase(std::remove_if(list.begin(), list.end(),
                            [](char ch) { return ch == '[' || ch == ']' || ch == ' '; }),
             list.end());
  std::istringstream names(list);
  for (std::string name; std::getline(names, name, ',');) {
    if (name.empty()) continue;
    ToolRead tool{name, 0};
    for (const std::string& line : Lines(t.system)) {
      const std::string prefix = "- " + name + ":";
      if (line.rfind(prefix, 0) == 0)
        tool.size_mm = ReadSizeMm(line.substr(prefix.size())).value_or(0);
    }
    tools.push_back(tool);
  }
  if (tools.empty()) {
    c.reason = "no tool candidates in the prompt";
    return c;
  }
  c.ids = {tools.front().name};
  std::string held = Field(t.user, "Current object").value_or("");
  const auto held_it =
      std::find_if(tools.begin(), tools.end(), [&](const ToolRead& x) { return x.name == held; });
  const std::string instruction = Field(t.user, "Instruction").value_or("");
  const std::string text = Lower(instruction);
  // a named bit size
  if (auto size = ReadSizeMm(text)) {
    for (const ToolRead& x : tools) {
      if (std::abs(x.size_mm - *size) < 1e-6) {
        c.ids = {x.name};
        c.solved = true;
        c.reason = "the instruction names the " + x.name + " bit size";
        return c;
      }
    }
    c.reason = "no tool has the named size";
    return c;
  }
  // comparatives: relative to the tool held
  const int comparative = ReadComparative(instruction);
  const bool bigger = comparative > 0;
  if (comparative == 0 || held_it == tools.end()) {
    c.reason = held_it == tools.end() ? "a comparative, but no tool is held"
                                      : "no size and no comparative in the instruction";
    return c;
  }
  const double hs = held_it->size_mm;
  const ToolRead* best = nullptr;
  for (const ToolRead& x : tools) {
    const bool fits = bigger ? x.size_mm > hs : x.size_mm < hs;
    if (fits && (!best || std::abs(x.size_mm - hs) < std::abs(best->size_mm - hs))) best = &x;
  }
  if (!best) {
    c.reason = std::string("no tool is ") + (bigger ? "bigger" : "smaller") + " than " + held;
    return c;
  }
  c.ids = {best->name};
  c.solved = true;
  c.reason = std::string("the nearest tool ") + (bigger ? "bigger" : "smaller") + " than " + held +
             " is " + best->name;
  return c;
}

// the grip prompt's ranges ("- Opening width: 45.0 to 140.0 mm (the piece is 40.0 mm wide",
// "- Grasping force: 10.0 to 100.0 N") and the current setting ("width 85.0 mm, force 40.0 N")
struct GripRead {
  GripSetting setting;
  std::string reason;
  bool solved = false;
};

GripRead SelectGrip(const PromptText& t) {
  GripRead g;
  static const std::regex width_re(
      R"(- Opening width: ([0-9.]+) to ([0-9.]+) mm \(the piece is ([0-9.]+) mm wide)");
  static const std::regex force_re(R"(- Grasping force: ([0-9.]+) to ([0-9.]+) N)");
  static const std::regex current_re(R"(width ([0-9.]+) mm, force ([0-9.]+) N)");
  std::smatch w, f, c;
  const std::string current = Field(t.user, "Current object").value_or("");
  if (!std::regex_search(t.system, w, width_re) || !std::regex_search(t.system, f, force_re) ||
      !std::regex_search(current, c, current_re)) {
    g.reason = "the prompt states no grip ranges or no current setting";
    return g;
  }
  const GripLimits limits{std::stod(w[1]), std::stod(w[2]), std::stod(f[1]), std::stod(f[2]),
                          std::stod(w[3])};
  const GripSetting now{std::stod(c[1]), std::stod(c[2])};
  const GripIntent intent = ReadGripIntent(Field(t.user, "Instruction").value_or(""));
  g.setting = SolveGrip(intent, now, limits);
  g.solved = intent.force != 0 || intent.width != 0;
  g.reason = !g.solved ? "the instruction names no grip change"
                       : std::string(intent.slight ? "a slight" : "a large") + " change: " +
                             (intent.force > 0   ? "more force"
                              : intent.force < 0 ? "less force"
                                                 : "the force kept") +
                             (intent.width > 0   ? ", a wider opening"
                              : intent.width < 0 ? ", a narrower opening"
                                                 : "");
  return g;
}

json ContentFor(const Request& r) {
  switch (r.role) {
    case Role::kSelectFixation: {
      const PerfectChoice c = PerfectSelection(r);
      json j = json::object();
      for (std::size_t k = 0; k < c.ids.size(); ++k) {
        const std::string& id = c.ids[k];
        const bool numeric = !id.empty() && id.size() < 10 &&
                             id.find_first_not_of("0123456789") == std::string::npos;
        const std::string key = "new_grasp_" + std::to_string(k + 1);
        j[key] = numeric ? json(std::stoll(id)) : json(id);
      }
      j["reason"] = c.reason;
      return j;
    }
    case Role::kSelectTools: {
      const PerfectChoice c = PerfectSelection(r);
      return {{"new_tool", c.ids.empty() ? "" : c.ids.front()}, {"reason", c.reason}};
    }
    case Role::kSelectGrip: {
      const GripRead g = SelectGrip(TextOf(r));
      return {
          {"width_mm", g.setting.width_mm}, {"force_n", g.setting.force_n}, {"reason", g.reason}};
    }
    case Role::kInternal:
    case Role::kExternal:
      break;
  }
  // ground-truth verifiers: the judge's answer
  if (!r.oracle) {
    return {{"verdict", "NO"}, {"reason", "ground-truth verifier: no ground truth supplied"}};
  }
  const bool yes =
      r.role == Role::kInternal ? r.oracle->proposal_consistent : r.oracle->execution_succeeded;
  return {{"verdict", yes ? "YES" : "NO"},
          {"reason", std::string("ground-truth verifier: the judge says the ") +
                         (r.role == Role::kInternal ? "proposal is " : "execution is ") +
                         (yes ? "right" : "wrong")}};
}

}  // namespace

PerfectChoice PerfectSelection(const Request& request) {
  const PromptText t = TextOf(request);
  if (request.role == Role::kSelectTools) return SelectTool(t);
  if (request.role == Role::kSelectGrip) {
    const GripRead g = SelectGrip(t);
    return PerfectChoice{{GripId(g.setting)}, g.reason, g.solved};
  }
  return SelectFixation(t);
}

std::string PerfectModelBody(const Request& request) {
  const std::string text = ContentFor(request).dump();
  std::size_t prompt_chars = request.system_prompt.size();
  for (const ContentPart& p : request.user_content)
    prompt_chars += p.is_image() ? 0 : p.text.size();
  const auto prompt_tokens = static_cast<std::int64_t>(prompt_chars / 4);
  const auto completion_tokens = static_cast<std::int64_t>(text.size() / 4);
  json body = {
      {"id", "oracle"},
      {"object", "chat.completion"},
      {"created", 0},
      {"model", "oracle"},
      {"system_fingerprint", "oracle-perfect-model"},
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
