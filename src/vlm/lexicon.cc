#include "replanbench/vlm/lexicon.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <regex>
#include <utility>
#include <vector>

namespace replanbench::vlm {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> Words(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (char c : Lower(text)) {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      w += c;
    } else if (!w.empty()) {
      out.push_back(w);
      w.clear();
    }
  }
  if (!w.empty()) out.push_back(w);
  return out;
}

int Count(const std::string& text, const char* phrase) {
  int n = 0;
  for (auto p = text.find(phrase); p != std::string::npos; p = text.find(phrase, p + 1)) ++n;
  return n;
}

}  // namespace

ReadDirection ReadInstructionDirection(const std::string& instruction,
                                       const std::string& convention_text) {
  ReadDirection out;
  static const std::regex re(R"(\b(Front|Back|Left|Right|Up|Down)\s*=\s*([+-])\s*([xyz])\b)");
  std::map<std::string, std::pair<int, int>> convention;
  for (auto it = std::sregex_iterator(convention_text.begin(), convention_text.end(), re);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    convention[m[1].str()] = {m[3].str()[0] - 'x', m[2].str() == "+" ? 1 : -1};
  }
  static const std::map<std::string, std::string> kWords = {
      {"left", "Left"},      {"right", "Right"}, {"up", "Up"},         {"upward", "Up"},
      {"upwards", "Up"},     {"higher", "Up"},   {"raise", "Up"},      {"lift", "Up"},
      {"above", "Up"},       {"down", "Down"},   {"downward", "Down"}, {"downwards", "Down"},
      {"lower", "Down"},     {"below", "Down"},  {"front", "Front"},   {"forward", "Front"},
      {"forwards", "Front"}, {"back", "Back"},   {"backward", "Back"}, {"backwards", "Back"}};
  const std::vector<std::string> w = Words(instruction);
  for (std::size_t i = 0; i < w.size(); ++i) {
    auto k = kWords.find(w[i]);
    if (k == kWords.end()) continue;
    if (w[i] == "left" || w[i] == "right") {
      // an arm, not a direction: "the left hand", "Shift the right slightly ..."
      const std::string next = i + 1 < w.size() ? w[i + 1] : "";
      if (next == "hand" || next == "arm" || next == "gripper") continue;
      const std::string prev = i >= 1 ? w[i - 1] : "";
      const std::string before = i >= 2 ? w[i - 2] : "";
      const bool towards = before == "to" || before == "toward" || before == "towards" ||
                           before == "on" || before == "at";
      if ((prev == "the" || prev == "your") && !towards) continue;
    }
    auto c = convention.find(k->second);
    if (c == convention.end()) continue;
    out.axis = c->second.first;
    out.sign = c->second.second;
    out.word = k->second;
  }
  return out;
}

int ReadComparative(const std::string& instruction) {
  // each phrase counts once per occurrence; "too small" asks for a bigger one
  static const char* const kBigger[] = {"bigger", "larger", "thicker", "too small", "too tiny"};
  static const char* const kSmaller[] = {"smaller", "thinner", "tinier", "too big", "too large"};
  const std::string text = Lower(instruction);
  int score = 0;
  for (const char* w : kBigger) score += Count(text, w);
  for (const char* w : kSmaller) score -= Count(text, w);
  return score > 0 ? 1 : score < 0 ? -1 : 0;
}

std::optional<double> ReadSizeMm(const std::string& text) {
  static const std::regex re(R"(([0-9]+(?:\.[0-9]+)?)\s*mm\b)");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return std::nullopt;
  return std::stod(m[1]);
}

GripIntent ReadGripIntent(const std::string& instruction) {
  static const std::map<std::string, int> kForce = {
      {"firm", 1},     {"firmly", 1},   {"firmer", 1},  {"tight", 1},    {"tighter", 1},
      {"tightly", 1},  {"tighten", 1},  {"hard", 1},    {"harder", 1},   {"strong", 1},
      {"stronger", 1}, {"strongly", 1}, {"secure", 1},  {"securely", 1}, {"squeeze", 1},
      {"loose", -1},   {"loosen", -1},  {"looser", -1}, {"loosely", -1}, {"light", -1},
      {"lightly", -1}, {"lighter", -1}, {"gentle", -1}, {"gently", -1},  {"soft", -1},
      {"softer", -1},  {"softly", -1},  {"relax", -1},  {"slide", -1},   {"ease", -1}};
  static const std::map<std::string, int> kWidth = {{"open", 1},    {"wider", 1},     {"widen", 1},
                                                    {"narrow", -1}, {"narrower", -1}, {"close", -1},
                                                    {"closer", -1}};
  static const std::vector<std::string> kSlight = {"slight", "slightly", "little",  "bit",
                                                   "touch",  "tad",      "somewhat"};
  GripIntent out;
  int force = 0, width = 0;
  for (const std::string& w : Words(instruction)) {
    if (auto f = kForce.find(w); f != kForce.end()) force += f->second;
    if (auto k = kWidth.find(w); k != kWidth.end()) width += k->second;
    if (std::find(kSlight.begin(), kSlight.end(), w) != kSlight.end()) out.slight = true;
  }
  out.force = (force > 0) - (force < 0);
  out.width = (width > 0) - (width < 0);
  return out;
}

GripSetting SolveGrip(const GripIntent& intent, const GripSetting& current,
                      const GripLimits& limits) {
  const double fraction = intent.slight ? kGripSlightFraction : kGripLargeFraction;
  auto move = [&](double v, int dir, double lo, double hi) {
    const double x = std::clamp(v + dir * fraction * (hi - lo), lo, hi);
    return std::round(x * 10.0) / 10.0;
  };
  return {move(current.width_mm, intent.width, limits.width_min_mm, limits.width_max_mm),
          move(current.force_n, intent.force, limits.force_min_n, limits.force_max_n)};
}

}  // namespace replanbench::vlm
