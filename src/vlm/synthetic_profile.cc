#include "replanbench/vlm/synthetic_profile.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "replanbench/common/enum_names.h"
#include "replanbench/common/error.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/profile_label.h"
#include "replanbench/common/provenance.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

double Probability(JsonReader& r, const char* key) {
  const double p = r.Number(key);
  if (!(p >= 0.0 && p <= 1.0)) r.Fail(key, "a probability in [0, 1]", std::to_string(p));
  return p;
}

// an optional probability (keys added after the first profiles)
double Probability(JsonReader& r, const char* key, double fallback) {
  return r.Has(key) ? Probability(r, key) : fallback;
}

double Positive(JsonReader& r, const char* key, double fallback) {
  const double v = r.Number(key, fallback);
  if (!(v > 0.0)) r.Fail(key, "a positive number", std::to_string(v));
  return v;
}

void SkipComment(JsonReader& r) {
  if (r.Has("$comment")) r.Raw("$comment");
}

void CheckSum(JsonReader& r, const char* what, double sum) {
  if (sum > 1.0 + 1e-12) {
    r.Fail("", std::string("exclusive rates (") + what + ") summing to at most 1",
           "a sum of " + std::to_string(sum));
  }
}

SyntheticProfile ReadProfile(JsonReader& r, const std::string& name) {
  SyntheticProfile p;
  p.name = name;
  SkipComment(r);
  p.model_id = r.String("model_id", "synthetic/" + name);
  {
    JsonReader s = r.Object("selection");
    SkipComment(s);
    p.p_opposite = Probability(s, "p_opposite");
    p.p_too_small = Probability(s, "p_too_small");
    p.p_out_of_set = Probability(s, "p_out_of_set");
    p.p_fallback_invalid = Probability(s, "p_fallback_invalid");
    p.magnitude_scale = Positive(s, "magnitude_scale", p.magnitude_scale);
    CheckSum(s, "p_opposite + p_too_small + p_out_of_set",
             p.p_opposite + p.p_too_small + p.p_out_of_set);
    s.Finish();
  }
  if (r.Has("memory")) {
    JsonReader m = r.Object("memory");
    SkipComment(m);
    p.p_repropose = Probability(m, "p_repropose");
    p.p_repair = Probability(m, "p_repair");
    m.Finish();
  }
  {
    JsonReader t = r.Object("tools");
    SkipComment(t);
    p.p_wrong_tool = Probability(t, "p_wrong_tool");
    p.p_tool_out_of_set = Probability(t, "p_out_of_set");
    p.p_comparative_reversed = Probability(t, "p_comparative_reversed", 0.0);
    p.p_comparative_overshoot = Probability(t, "p_comparative_overshoot", 0.0);
    CheckSum(t, "p_wrong_tool + p_out_of_set", p.p_wrong_tool + p.p_tool_out_of_set);
    CheckSum(t, "p_comparative_reversed + p_comparative_overshoot + p_out_of_set",
             p.p_comparative_reversed + p.p_comparative_overshoot + p.p_tool_out_of_set);
    t.Finish();
  }
  {
    JsonReader i = r.Object("internal");
    SkipComment(i);
    p.internal_detection = Probability(i, "detection");
    p.internal_detection_too_small = Probability(i, "detection_too_small", p.internal_detection);
    p.internal_detection_fallback = Probability(i, "detection_fallback", p.internal_detection);
    p.internal_detection_wrong_tool = Probability(i, "detection_wrong_tool", p.internal_detection);
    p.internal_false_alarm = Probability(i, "false_alarm");
    i.Finish();
  }
  {
    JsonReader e = r.Object("external");
    SkipComment(e);
    p.fn_logit_base = e.Number("fn_logit_base");
    p.fn_logit_occlusion = e.Number("fn_logit_occlusion");
    p.fn_logit_lighting = e.Number("fn_logit_lighting");
    p.fn_logit_motion = e.Number("fn_logit_motion", 0.0);
    p.fn_logit_contrast = e.Number("fn_logit_contrast", 0.0);
    p.luminance_ref = Positive(e, "luminance_ref", p.luminance_ref);
    p.motion_ref = Positive(e, "motion_ref", p.motion_ref);
    p.contrast_ref = Positive(e, "contrast_ref", p.contrast_ref);
    p.external_false_positive = Probability(e, "false_positive");
    p.fp_logit_motion = e.Number("fp_logit_motion", 0.0);
    e.Finish();
  }
  {
    JsonReader f = r.Object("format");
    SkipComment(f);
    p.format.p_code_fence = Probability(f, "p_code_fence");
    p.format.p_prose_wrap = Probability(f, "p_prose_wrap");
    p.format.p_plain_text = Probability(f, "p_plain_text");
    p.format.p_truncated = Probability(f, "p_truncated");
    p.format.p_wrong_keys = Probability(f, "p_wrong_keys");
    CheckSum(f, "all format rates",
             p.format.p_code_fence + p.format.p_prose_wrap + p.format.p_plain_text +
                 p.format.p_truncated + p.format.p_wrong_keys);
    f.Finish();
  }
  {
    JsonReader l = r.Object("latency");
    SkipComment(l);
    for (Role role :
         {Role::kSelectFixation, Role::kSelectTools, Role::kInternal, Role::kExternal}) {
      JsonReader m = l.Object(RoleName(role));
      LatencyModel lm;
      lm.mean_s = m.Number("mean_s");
      lm.sigma = m.Number("sigma");
      if (!(lm.mean_s > 0.0)) m.Fail("mean_s", "a positive number of seconds", "<= 0");
      if (!(lm.sigma >= 0.0 && lm.sigma < 3.0)) m.Fail("sigma", "a number in [0, 3)", "other");
      m.Finish();
      p.latency[role] = lm;
    }
    l.Finish();
  }
  {
    JsonReader t = r.Object("tokens");
    SkipComment(t);
    p.tokens.reasoning_tokens_median = t.Number("reasoning_tokens_median");
    p.tokens.reasoning_tokens_sigma = t.Number("reasoning_tokens_sigma");
    p.tokens.tokens_per_image = t.Number("tokens_per_image");
    t.Finish();
  }
  r.Finish();
  return p;
}

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double Logit(double p) {
  const double q = std::clamp(p, 1e-9, 1.0 - 1e-9);
  return std::log(q / (1.0 - q));
}

}  // namespace

constexpr auto kProposalErrorNames =
    std::to_array<EnumName<ProposalError>>({{ProposalError::kNone, "none"},
                                            {ProposalError::kOpposite, "opposite"},
                                            {ProposalError::kTooSmall, "too_small"},
                                            {ProposalError::kFallback, "fallback"},
                                            {ProposalError::kWrongTool, "wrong_tool"}});
static_assert(CoversEnum(kProposalErrorNames));

const char* ProposalErrorName(ProposalError e) { return NameOf(kProposalErrorNames, e); }

double SyntheticProfile::InternalNo(ProposalError e) const {
  switch (e) {
    case ProposalError::kNone:
      return internal_false_alarm;
    case ProposalError::kOpposite:
      return internal_detection;
    case ProposalError::kTooSmall:
      return internal_detection_too_small;
    case ProposalError::kFallback:
      return internal_detection_fallback;
    case ProposalError::kWrongTool:
      return internal_detection_wrong_tool;
  }
  return internal_detection;
}

namespace {

// the evidence of an oracle: the measured one, or the visible fractions and lighting alone
ImageEvidence EvidenceOf(const Oracle& o) {
  if (o.evidence) return *o.evidence;
  ImageEvidence e;
  e.target_visible_before = o.visible_fraction_before;
  e.target_visible_after = o.visible_fraction_after;
  e.lighting_scale = o.lighting_scale;
  return e;
}

double Saturate(double x, double ref) { return std::clamp(x / ref, 0.0, 1.0); }

}  // namespace

double SyntheticProfile::ExternalFalseNegative(const Oracle& o) const {
  const ImageEvidence e = EvidenceOf(o);
  const double visible =
      std::clamp(std::min(e.target_visible_before, e.target_visible_after), 0.0, 1.0);
  double x = fn_logit_base + fn_logit_occlusion * (1.0 - visible);
  if (e.measured) {
    x += fn_logit_lighting *
         std::max(0.0, std::log(luminance_ref / std::max(e.luminance_after, 1e-6)));
    x += fn_logit_motion * (1.0 - Saturate(e.motion, motion_ref));
    x += fn_logit_contrast * (1.0 - Saturate(e.target_contrast, contrast_ref));
  } else {
    x += fn_logit_lighting * std::abs(std::log(std::max(e.lighting_scale, 1e-6)));
  }
  return Sigmoid(x);
}

double SyntheticProfile::ExternalFalsePositive(const Oracle& o) const {
  const ImageEvidence e = EvidenceOf(o);
  if (!e.measured || fp_logit_motion == 0.0) return external_false_positive;
  return Sigmoid(Logit(external_false_positive) + fp_logit_motion * Saturate(e.motion, motion_ref));
}

const std::vector<ProfileParameter>& ProfileParameters() {
  static const char* kProbability = "a probability in [0, 1]";
  static const char* kPositive = "a positive number";
  static const char* kReal = "a finite number";
  using P = SyntheticProfile;
  static const std::vector<ProfileParameter> kParameters = {
      {"p_opposite", &P::p_opposite, kProbability},
      {"p_too_small", &P::p_too_small, kProbability},
      {"p_out_of_set", &P::p_out_of_set, kProbability},
      {"p_fallback_invalid", &P::p_fallback_invalid, kProbability},
      {"magnitude_scale", &P::magnitude_scale, kPositive},
      {"p_repropose", &P::p_repropose, kProbability},
      {"p_repair", &P::p_repair, kProbability},
      {"p_wrong_tool", &P::p_wrong_tool, kProbability},
      {"p_tool_out_of_set", &P::p_tool_out_of_set, kProbability},
      {"p_comparative_reversed", &P::p_comparative_reversed, kProbability},
      {"p_comparative_overshoot", &P::p_comparative_overshoot, kProbability},
      {"internal_detection", &P::internal_detection, kProbability},
      {"internal_detection_too_small", &P::internal_detection_too_small, kProbability},
      {"internal_detection_fallback", &P::internal_detection_fallback, kProbability},
      {"internal_detection_wrong_tool", &P::internal_detection_wrong_tool, kProbability},
      {"internal_false_alarm", &P::internal_false_alarm, kProbability},
      {"fn_logit_base", &P::fn_logit_base, kReal},
      {"fn_logit_occlusion", &P::fn_logit_occlusion, kReal},
      {"fn_logit_lighting", &P::fn_logit_lighting, kReal},
      {"fn_logit_motion", &P::fn_logit_motion, kReal},
      {"fn_logit_contrast", &P::fn_logit_contrast, kReal},
      {"luminance_ref", &P::luminance_ref, kPositive},
      {"motion_ref", &P::motion_ref, kPositive},
      {"contrast_ref", &P::contrast_ref, kPositive},
      {"external_false_positive", &P::external_false_positive, kProbability},
      {"fp_logit_motion", &P::fp_logit_motion, kReal},
  };
  return kParameters;
}

const ProfileParameter* FindProfileParameter(const std::string& name) {
  for (const ProfileParameter& p : ProfileParameters()) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

std::string ProfileParameterNames() {
  std::string out;
  for (const ProfileParameter& p : ProfileParameters())
    out += (out.empty() ? "" : ", ") + std::string(p.name);
  return out;
}

void SetProfileParameter(SyntheticProfile* profile, const std::string& name, double value,
                         const std::string& where) {
  const ProfileParameter* p = FindProfileParameter(name);
  if (!p) {
    throw InputError(where + ": expected a synthetic-profile parameter (" +
                     ProfileParameterNames() + "), found \"" + name + "\"");
  }
  const std::string range = p->range;
  const bool ok = !std::isfinite(value)                ? false
                  : range == "a probability in [0, 1]" ? value >= 0.0 && value <= 1.0
                  : range == "a positive number"       ? value > 0.0
                                                       : true;
  if (!ok) {
    throw InputError(where + ": expected " + range + " for " + name + ", found " +
                     FormatNumber(value));
  }
  profile->*(p->member) = value;
  const SyntheticProfile& q = *profile;
  const std::pair<const char*, double> sums[] = {
      {"p_opposite + p_too_small + p_out_of_set", q.p_opposite + q.p_too_small + q.p_out_of_set},
      {"p_wrong_tool + p_tool_out_of_set", q.p_wrong_tool + q.p_tool_out_of_set},
      {"p_comparative_reversed + p_comparative_overshoot + p_tool_out_of_set",
       q.p_comparative_reversed + q.p_comparative_overshoot + q.p_tool_out_of_set},
  };
  for (const auto& [what, sum] : sums) {
    if (sum > 1.0 + 1e-12) {
      throw InputError(where + ": expected exclusive rates (" + what +
                       ") summing to at most 1 "
                       "with " +
                       name + " = " + FormatNumber(value) + ", found a sum of " +
                       FormatNumber(sum));
    }
  }
}

SyntheticProfile ResolveSyntheticProfile(
    const std::filesystem::path& file, const std::string& name,
    const std::vector<std::pair<std::string, double>>& overrides, const std::string& where) {
  const auto profiles = LoadSyntheticProfiles(file);
  auto it = profiles.find(name);
  if (it == profiles.end()) {
    std::string names;
    for (const auto& [n, p] : profiles) names += (names.empty() ? "" : ", ") + n;
    throw InputError(where + ": unknown synthetic profile \"" + name + "\" (profiles: " + names +
                     ")");
  }
  SyntheticProfile profile = it->second;
  for (const auto& [parameter, value] : overrides) {
    SetProfileParameter(&profile, parameter, value, where);
  }
  return profile;
}

std::map<std::string, SyntheticProfile> LoadSyntheticProfiles(const std::filesystem::path& file) {
  const std::filesystem::path f = file.empty() ? DataPath("configs/synthetic_profiles.json") : file;
  const json j = ReadJsonFile(f);
  JsonReader top(j, f.string());
  std::map<std::string, SyntheticProfile> out;
  for (const std::string& name : top.Keys()) {
    if (name == "$comment") {
      top.Raw(name);
      continue;
    }
    JsonReader r = top.Object(name);
    out.emplace(name, ReadProfile(r, name));
  }
  top.Finish();
  if (out.empty()) throw InputError(f.string() + ": expected at least one profile");
  return out;
}

}  // namespace replanbench::vlm
