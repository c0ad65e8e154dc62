#include "replanbench/vlm/lexicon.h"

#include <cctype>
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

}  // namespace replanbench::vlm
