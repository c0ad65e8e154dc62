// Synthetic profiles: the parameters of a synthetic model's simulated behaviour
// (configs/synthetic_profiles.json), their strict loader and the named parameters a
// "synthetic:PROFILE{name=value}" label or a grid's sweep can set. A profile is simulated
// behaviour, not a measurement of a model (docs/ARCHITECTURE.md, vlm).
//
// Units: seconds of modelled latency, tokens, probabilities in [0, 1]. Threads: a loaded profile
// is a plain value. Errors: InputError naming the file and JSON path, or the label, for a bad
// file, an unknown profile or parameter, or a value out of its range.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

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
  double tokens_per_image = 765.0;  // a 640x480 image at detail "auto" (OpenAI's tiling)
};

// Output-format failure rates, applied to every role, per call, in this order.
struct FormatModel {
  double p_code_fence = 0.0;  // JSON wrapped in a ```json fence (recoverable)
  double p_prose_wrap = 0.0;  // prose before/after the JSON object (recoverable)
  double p_plain_text = 0.0;  // the paper's plain-text format instead of JSON (recoverable)
  double p_truncated = 0.0;   // cut mid-object with finish_reason "length" (kTruncated)
  double p_wrong_keys = 0.0;  // JSON with renamed keys (kSchemaError)
};

// The kind of error in a proposal under internal review (kNone: consistent).
enum class ProposalError { kNone, kOpposite, kTooSmall, kFallback, kWrongTool };
const char* ProposalErrorName(ProposalError e);  // "none", "opposite", "too_small", ...

struct SyntheticProfile {
  std::string name;
  std::string model_id;  // reported as Response::model, e.g. "synthetic/o4-mini"

  // Fixation selection, per call (exclusive, in this order; the remainder is a correct answer):
  double p_opposite = 0.0;    // the ids move the opposite way (sign error)
  double p_too_small = 0.0;   // the ids move the right way but by < the minimum fraction
  double p_out_of_set = 0.0;  // one id not in the candidate set (a hallucinated id)
  // Given a correct first choice, the chance that the second or third id is invalid (this
  // separates the paper's Selection Success from Task Success).
  double p_fallback_invalid = 0.0;
  // Spread of the magnitude preference, in travel fractions (0.05: nearly always the smallest
  // adequate move; 1: nearly uniform).
  double magnitude_scale = 0.1;

  // Memory of the episode, after feedback in the current instruction (both tasks): P(the last
  // rejected proposal again); else P(a correct answer avoiding the rejected ids).
  double p_repropose = 0.0;
  double p_repair = 0.0;

  // Tool selection, per call (exclusive): a wrong in-set tool (the nearest other size); a tool
  // outside the set; for a comparative instruction also the reversed comparative (the nearest
  // tool the other way from the held one) and an overshoot (two sizes the asked way).
  double p_wrong_tool = 0.0;
  double p_tool_out_of_set = 0.0;
  double p_comparative_reversed = 0.0;
  double p_comparative_overshoot = 0.0;

  // Internal checker: P(NO | error of a kind) and P(NO | proposal consistent).
  double internal_detection = 1.0;  // kOpposite (and any inconsistency without candidates)
  double internal_detection_too_small = 1.0;
  double internal_detection_fallback = 1.0;
  double internal_detection_wrong_tool = 1.0;
  double internal_false_alarm = 0.0;

  // External checker, logistic in the image evidence e (ImageEvidence):
  //   P(NO | succeeded) = sigmoid(fn_logit_base
  //     + fn_logit_occlusion * (1 - min(visible_before, visible_after))
  //     + fn_logit_lighting * max(0, ln(luminance_ref / luminance_after))
  //     + fn_logit_motion * (1 - min(1, motion / motion_ref))
  //     + fn_logit_contrast * (1 - min(1, target_contrast / contrast_ref)));
  //   P(YES | failed) = sigmoid(logit(false_positive)
  //     + fp_logit_motion * min(1, motion / motion_ref));
  // Without measured evidence (no masks: an Oracle from the CLI) the lighting term uses
  // |ln(lighting_scale)| and the motion and contrast terms are 0.
  double fn_logit_base = -5.0;
  double fn_logit_occlusion = 0.0;
  double fn_logit_lighting = 0.0;
  double fn_logit_motion = 0.0;
  double fn_logit_contrast = 0.0;
  double luminance_ref = 0.2;  // mean grey (0..1) below which a frame counts as dark
  double motion_ref = 0.02;    // image-width fraction of displacement that is plainly visible
  double contrast_ref = 0.1;   // grey difference (0..1) that makes the target stand out
  double external_false_positive = 0.0;
  double fp_logit_motion = 0.0;

  FormatModel format;
  std::map<Role, LatencyModel> latency;
  TokenModel tokens;

  // The external checker's error probabilities for an oracle (its evidence when measured).
  double ExternalFalseNegative(const Oracle& o) const;
  double ExternalFalsePositive(const Oracle& o) const;
  // P(NO) of the internal checker for a proposal with error `e`.
  double InternalNo(ProposalError e) const;
};

// Loads every profile in `file` (default: DataPath("configs/synthetic_profiles.json")).
// Strict: unknown keys, probabilities outside [0, 1], exclusive rates summing above 1 and
// missing roles are InputErrors naming the file and path. The keys added for behaviour beyond
// the first profiles (magnitude, memory, comparatives, detection by kind, image evidence) are
// optional with the defaults above (detection by kind defaults to `detection`).
std::map<std::string, SyntheticProfile> LoadSyntheticProfiles(
    const std::filesystem::path& file = {});

// The numeric profile parameters a --vlm label (`synthetic:o4-mini{fn_logit_base=-1.5}`,
// common/profile_label.h) or a grid's sweep can set, by their member names above:
// p_opposite, p_too_small, ..., fn_logit_base, ..., fp_logit_motion. Format rates, latency and
// tokens are not among them. Setting one changes that member only (internal_detection does not
// move the by-kind detections that defaulted to it when the profile was loaded).
struct ProfileParameter {
  const char* name;                  // the member name, e.g. "fn_logit_base"
  double SyntheticProfile::*member;  // the member it sets
  const char* range;                 // "a probability in [0, 1]", "a positive number", ...
};
const std::vector<ProfileParameter>& ProfileParameters();
// The parameter named `name`, or nullptr.
const ProfileParameter* FindProfileParameter(const std::string& name);
// "p_opposite, p_too_small, ...": the names, for error messages.
std::string ProfileParameterNames();

// Sets the parameter `name` of `profile` to `value`. An InputError "WHERE: expected ..., found
// ..." for an unknown name, a value outside the parameter's range, or exclusive rates that then
// sum above 1 (the loader's rules).
void SetProfileParameter(SyntheticProfile* profile, const std::string& name, double value,
                         const std::string& where);

// The profile a synthetic configuration plays: `name` from `file` (the shipped file when
// empty) with `overrides` applied in order. An InputError naming `where` for an unknown profile
// or a bad override.
SyntheticProfile ResolveSyntheticProfile(
    const std::filesystem::path& file, const std::string& name,
    const std::vector<std::pair<std::string, double>>& overrides, const std::string& where);

}  // namespace replanbench::vlm
