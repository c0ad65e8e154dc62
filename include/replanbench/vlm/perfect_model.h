// The perfect model: the built-in `oracle` VLM configuration (`--vlm oracle`), the harness's
// ceiling.
//
// Naming: the *perfect model* is this model (configuration and label `oracle`); the `Oracle`
// struct of types.h is the ground-truth record the loop attaches to requests. The two meet only
// in the checkers, as stated below.
//
// - Its selectors (select_fixation, select_tools) are a model in the honest sense: they read
//   the rendered request exactly as a real HTTP model receives it — the system prompt and the
//   text parts of the user message — and never Request::oracle, Request::allowed_ids or
//   anything of the simulator. They parse the sign convention ("Left = +x, ..."), the minimum
//   displacement ("at least 10 percent of the total travel range"), the instruction, the
//   first and current grasp and the candidate poses (fixation), or the tool list with its
//   characteristics and the current tool (tools), and solve the instruction from those words
//   and numbers: the direction words under the prompt's convention, "a little" as the smallest
//   adequate move (the three right-way candidates with the smallest displacement that clears
//   the minimum by a rounding margin), a named bit size, and "bigger"/"smaller" as the nearest
//   tool that way from the one held.
// - Its checkers (internal, external) are *ground-truth verifiers*, not models: they answer
//   YES exactly when Request::oracle says the proposal is consistent / the execution
//   succeeded. Without an Oracle record they cannot verify and answer NO.
//
// Answers are written in the wire format a real model must use (a chat-completions body with
// the strict JSON object), so they travel through the same decoder and parser. Latency is
// modelled as 0 s. Results of the oracle are labelled `oracle`, never mixed with models.
//
// Pure functions of the request: thread-safe; nothing throws.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "replanbench/vlm/types.h"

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
// higher / raise / lift / above, down / lower / below, front / forward, back / backward.
// "left"/"right" naming an arm ("the left hand", "Shift the right slightly ...") is not a
// direction; with several directions the last one wins.
ReadDirection ReadInstructionDirection(const std::string& instruction,
                                       const std::string& convention_text);

// The perfect model's reading and choice for one request, for tests and the reason text.
struct PerfectChoice {
  std::vector<std::string> ids;  // fixation: three ids, best first; tools: one tool name
  std::string reason;
  bool solved = false;  // false: the prompt could not be read (the answer is then a guess)
};
PerfectChoice PerfectSelection(const Request& request);

// The wire body (chat.completion JSON) the perfect model returns for `request`.
std::string PerfectModelBody(const Request& request);

}  // namespace replanbench::vlm
