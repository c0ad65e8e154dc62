#include "replanbench/vlm/answer.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "replanbench/common/enum_names.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

const char* kFixationSchema = R"({
  "type": "object",
  "properties": {
    "new_grasp_1": {"type": "integer", "description": "id of the best Action Target candidate"},
    "new_grasp_2": {"type": "integer", "description": "id of the second choice"},
    "new_grasp_3": {"type": "integer", "description": "id of the third choice"},
    "reason": {"type": "string", "description": "explanation of the selection rationale"}
  },
  "required": ["new_grasp_1", "new_grasp_2", "new_grasp_3", "reason"],
  "additionalProperties": false
})";

const char* kToolSchema = R"({
  "type": "object",
  "properties": {
    "new_tool": {"type": "string", "description": "name of the selected tool candidate"},
    "reason": {"type": "string", "description": "explanation of the selection rationale"}
  },
  "required": ["new_tool", "reason"],
  "additionalProperties": false
})";

const char* kGripSchema = R"({
  "type": "object",
  "properties": {
    "width_mm": {"type": "number", "description": "new opening width of the gripper in mm"},
    "force_n": {"type": "number", "description": "new grasping force of the gripper in N"},
    "reason": {"type": "string", "description": "explanation of the selection rationale"}
  },
  "required": ["width_mm", "force_n", "reason"],
  "additionalProperties": false
})";

const char* kVerdictSchema = R"({
  "type": "object",
  "properties": {
    "verdict": {"type": "string", "enum": ["YES", "NO"]},
    "reason": {"type": "string", "description": "brief explanation, required when NO"}
  },
  "required": ["verdict", "reason"],
  "additionalProperties": false
})";

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

char Lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

// case-insensitive search for an ASCII needle
std::size_t FindNoCase(std::string_view hay, std::string_view needle, std::size_t from = 0) {
  if (needle.empty() || hay.size() < needle.size()) return std::string_view::npos;
  for (std::size_t i = from; i + needle.size() <= hay.size(); ++i) {
    bool eq = true;
    for (std::size_t k = 0; k < needle.size(); ++k) {
      if (Lower(hay[i + k]) != Lower(needle[k])) {
        eq = false;
        break;
      }
    }
    if (eq) return i;
  }
  return std::string_view::npos;
}

// removes <think>...</think> blocks; an unclosed block swallows the rest
std::string StripThink(std::string_view s, bool* changed) {
  std::string out;
  std::size_t pos = 0;
  *changed = false;
  while (pos < s.size()) {
    std::size_t open = FindNoCase(s, "<think>", pos);
    if (open == std::string_view::npos) {
      out.append(s.substr(pos));
      break;
    }
    *changed = true;
    out.append(s.substr(pos, open - pos));
    std::size_t close = FindNoCase(s, "</think>", open + 7);
    if (close == std::string_view::npos) return out;
    pos = close + 8;
  }
  // a stray closing tag (the opening one was consumed by the server's template)
  std::size_t close = FindNoCase(out, "</think>");
  if (close != std::string::npos) {
    *changed = true;
    out = out.substr(close + 8);
  }
  return out;
}

// the content of the first ``` fenced block (language tag dropped), if any
bool StripFence(std::string_view s, std::string* out) {
  std::size_t open = s.find("```");
  if (open == std::string_view::npos) return false;
  std::size_t line_end = s.find('\n', open + 3);
  if (line_end == std::string_view::npos) return false;
  std::size_t close = s.find("```", line_end + 1);
  if (close == std::string_view::npos) close = s.size();  // unclosed fence: take the rest
  *out = std::string(s.substr(line_end + 1, close - line_end - 1));
  return true;
}

// end index (exclusive) of the balanced object starting at s[start] == '{', string- and
// escape-aware; npos when unbalanced
std::size_t BalancedEnd(std::string_view s, std::size_t start) {
  int depth = 0;
  bool in_string = false;
  bool escaped = false;
  for (std::size_t i = start; i < s.size(); ++i) {
    const char c = s[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '{') {
      if (++depth > 64) return std::string_view::npos;  // absurd nesting: give up
    } else if (c == '}') {
      if (--depth == 0) return i + 1;
    }
  }
  return std::string_view::npos;
}

// the first balanced {...} that parses as a JSON object
bool FirstObject(std::string_view s, json* out, bool* whole) {
  constexpr int kMaxStarts = 64;  // bounds the work on pathological text
  int starts = 0;
  for (std::size_t start = s.find('{'); start != std::string_view::npos && starts++ < kMaxStarts;
       start = s.find('{', start + 1)) {
    const std::size_t end = BalancedEnd(s, start);
    if (end == std::string_view::npos) continue;
    json j = json::parse(s.substr(start, end - start), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) continue;
    *out = std::move(j);
    *whole = (start == 0 && end == s.size());
    return true;
  }
  return false;
}

void Fail(ParseResult* r, Outcome o, std::string msg) {
  r->outcome = o;
  r->answer = Answer{};
  r->error = std::move(msg);
}

std::string Describe(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

// checks that `obj` has exactly `keys`
bool CheckKeys(const json& obj, const std::vector<const char*>& keys, ParseResult* r) {
  for (const char* k : keys) {
    if (!obj.contains(k)) {
      Fail(r, Outcome::kSchemaError, std::string("missing key \"") + k + "\"");
      return false;
    }
  }
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known =
        std::any_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; });
    if (!known) {
      Fail(r, Outcome::kSchemaError, "unexpected key \"" + it.key() + "\"");
      return false;
    }
  }
  return true;
}

bool ReadReason(const json& obj, ParseResult* r) {
  const json& reason = obj["reason"];
  if (!reason.is_string()) {
    Fail(r, Outcome::kSchemaError, "\"reason\" must be a string, found " + Describe(reason));
    return false;
  }
  r->answer.reason = reason.get<std::string>();
  return true;
}

bool AllDigits(std::string_view s) {
  return !s.empty() && s.size() <= 9 &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool ReadId(const json& v, const char* key, ParseResult* r, std::string* id) {
  if (v.is_number_integer() || v.is_number_unsigned()) {
    *id = std::to_string(v.get<std::int64_t>());
    return true;
  }
  if (v.is_string() && AllDigits(Trim(v.get<std::string>()))) {
    *id = std::to_string(std::stoll(std::string(Trim(v.get<std::string>()))));
    if (std::find(r->extraction.begin(), r->extraction.end(), "id_string_to_int") ==
        r->extraction.end()) {
      r->extraction.push_back("id_string_to_int");
    }
    return true;
  }
  Fail(r, Outcome::kSchemaError,
       std::string("\"") + key + "\" must be an integer id, found " + Describe(v));
  return false;
}

// a grip value: a JSON number (no string, no null), finite, at 0.1 resolution
bool ReadGripValue(const json& obj, const char* key, ParseResult* r, double* out) {
  const json& v = obj[key];
  if (!v.is_number()) {
    Fail(r, Outcome::kSchemaError,
         std::string("\"") + key + "\" must be a number, found " + Describe(v));
    return false;
  }
  const double x = v.get<double>();
  if (!std::isfinite(x) || std::abs(x) > 1e6) {
    Fail(r, Outcome::kSchemaError, std::string("\"") + key + "\" must be a finite number");
    return false;
  }
  *out = std::round(x * 10.0) / 10.0;
  return true;
}

bool ReadVerdictWord(std::string_view word, Verdict* v, bool* normalised) {
  std::string w(Trim(word));
  const std::string_view original = word;
  // drop markdown emphasis and trailing punctuation
  while (!w.empty() && (w.back() == '.' || w.back() == '!' || w.back() == '*' || w.back() == ',' ||
                        w.back() == ':')) {
    w.pop_back();
  }
  while (!w.empty() && w.front() == '*') w.erase(w.begin());
  std::string upper = w;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (upper == "YES") {
    *v = Verdict::kYes;
  } else if (upper == "NO") {
    *v = Verdict::kNo;
  } else {
    return false;
  }
  *normalised = (original != VerdictName(*v));
  return true;
}

void ValidateObject(Role role, const json& obj, ParseResult* r) {
  r->outcome = Outcome::kOk;
  switch (role) {
    case Role::kSelectFixation: {
      if (!CheckKeys(obj, {"new_grasp_1", "new_grasp_2", "new_grasp_3", "reason"}, r)) return;
      for (const char* k : {"new_grasp_1", "new_grasp_2", "new_grasp_3"}) {
        std::string id;
        if (!ReadId(obj[k], k, r, &id)) return;
        r->answer.ids.push_back(id);
      }
      if (!ReadReason(obj, r)) return;
      break;
    }
    case Role::kSelectTools: {
      if (!CheckKeys(obj, {"new_tool", "reason"}, r)) return;
      if (!obj["new_tool"].is_string()) {
        Fail(r, Outcome::kSchemaError,
             "\"new_tool\" must be a string, found " + Describe(obj["new_tool"]));
        return;
      }
      r->answer.tool = std::string(Trim(obj["new_tool"].get<std::string>()));
      if (!ReadReason(obj, r)) return;
      break;
    }
    case Role::kSelectGrip: {
      if (!CheckKeys(obj, {"width_mm", "force_n", "reason"}, r)) return;
      GripSetting g;
      if (!ReadGripValue(obj, "width_mm", r, &g.width_mm)) return;
      if (!ReadGripValue(obj, "force_n", r, &g.force_n)) return;
      r->answer.grip = g;
      if (!ReadReason(obj, r)) return;
      break;
    }
    case Role::kInternal:
    case Role::kExternal: {
      if (!CheckKeys(obj, {"verdict", "reason"}, r)) return;
      const json& v = obj["verdict"];
      bool normalised = false;
      if (!v.is_string() ||
          !ReadVerdictWord(v.get<std::string>(), &r->answer.verdict, &normalised)) {
        Fail(r, Outcome::kSchemaError,
             "\"verdict\" must be \"YES\" or \"NO\", found " + Describe(v));
        return;
      }
      if (normalised) r->extraction.push_back("verdict_normalised");
      if (!ReadReason(obj, r)) return;
      break;
    }
  }
}

// domain rules: ids unique, three of them, in the candidate set; the tool in the set; the grip
// setting inside the gripper's ranges
void ValidateDomain(Role role, const std::vector<std::string>& allowed, const GripLimits* grip,
                    ParseResult* r) {
  if (r->outcome != Outcome::kOk) return;
  if (role == Role::kSelectGrip) {
    const std::string why = grip && r->answer.grip ? CheckGripSetting(*r->answer.grip, *grip) : "";
    if (!why.empty()) Fail(r, Outcome::kInvalidIds, why);
    return;
  }
  if (role == Role::kSelectFixation) {
    if (r->answer.ids.size() != 3) {
      Fail(r, Outcome::kInvalidIds,
           "expected 3 ids, found " + std::to_string(r->answer.ids.size()));
      return;
    }
    std::set<std::string> seen;
    for (const auto& id : r->answer.ids) {
      if (!seen.insert(id).second) {
        Fail(r, Outcome::kInvalidIds, "id " + id + " is repeated");
        return;
      }
      if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), id) == allowed.end()) {
        Fail(r, Outcome::kInvalidIds, "id " + id + " is not in the candidate set");
        return;
      }
    }
  } else if (role == Role::kSelectTools) {
    if (!allowed.empty() &&
        std::find(allowed.begin(), allowed.end(), r->answer.tool) == allowed.end()) {
      Fail(r, Outcome::kInvalidIds, "tool \"" + r->answer.tool + "\" is not a candidate");
    }
  }
}

// the rest of the text after "Reason:" on, quotes stripped
std::string ReasonAfter(std::string_view text) {
  std::size_t at = FindNoCase(text, "reason");
  if (at == std::string_view::npos) return "";
  std::size_t colon = text.find(':', at);
  if (colon == std::string_view::npos || colon > at + 8) return "";
  std::string_view rest = text.substr(colon + 1);
  while (!rest.empty() && (rest.front() == '*' || IsSpace(rest.front()))) rest.remove_prefix(1);
  std::string reason(Trim(rest));
  auto strip = [&](std::string_view open, std::string_view close) {
    if (reason.size() >= open.size() + close.size() && reason.starts_with(open) &&
        reason.ends_with(close)) {
      reason = reason.substr(open.size(), reason.size() - open.size() - close.size());
    }
  };
  strip("\xE2\x80\x98", "\xE2\x80\x99");  // ‘ ’
  strip("'", "'");
  strip("\"", "\"");
  return std::string(Trim(reason));
}

// the paper's plain-text output format
bool PlainText(Role role, std::string_view text, ParseResult* r) {
  r->outcome = Outcome::kOk;
  if (role == Role::kSelectFixation) {
    for (int k = 1; k <= 3; ++k) {
      const std::string label = "new grasp " + std::to_string(k);
      std::size_t at = FindNoCase(text, label);
      if (at == std::string_view::npos) return false;
      std::size_t i = at + label.size();
      while (i < text.size() && text[i] != '\n' &&
             !std::isdigit(static_cast<unsigned char>(text[i])))
        ++i;
      std::size_t j = i;
      while (j < text.size() && j - i < 9 && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
      if (j == i) return false;
      r->answer.ids.push_back(std::to_string(std::stoll(std::string(text.substr(i, j - i)))));
    }
    r->answer.reason = ReasonAfter(text);
    return true;
  }
  if (role == Role::kSelectGrip) {
    // "New width: 85.0 mm" and "New force: 40.0 N"
    GripSetting g;
    const std::pair<const char*, double*> fields[] = {{"new width", &g.width_mm},
                                                      {"new force", &g.force_n}};
    for (const auto& [label, value] : fields) {
      std::size_t at = FindNoCase(text, label);
      if (at == std::string_view::npos) return false;
      std::size_t i = at + std::string_view(label).size();
      while (i < text.size() && (text[i] == ':' || text[i] == ' ' || text[i] == '*')) ++i;
      std::size_t j = i;
      while (j < text.size() && j - i < 12 &&
             (std::isdigit(static_cast<unsigned char>(text[j])) || text[j] == '.')) {
        ++j;
      }
      if (j == i || text.substr(i, j - i).find_first_of("0123456789") == std::string::npos) {
        return false;
      }
      *value = std::round(std::stod(std::string(text.substr(i, j - i))) * 10.0) / 10.0;
    }
    r->answer.grip = g;
    r->answer.reason = ReasonAfter(text);
    return true;
  }
  if (role == Role::kSelectTools) {
    std::size_t at = FindNoCase(text, "new tool");
    if (at == std::string_view::npos) return false;
    std::size_t i = at + 8;
    while (i < text.size() && (text[i] == ':' || text[i] == ' ' || text[i] == '\t' ||
                               text[i] == '*' || text[i] == '`')) {
      ++i;
    }
    std::size_t j = i;
    while (j < text.size() && !IsSpace(text[j]) && text[j] != ',' && text[j] != '*' &&
           text[j] != '`') {
      ++j;
    }
    if (j == i) return false;
    r->answer.tool = std::string(text.substr(i, j - i));
    r->answer.reason = ReasonAfter(text);
    return true;
  }
  // verdict: "Verdict: NO", or the first word YES/NO
  std::string_view rest = text;
  std::size_t at = FindNoCase(text, "verdict");
  if (at != std::string_view::npos && at + 7 < text.size() && text[at + 7] == ':') {
    rest = text.substr(at + 8);
  }
  rest = Trim(rest);
  std::size_t end = 0;
  while (end < rest.size() && !IsSpace(rest[end])) ++end;
  bool normalised = false;
  if (!ReadVerdictWord(rest.substr(0, end), &r->answer.verdict, &normalised)) return false;
  std::string reason = ReasonAfter(rest);
  if (reason.empty()) reason = std::string(Trim(rest.substr(end)));
  r->answer.reason = reason;
  return true;
}

}  // namespace

const std::string& AnswerSchema(Role role) {
  static const std::string fixation = json::parse(kFixationSchema).dump();
  static const std::string tools = json::parse(kToolSchema).dump();
  static const std::string verdict = json::parse(kVerdictSchema).dump();
  static const std::string grip = json::parse(kGripSchema).dump();
  switch (role) {
    case Role::kSelectGrip:
      return grip;
    case Role::kSelectFixation:
      return fixation;
    case Role::kSelectTools:
      return tools;
    default:
      return verdict;
  }
}

const char* AnswerSchemaName(Role role) {
  static constexpr auto kSchemaNames = std::to_array<EnumName<Role>>({
      {Role::kSelectFixation, "fixation_selection"},
      {Role::kSelectTools, "tool_selection"},
      {Role::kInternal, "internal_verdict"},
      {Role::kExternal, "external_verdict"},
      {Role::kSelectGrip, "grip_selection"},
  });
  static_assert(CoversEnum(kSchemaNames));
  return NameOf(kSchemaNames, role, "answer");
}

ParseResult ParseAnswer(Role role, std::string_view raw_text, std::string_view finish_reason,
                        const std::vector<std::string>& allowed_ids, const GripLimits* grip) {
  ParseResult r;
  // classify before parsing
  if (finish_reason == "length" || finish_reason == "incomplete" ||
      finish_reason == "max_output_tokens") {
    Fail(&r, Outcome::kTruncated,
         "the answer was cut at the token cap (finish_reason " + std::string(finish_reason) + ")");
    return r;
  }
  if (finish_reason == "content_filter") {
    Fail(&r, Outcome::kContentFilter, "the answer was withheld by the content filter");
    return r;
  }
  std::string_view text = raw_text;
  if (text.starts_with("\xEF\xBB\xBF")) {
    text.remove_prefix(3);
    r.extraction.push_back("strip_bom");
  }
  std::string_view trimmed = Trim(text);
  if (trimmed.size() != text.size()) r.extraction.push_back("trim");
  if (trimmed.empty()) {
    Fail(&r, Outcome::kEmpty, "the model returned no text");
    return r;
  }
  bool thought = false;
  std::string body = StripThink(trimmed, &thought);
  if (thought) {
    r.extraction.push_back("strip_think");
    body = std::string(Trim(body));
    if (body.empty()) {
      Fail(&r, Outcome::kEmpty, "the model returned only a <think> block");
      return r;
    }
  }
  std::string fenced;
  if (StripFence(body, &fenced)) {
    r.extraction.push_back("strip_code_fence");
    body = std::string(Trim(fenced));
  }
  json obj;
  bool whole = false;
  if (FirstObject(body, &obj, &whole)) {
    if (!whole) r.extraction.push_back("first_balanced_object");
    ValidateObject(role, obj, &r);
    ValidateDomain(role, allowed_ids, grip, &r);
    return r;
  }
  ParseResult plain;
  plain.extraction = r.extraction;
  if (PlainText(role, body, &plain)) {
    plain.extraction.push_back("plain_text_fallback");
    ValidateDomain(role, allowed_ids, grip, &plain);
    return plain;
  }
  Fail(&r, Outcome::kParseError,
       body.find('{') != std::string::npos ? "no complete JSON object in the answer"
                                           : "no JSON object and no plain-text answer found");
  return r;
}

}  // namespace replanbench::vlm
