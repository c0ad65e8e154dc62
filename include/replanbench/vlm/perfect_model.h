// The perfect model: the built-in `oracle` VLM configuration (`--vlm oracle`), the harness's
// ceiling, labelled `oracle`. Its selectors read only the rendered request (system prompt and
// the user message's text parts: the sign convention, the minimum fraction, the instruction, the
// grasps and candidates or the tools) with the instruction lexicon (lexicon.h), never
// Request::oracle or allowed_ids. Its checkers are ground-truth verifiers: YES exactly when
// Request::oracle says so, NO without one. Answers are chat-completions bodies (the same decoder
// and parser as real models); latency 0 s. Not to be confused with the `Oracle` record of
// types.h (docs/ARCHITECTURE.md, vlm).
//
// Pure functions of the request: thread-safe; nothing throws.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "replanbench/vlm/lexicon.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// The perfect model's reading and choice for one request, for tests and the reason text.
struct PerfectChoice {
  std::vector<std::string> ids;  // fixation: three ids, best first; tools: one tool name
  std::string reason;
  bool solved = false;  // false: the prompt could not be read (the answer is then a guess)
  // fixation: every candidate that moves the instructed way by at least the prompt's minimum
  // move (the ids a consistent proposal draws from), in prompt order
  std::vector<std::string> adequate;
};
PerfectChoice PerfectSelection(const Request& request);

// The wire body (chat.completion JSON) the perfect model returns for `request`.
std::string PerfectModelBody(const Request& request);

}  // namespace replanbench::vlm
