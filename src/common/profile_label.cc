#include "replanbench/common/profile_label.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "replanbench/common/error.h"

namespace replanbench {

VlmSpecName SplitVlmSpec(std::string_view spec) {
  VlmSpecName out;
  if (spec == kOracleSpec) {
    out.kind = VlmSpecKind::kOracle;
  } else if (spec == kPixelSpec) {
    out.kind = VlmSpecKind::kPixel;
  } else if (spec.starts_with(kSyntheticPrefix)) {
    out.kind = VlmSpecKind::kSynthetic;
    spec.remove_prefix(kSyntheticPrefix.size());
  }
  out.profile = std::string(spec);
  out.base = out.kind == VlmSpecKind::kSynthetic ? out.profile.substr(0, out.profile.find('{'))
                                                 : out.profile;
  return out;
}

std::string FormatNumber(double v) {
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

std::string FormatProfileLabel(const ProfileLabel& label) {
  if (label.overrides.empty()) return label.base;
  std::string out = label.base + "{";
  for (std::size_t i = 0; i < label.overrides.size(); ++i) {
    if (i) out += ",";
    out += label.overrides[i].first + "=" + FormatNumber(label.overrides[i].second);
  }
  return out + "}";
}

Result<std::optional<ProfileLabel>> ReadProfileLabel(const std::string& name) {
  const std::size_t open = name.find('{');
  if (open == std::string::npos) return std::optional<ProfileLabel>();
  auto fail = [&](const std::string& why) {
    return MakeError(ErrorCode::kParse,
                     "expected BASE{PARAMETER=NUMBER,...}, found \"" + name + "\" (" + why + ")");
  };
  if (name.back() != '}') return fail("no closing brace at the end");
  ProfileLabel label;
  label.base = name.substr(0, open);
  if (label.base.empty()) return fail("no configuration name before the brace");
  const std::string body = name.substr(open + 1, name.size() - open - 2);
  std::size_t at = 0;
  while (at <= body.size()) {
    std::size_t comma = body.find(',', at);
    if (comma == std::string::npos) comma = body.size();
    const std::string item = body.substr(at, comma - at);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) return fail("\"" + item + "\" is not PARAMETER=NUMBER");
    const std::string key = item.substr(0, eq), text = item.substr(eq + 1);
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE ||
        !std::isfinite(value)) {
      return fail("the value of " + key + " is not a number");
    }
    for (const auto& [k, v] : label.overrides) {
      if (k == key) return fail(key + " given twice");
    }
    label.overrides.emplace_back(key, value);
    at = comma + 1;
  }
  return std::optional<ProfileLabel>(std::move(label));
}

std::optional<ProfileLabel> ParseProfileLabel(const std::string& name, const std::string& where) {
  Result<std::optional<ProfileLabel>> label = ReadProfileLabel(name);
  if (!label) throw InputError(where + ": " + label.error().message);
  return *label;
}

}  // namespace replanbench
