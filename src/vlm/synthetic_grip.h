// The synthetic models' grip selection (internal to the vlm module; synthetic.h documents the
// models). Pure: thread-safe.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "replanbench/common/rng.h"
#include "replanbench/vlm/synthetic_profile.h"
#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

struct GripAnswerText {
  nlohmann::json object;  // the JSON answer
  std::string plain;      // the same answer in the plain-text form
};

// The grip answer of profile `p` to `req` (Role::kSelectGrip), from what the prompt shows (the
// instruction, the current setting, the ranges): the built-in answer (SolveGrip over
// ReadGripIntent), with the profile's fixation error rates carried over: p_opposite every named
// parameter moved the other way, p_too_small a change of 1 % of the range (slight) or of a slight
// change (large), p_out_of_set a setting outside the ranges (a width the piece does not fit in, or
// a force past the top). After feedback on the instruction, p_repair gives the built-in answer.
GripAnswerText SyntheticGrip(const SyntheticProfile& p, const Request& req, Rng& rng);

}  // namespace replanbench::vlm
