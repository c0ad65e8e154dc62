// Synthetic models: seeded, deterministic stand-ins for the paper's three configurations.
//
// A profile (configs/synthetic_profiles.json, strict-loaded) gives per-call behaviour rates.
// The model sees the Request's Oracle (ground truth filled by the loop) and writes its answer in
// the wire format of a real model: JSON text in a chat-completions-shaped response body, which
// the same decoder and parser as the HTTP path then read. Latency is drawn from a per-role
// log-normal and reported as modelled (Response::latency_modelled); nothing sleeps. Results from
// synthetic models are synthetic and are labelled so wherever they appear.
//
// Without an Oracle a synthetic model cannot be right: selection then picks uniformly among the
// allowed ids and verdicts are coin flips at the profile's base rates (documented, not hidden).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include "replanbench/vlm/types.h"

namespace replanbench::vlm {

// Per-role latency: log-normal with the given mean (s) and log-space sigma.
struct LatencyModel {
  double mean_s = 1.0;
  double sigma = 0.3;
};

// Token counts modelled per call.
struct TokenModel {
  double reasoning_tokens_median = 0.0;  // 0 for non-reasoning configurations
  double reasoning_tokens_sigma = 0.5;
  double tokens_per_image = 765.0;       // a 640x480 image at detail "auto" (OpenAI's tiling)
};

// Output-format failure rates, applied to every role, per call, in this order.
struct FormatModel {
  double p_code_fence = 0.0;   // JSON wrapped in a ```json fence (recoverable)
  double p_prose_wrap = 0.0;   // prose before/after the JSON object (recoverable)
  double p_plain_text = 0.0;   // the paper's plain-text format instead of JSON (recoverable)
  double p_truncated = 0.0;    // cut mid-object with finish_reason "length" (kTruncated)
  double p_wrong_keys = 0.0;   // JSON with renamed keys (kSchemaError)
};

struct SyntheticProfile {
  std::string name;
  std::string model_id;  // reported as Response::model, e.g. "synthetic/o4-mini"

  // Fixation selection, per call (exclusive, in this order; the remainder is a correct answer):
  double p_opposite = 0.0;    // all three ids move the opposite way (sign error)
  double p_too_small = 0.0;   // all three ids move the right way but by < 10% of travel
  double p_out_of_set = 0.0;  // one id not in the candidate set (a hallucinated id)
  // Given a correct first choice, the chance that the second or third id is invalid (this
  // separates the paper's Selection Success from Task Success).
  double p_fallback_invalid = 0.0;

  // Tool selection, per call (exclusive): a wrong in-set tool; a tool outside the set.
  double p_wrong_tool = 0.0;
  double p_tool_out_of_set = 0.0;

  // Internal checker: P(NO | proposal inconsistent) and P(NO | proposal consistent).
  double internal_detection = 1.0;
  double internal_false_alarm = 0.0;

  // External checker. P(NO | execution succeeded) = sigmoid(fn_logit_base
  //   + fn_logit_occlusion * (1 - min(visible_before, visible_after))
  //   + fn_logit_lighting * |ln(lighting_scale)|);
  // P(YES | execution failed) = external_false_positive.
  double fn_logit_base = -5.0;
  double fn_logit_occlusion = 0.0;
  double fn_logit_lighting = 0.0;
  double external_false_positive = 0.0;

  FormatModel format;
  std::map<Role, LatencyModel> latency;
  TokenModel tokens;

  // The external checker's false-negative probability for an oracle.
  double ExternalFalseNegative(const Oracle& o) const;
};

// Loads every profile in `file` (default: DataPath("configs/synthetic_profiles.json")).
// Strict: unknown keys, probabilities outside [0, 1], exclusive rates summing above 1 and
// missing roles are InputErrors naming the file and path.
std::map<std::string, SyntheticProfile> LoadSyntheticProfiles(
    const std::filesystem::path& file = {});

// The wire-format body a synthetic model returns for `request`, drawn with `seed`: a
// chat-completions response JSON text, plus the modelled latency. Exposed for tests and for the
// convergence checks; the synthetic Client wraps it.
struct SyntheticReply {
  std::string body;        // chat.completion JSON
  double latency_s = 0.0;  // modelled
};
SyntheticReply SyntheticAnswer(const SyntheticProfile& profile, const Request& request,
                               std::uint64_t seed);

}  // namespace replanbench::vlm
