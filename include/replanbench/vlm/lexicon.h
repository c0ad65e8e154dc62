// The instruction lexicon: how the built-in models (the synthetic models, synthetic.h, and the
// perfect model, perfect_model.h) read the words of a human instruction and of a tool's
// characteristics. One vocabulary for every model, tested against every phrase the scenario
// generator writes (scripts/gen_scenarios.py). Pure functions: thread-safe; nothing throws.
#pragma once

#include <optional>
#include <string>

#include "replanbench/common/grip.h"

namespace replanbench::vlm {

// A direction read from an instruction under the prompt's convention: the axis (0 = x,
// 1 = y, 2 = z) and the sign, with the convention word it came from ("Left"); axis -1 when no
// direction word was found.
struct ReadDirection {
  int axis = -1;
  int sign = 0;
  std::string word;
};

// Reads the direction of `instruction` under the convention text (the prompt's
// "Front = -z, Back = +z, Left = +x, Right = -x, Up = +y, Down = -y" line). Synonyms: up /
// upward(s) / higher / raise / lift / above, down / downward(s) / lower / below, front /
// forward(s), back / backward(s). "left"/"right" naming an arm ("the left hand", "Shift the
// right slightly ...") is not a direction; with several directions the last one wins.
ReadDirection ReadInstructionDirection(const std::string& instruction,
                                       const std::string& convention_text);

// +1 when the instruction asks for a bigger tool ("bigger", "larger", "thicker", "too small",
// "too tiny"), -1 for a smaller one ("smaller", "thinner", "tinier", "too big", "too large"),
// 0 for neither or a tie; case-insensitive, each phrase counted per occurrence.
int ReadComparative(const std::string& instruction);

// The first size in millimetres a text names ("a 2.5 mm hex bit" -> 2.5), or nullopt.
std::optional<double> ReadSizeMm(const std::string& text);

// What a grip instruction asks for: a direction per parameter (+1 more, -1 less, 0 not named)
// and whether the change is slight. Force: firm / firmly / firmer / tight(er/ly) / tighten /
// hard(er) / strong(er/ly) / secure(ly) / squeeze -> +1; loose(n/r/ly) / light(ly/er) /
// gentle / gently / soft(er/ly) / relax / slide / ease -> -1. Width: open / wider / widen -> +1,
// narrow(er) / close(r) -> -1. Slight: slight(ly) / little / bit / touch / tad / somewhat. With
// words of both directions for one parameter the counts decide (a tie: 0).
struct GripIntent {
  int width = 0;
  int force = 0;
  bool slight = false;
};
GripIntent ReadGripIntent(const std::string& instruction);

// The built-in models' grip answer to `intent` from `current`: each named parameter moves by
// kGripSlightFraction (slight) or kGripLargeFraction of its range in its direction, clamped into
// `limits` (the scenario generator keeps the large changes clear of the ends); the others keep
// their value. Rounded to 0.1 mm / 0.1 N.
inline constexpr double kGripSlightFraction = 0.12;
inline constexpr double kGripLargeFraction = 0.45;
GripSetting SolveGrip(const GripIntent& intent, const GripSetting& current,
                      const GripLimits& limits);

}  // namespace replanbench::vlm
