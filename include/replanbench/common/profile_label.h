// The name of a synthetic VLM configuration with overridden profile parameters, one format for
// the writer (vlm::ParseVlmSpec, the grid's sweep) and the reader (the report's sweep table):
//
//   synthetic:o4-mini{fn_logit_base=-1.5}              one parameter set to -1.5
//   synthetic:o4-mini{fn_logit_base=-1.5,p_repair=0.2} several, in the order given
//
// Values are written in the shortest text that reads back to the same double (FormatNumber), so
// a label is stable across runs and platforms. Thread-safe (pure functions).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "replanbench/common/error.h"

namespace replanbench {

// What a --vlm spec names: the built-in perfect model ("oracle"), the built-in pixel agent
// ("pixel"), a synthetic profile
// ("synthetic:PROFILE", optionally with a "{...}" label suffix) or an entry of a VLM
// configuration file (any other name).
enum class VlmSpecKind { kOracle, kPixel, kSynthetic, kConfigured };
inline constexpr std::string_view kOracleSpec = "oracle";
inline constexpr std::string_view kPixelSpec = "pixel";
inline constexpr std::string_view kSyntheticPrefix = "synthetic:";

struct VlmSpecName {
  VlmSpecKind kind = VlmSpecKind::kConfigured;
  std::string profile;  // synthetic: the spec after the prefix ("o4-mini{p=1}"); else the spec
  std::string base;     // `profile` up to a "{" ("o4-mini"); the spec itself when not synthetic
};

// The kind and profile of `spec`, the one place the "synthetic:" prefix is taken apart.
VlmSpecName SplitVlmSpec(std::string_view spec);

struct ProfileLabel {
  std::string base;                                       // "synthetic:o4-mini"
  std::vector<std::pair<std::string, double>> overrides;  // in the label's order
};

// "-1.5", "0.2", "3", "1e-06": the shortest decimal text that reads back to `v` (%.17g at most).
std::string FormatNumber(double v);

// "base{name=value,...}"; `base` alone when there are no overrides.
std::string FormatProfileLabel(const ProfileLabel& label);

// The label of `name`: nullopt when `name` has no "{...}" suffix (a plain configuration name).
// A malformed suffix (no closing brace, an empty name, a value that is not a number, a name given
// twice) is an Error (kParse) "expected ..., found ...".
[[nodiscard]] Result<std::optional<ProfileLabel>> ReadProfileLabel(const std::string& name);
// The same for user input: a malformed suffix is an InputError "WHERE: expected ..., found ...".
std::optional<ProfileLabel> ParseProfileLabel(const std::string& name, const std::string& where);

}  // namespace replanbench
