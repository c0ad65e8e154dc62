// Synthetic models: seeded, deterministic stand-ins for the paper's three configurations.
//
// SYNTHETIC: a profile (configs/synthetic_profiles.json, strict-loaded) is simulated model
// behaviour, not a measurement of a model; results from synthetic models are labelled so
// wherever they appear. Each model writes its answer in the wire format of a real model: JSON
// text in a chat-completions-shaped response body, which the same decoder and parser as the HTTP
// path then read. Latency is drawn from a per-role log-normal and reported as modelled
// (Response::latency_modelled); nothing sleeps.
//
// What each model decides from (docs/ARCHITECTURE.md, vlm, has the full list):
// - From the prompt (Request::shown, the same facts the rendered text shows): the instruction,
//   this instruction's feedback (earlier targets, e_logic and e_phys reasons, including the ids
//   a rejection names), the proposal under review, the held tool and the tools' sizes.
// - From ground truth (Request::oracle), labelled: which candidates move the instructed way and
//   by what fraction of the travel (a real model reads this off the candidate poses in the
//   prompt; the synthetic one takes it from the harness so that its errors land at the profile's
//   rates), the expected tool, whether an execution really succeeded, and the image evidence the
//   harness measured on the before/after images (common/image_evidence.h).
//
// Behaviour per call, with one seed per (episode, step, role, attempt) (Request::sample_seed):
// - Fixation selection. Error kinds, exclusive: opposite direction, too small, an out-of-set
//   (hallucinated) id; otherwise correct. Within a kind the ids are drawn without replacement,
//   weighted exp(-(f - f_min) / magnitude_scale) over the travel fraction f of the kind's
//   candidates: a preference for the smallest adequate move ("a little"), with spread. A correct
//   first choice may carry an invalid fallback id. After feedback in this instruction: with
//   p_repropose the last rejected proposal is proposed again (the paper, Section 3.2), else with
//   p_repair a correct answer avoiding the rejected ids, else a fresh draw.
// - Tool selection: named tool or a comparative ("a bigger one") read from the instruction and
//   the held tool; errors: a neighbouring size (named), the reversed comparative, overshooting
//   by a size, an invented tool; the same memory as fixation.
// - Internal checker: its truth is ConsistentProposal (below); P(NO | inconsistent) depends on
//   the kind of error, P(NO | consistent) is the false alarm rate. Its NO reason names the ids.
// - External checker: P(NO | succeeded) and P(YES | failed) are logistic in the image evidence
//   (ExternalFalseNegative, ExternalFalsePositive).
//
// Without an Oracle a synthetic model cannot be right: selection then picks uniformly among the
// allowed ids and verdicts are coin flips at the profile's base rates (documented, not hidden).
//
// Units: seconds of modelled latency, tokens. Threads: the profile is read-only; a synthetic
// backend belongs to one client (one per episode thread). Errors: the profiles file is loaded
// strictly (InputError naming file and path); calls never throw, their failures are outcomes.
#pragma once

#include <cstdint>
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

// The internal checker's truth for a fixation proposal, judged the way a real checker would
// from the candidate poses: with k = min(3, number of valid candidates), the proposal is
// consistent when k >= 1 and its first k ids are distinct valid candidates (the ids move the
// instructed way by at least the minimum fraction, valid first); ids after the k-th are not
// judged, so a step with fewer than three valid candidates can be passed. Otherwise the error is
// kOpposite (the first failing id moves the wrong way), kTooSmall (it moves the right way but
// too little, or is not a known candidate) when that id is the first, else kFallback.
ProposalError ConsistentProposal(const std::vector<CandidateTruth>& candidates,
                                 const std::vector<std::string>& ids);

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
