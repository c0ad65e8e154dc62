#include "replanbench/vlm/synthetic.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "replanbench/common/error.h"
#include "replanbench/common/json_strict.h"
#include "replanbench/common/provenance.h"
#include "replanbench/common/rng.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

double Probability(JsonReader& r, const char* key) {
  const double p = r.Number(key);
  if (!(p >= 0.0 && p <= 1.0)) r.Fail(key, "a probability in [0, 1]", std::to_string(p));
  return p;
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
    CheckSum(s, "p_opposite + p_too_small + p_out_of_set",
             p.p_opposite + p.p_too_small + p.p_out_of_set);
    s.Finish();
  }
  {
    JsonReader t = r.Object("tools");
    SkipComment(t);
    p.p_wrong_tool = Probability(t, "p_wrong_tool");
    p.p_tool_out_of_set = Probability(t, "p_out_of_set");
    CheckSum(t, "p_wrong_tool + p_out_of_set", p.p_wrong_tool + p.p_tool_out_of_set);
    t.Finish();
  }
  {
    JsonReader i = r.Object("internal");
    SkipComment(i);
    p.internal_detection = Probability(i, "detection");
    p.internal_false_alarm = Probability(i, "false_alarm");
    i.Finish();
  }
  {
    JsonReader e = r.Object("external");
    SkipComment(e);
    p.fn_logit_base = e.Number("fn_logit_base");
    p.fn_logit_occlusion = e.Number("fn_logit_occlusion");
    p.fn_logit_lighting = e.Number("fn_logit_lighting");
    p.external_false_positive = Probability(e, "false_positive");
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
    for (Role role : {Role::kSelectFixation, Role::kSelectTools, Role::kInternal,
                      Role::kExternal}) {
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

std::string Pick(Rng& rng, const std::vector<std::string>& v) {
  return v[static_cast<std::size_t>(rng.UniformInt(v.size()))];
}

// draws `n` distinct ids from `primary`, topping up from `rest` (both shuffled), skipping
// `taken`
std::vector<std::string> Draw(Rng& rng, std::vector<std::string> primary,
                              std::vector<std::string> rest, std::size_t n,
                              std::set<std::string>* taken) {
  rng.Shuffle(primary);
  rng.Shuffle(rest);
  std::vector<std::string> out;
  for (auto* pool : {&primary, &rest}) {
    for (const auto& id : *pool) {
      if (out.size() == n) break;
      if (taken->insert(id).second) out.push_back(id);
    }
  }
  return out;
}

std::string HallucinatedId(Rng& rng, const std::vector<std::string>& allowed) {
  long long top = -1;
  for (const auto& id : allowed) {
    if (!id.empty() && id.size() < 10 &&
        std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      top = std::max(top, std::stoll(id));
    }
  }
  return std::to_string(top + 1 + static_cast<long long>(rng.UniformInt(5)));
}

struct Semantic {
  json object;  // the answer in the role's schema keys
  std::string plain;  // the same answer in the paper's plain-text format
};

Semantic Fixation(const SyntheticProfile& p, const Request& req, Rng& rng) {
  std::vector<std::string> valid, opposite, small, all;
  if (req.oracle && !req.oracle->candidates.empty()) {
    for (const auto& c : req.oracle->candidates) {
      all.push_back(c.id);
      if (c.valid) {
        valid.push_back(c.id);
      } else if (c.displacement_m < 0.0) {
        opposite.push_back(c.id);
      } else {
        small.push_back(c.id);
      }
    }
  } else {
    all = req.allowed_ids;
  }
  auto others = [&](const std::vector<std::string>& except) {
    std::vector<std::string> out;
    for (const auto& id : all) {
      if (std::find(except.begin(), except.end(), id) == except.end()) out.push_back(id);
    }
    return out;
  };
  std::vector<std::string> ids;
  std::set<std::string> taken;
  std::string reason;
  const double u = rng.Uniform();
  if (!req.oracle) {
    ids = Draw(rng, all, {}, 3, &taken);
    reason = "Selected candidates that appear to follow the instruction.";
  } else if (u < p.p_opposite) {
    ids = Draw(rng, opposite, others(opposite), 3, &taken);
    reason = "These candidates move the grasp in the instructed direction.";
  } else if (u < p.p_opposite + p.p_too_small) {
    ids = Draw(rng, small, others(small), 3, &taken);
    reason = "These candidates adjust the grasp slightly as instructed.";
  } else {
    ids = Draw(rng, valid, others(valid), 3, &taken);
    reason = "These candidates move the grasp in the instructed direction by more than 10 "
             "percent of the travel range.";
    if (ids.size() == 3 && rng.Bernoulli(p.p_fallback_invalid)) {
      std::vector<std::string> invalid = others(valid);
      for (const auto& id : ids) invalid.erase(std::remove(invalid.begin(), invalid.end(), id),
                                               invalid.end());
      if (!invalid.empty()) ids[1 + rng.UniformInt(2)] = Pick(rng, invalid);
    }
    if (u < p.p_opposite + p.p_too_small + p.p_out_of_set && !ids.empty()) {
      ids[rng.UniformInt(ids.size())] = HallucinatedId(rng, req.allowed_ids.empty()
                                                                ? all
                                                                : req.allowed_ids);
    }
  }
  Semantic s;
  s.object = json::object();
  std::string plain;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string key = "new_grasp_" + std::to_string(k + 1);
    // fewer than three candidates: the model repeats its last choice
    const std::string id = k < ids.size() ? ids[k] : (ids.empty() ? "0" : ids.back());
    s.object[key] = std::stoll(id);
    plain += "New grasp " + std::to_string(k + 1) + ": " + id + "\n";
  }
  s.object["reason"] = reason;
  s.plain = plain + "Reason: '" + reason + "'";
  return s;
}

Semantic Tools(const SyntheticProfile& p, const Request& req, Rng& rng) {
  std::string tool;
  const double u = rng.Uniform();
  const std::vector<std::string>& tools = req.allowed_ids;
  if (!req.oracle || req.oracle->expected_tool.empty()) {
    tool = tools.empty() ? "hex_driver" : Pick(rng, tools);
  } else if (u < p.p_wrong_tool && tools.size() > 1) {
    std::vector<std::string> wrong;
    for (const auto& t : tools) {
      if (t != req.oracle->expected_tool) wrong.push_back(t);
    }
    tool = Pick(rng, wrong);
  } else if (u < p.p_wrong_tool + p.p_tool_out_of_set) {
    static const std::vector<std::string> kInvented = {"hex_7mm", "torx_t20", "phillips_2",
                                                       "hex_1.5mm"};
    tool = Pick(rng, kInvented);
  } else {
    tool = req.oracle->expected_tool;
  }
  Semantic s;
  const std::string reason = "This tool matches the requested size and the instruction.";
  s.object = {{"new_tool", tool}, {"reason", reason}};
  s.plain = "New tool: " + tool + "\nReason: '" + reason + "'";
  return s;
}

Semantic VerdictAnswer(const Request& req, bool yes) {
  Semantic s;
  std::string reason;
  if (req.role == Role::kInternal) {
    reason = yes ? "The selected candidates are consistent with the instruction."
                 : "The selected candidates do not move the grasp in the instructed direction "
                   "by at least 10 percent of the travel range.";
  } else {
    reason = yes ? "The images show the instructed change of the grasp."
                 : "The before and after images do not show the instructed change.";
  }
  s.object = {{"verdict", yes ? "YES" : "NO"}, {"reason", reason}};
  s.plain = std::string(yes ? "YES" : "NO") + "\nReason: " + reason;
  return s;
}

json WrongKeys(Role role, const json& o) {
  switch (role) {
    case Role::kSelectFixation:
      return {{"grasps", {o["new_grasp_1"], o["new_grasp_2"], o["new_grasp_3"]}},
              {"reason", o["reason"]}};
    case Role::kSelectTools: return {{"tool", o["new_tool"]}, {"explanation", o["reason"]}};
    default: return {{"answer", o["verdict"]}, {"reason", o["reason"]}};
  }
}

std::int64_t ApproxTokens(std::size_t chars) { return static_cast<std::int64_t>(chars / 4 + 1); }

}  // namespace

double SyntheticProfile::ExternalFalseNegative(const Oracle& o) const {
  const double visible = std::clamp(std::min(o.visible_fraction_before, o.visible_fraction_after),
                                    0.0, 1.0);
  const double light = std::abs(std::log(std::max(o.lighting_scale, 1e-6)));
  return Sigmoid(fn_logit_base + fn_logit_occlusion * (1.0 - visible) +
                 fn_logit_lighting * light);
}

std::map<std::string, SyntheticProfile> LoadSyntheticProfiles(const std::filesystem::path& file) {
  const std::filesystem::path f =
      file.empty() ? DataPath("configs/synthetic_profiles.json") : file;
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

SyntheticReply SyntheticAnswer(const SyntheticProfile& p, const Request& req,
                               std::uint64_t seed) {
  // one stream per decision kind, so changing one rate leaves the other draws alone
  Rng semantic_rng(Mix64(seed ^ HashString("semantic")));
  Rng format_rng(Mix64(seed ^ HashString("format")));
  Rng cost_rng(Mix64(seed ^ HashString("cost")));

  Semantic s;
  switch (req.role) {
    case Role::kSelectFixation: s = Fixation(p, req, semantic_rng); break;
    case Role::kSelectTools: s = Tools(p, req, semantic_rng); break;
    case Role::kInternal: {
      const bool consistent = req.oracle ? req.oracle->proposal_consistent : true;
      const double p_no = consistent ? p.internal_false_alarm : p.internal_detection;
      s = VerdictAnswer(req, !semantic_rng.Bernoulli(p_no));
      break;
    }
    case Role::kExternal: {
      const Oracle o = req.oracle.value_or(Oracle{});
      const bool yes = o.execution_succeeded
                           ? !semantic_rng.Bernoulli(p.ExternalFalseNegative(o))
                           : semantic_rng.Bernoulli(p.external_false_positive);
      s = VerdictAnswer(req, yes);
      break;
    }
  }

  // wire text with the profile's format faults
  std::string text = s.object.dump();
  std::string finish = "stop";
  const FormatModel& f = p.format;
  const double u = format_rng.Uniform();
  double edge = f.p_code_fence;
  if (u < edge) {
    text = "```json\n" + s.object.dump(2) + "\n```";
  } else if (u < (edge += f.p_prose_wrap)) {
    text = "Here is my answer based on the images and the candidate list:\n" + text +
           "\nLet me know if you need anything else.";
  } else if (u < (edge += f.p_plain_text)) {
    text = s.plain;
  } else if (u < (edge += f.p_truncated)) {
    text = text.substr(0, text.size() / 2);
    finish = "length";
  } else if (u < (edge += f.p_wrong_keys)) {
    text = WrongKeys(req.role, s.object).dump();
  }

  // modelled usage and latency
  std::size_t prompt_chars = req.system_prompt.size();
  int images = 0;
  for (const auto& part : req.user_content) {
    if (part.is_image()) {
      ++images;
    } else {
      prompt_chars += part.text.size();
    }
  }
  const std::int64_t prompt_tokens =
      ApproxTokens(prompt_chars) + static_cast<std::int64_t>(images * p.tokens.tokens_per_image);
  const std::int64_t reasoning_tokens =
      p.tokens.reasoning_tokens_median > 0.0
          ? static_cast<std::int64_t>(std::llround(
                cost_rng.LogNormal(p.tokens.reasoning_tokens_median, p.tokens.reasoning_tokens_sigma)))
          : 0;
  const std::int64_t completion_tokens = ApproxTokens(text.size()) + reasoning_tokens;
  const LatencyModel lm = p.latency.count(req.role) ? p.latency.at(req.role) : LatencyModel{};
  const double latency = cost_rng.LogNormal(lm.mean_s * std::exp(-0.5 * lm.sigma * lm.sigma),
                                            lm.sigma);

  json body = {
      {"id", "synthetic-" + std::to_string(seed)},
      {"object", "chat.completion"},
      {"created", 0},
      {"model", p.model_id},
      {"system_fingerprint", "synthetic-" + p.name},
      {"choices",
       json::array({{{"index", 0},
                     {"message", {{"role", "assistant"}, {"content", text}, {"refusal", nullptr}}},
                     {"logprobs", nullptr},
                     {"finish_reason", finish}}})},
      {"usage",
       {{"prompt_tokens", prompt_tokens},
        {"completion_tokens", completion_tokens},
        {"total_tokens", prompt_tokens + completion_tokens},
        {"completion_tokens_details", {{"reasoning_tokens", reasoning_tokens}}}}}};
  return SyntheticReply{body.dump(), latency};
}

}  // namespace replanbench::vlm
