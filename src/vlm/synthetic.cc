#include "replanbench/vlm/synthetic.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "replanbench/common/rng.h"
#include "replanbench/vlm/lexicon.h"
#include "synthetic_grip.h"

namespace replanbench::vlm {
namespace {

using nlohmann::json;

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

// draws up to `n` distinct candidates from `pool` without replacement, each draw weighted
// exp(-(f - f_min) / scale) over the candidates' travel fractions f: the smallest move first,
// with spread
std::vector<std::string> DrawByMagnitude(Rng& rng, std::vector<const CandidateTruth*> pool,
                                         std::size_t n, double scale,
                                         std::set<std::string>* taken) {
  std::vector<std::string> out;
  pool.erase(std::remove_if(pool.begin(), pool.end(),
                            [&](const CandidateTruth* c) { return taken->count(c->id) > 0; }),
             pool.end());
  while (out.size() < n && !pool.empty()) {
    double f_min = 1e9;
    for (const CandidateTruth* c : pool) f_min = std::min(f_min, c->travel_fraction);
    std::vector<double> w;
    double total = 0;
    for (const CandidateTruth* c : pool) {
      w.push_back(std::exp(-(c->travel_fraction - f_min) / scale));
      total += w.back();
    }
    double u = rng.Uniform() * total;
    std::size_t k = 0;
    while (k + 1 < pool.size() && u >= w[k]) u -= w[k++];
    out.push_back(pool[k]->id);
    taken->insert(pool[k]->id);
    pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(k));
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

std::string Join(const std::vector<std::string>& ids) {
  std::string out;
  for (const auto& id : ids) out += (out.empty() ? "" : ", ") + id;
  return out;
}

// splits "a, b, c" (a Selected Action Target line, or the list in a rejection's brackets)
std::vector<std::string> SplitIds(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text + ",") {
    if (c == ',') {
      const auto b = cur.find_first_not_of(' '), e = cur.find_last_not_of(' ');
      if (b != std::string::npos) out.push_back(cur.substr(b, e - b + 1));
      cur.clear();
    } else {
      cur += c;
    }
  }
  return out;
}

// The rejected proposals of this instruction, oldest first, as the feedback shows them: the
// target before an external rejection ("Selected Action Target: ..." then "External correction
// feedback: ..."), and the ids an internal rejection names in brackets ("... [4, 7, 9] ...").
struct Memory {
  bool had_feedback = false;
  std::vector<std::vector<std::string>> rejected;
  std::set<std::string> rejected_ids;
};

Memory ReadMemory(const Shown& shown) {
  static const std::string kTarget = "Selected Action Target: ";
  static const std::string kInternal = "Internal correction feedback: ";
  static const std::string kExternal = "External correction feedback: ";
  Memory m;
  std::vector<std::string> last_target;
  for (const std::string& line : shown.feedback) {
    if (line.rfind(kTarget, 0) == 0) {
      last_target = SplitIds(line.substr(kTarget.size()));
    } else if (line.rfind(kExternal, 0) == 0) {
      m.had_feedback = true;
      if (!last_target.empty()) m.rejected.push_back(last_target);
      last_target.clear();
    } else if (line.rfind(kInternal, 0) == 0) {
      m.had_feedback = true;
      const auto open = line.find('['), close = line.find(']', open);
      if (open != std::string::npos && close != std::string::npos) {
        const auto ids = SplitIds(line.substr(open + 1, close - open - 1));
        if (!ids.empty()) m.rejected.push_back(ids);
      }
    }
  }
  for (const auto& r : m.rejected) m.rejected_ids.insert(r.begin(), r.end());
  return m;
}

// the memory decision of one call after feedback
enum class Recall { kNone, kRepropose, kRepair };

Recall Decide(const SyntheticProfile& p, const Memory& m, Rng& rng) {
  if (!m.had_feedback) return Recall::kNone;
  const double u = rng.Uniform();
  if (!m.rejected.empty() && u < p.p_repropose) return Recall::kRepropose;
  if (rng.Uniform() < p.p_repair) return Recall::kRepair;
  return Recall::kNone;
}

struct Semantic {
  json object;        // the answer in the role's schema keys
  std::string plain;  // the same answer in the paper's plain-text format
};

Semantic FixationAnswer(std::vector<std::string> ids, const std::string& reason) {
  Semantic s;
  s.object = json::object();
  std::string plain;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string key = "new_grasp_" + std::to_string(k + 1);
    // fewer than three candidates: the model repeats its last choice
    const std::string id = k < ids.size() ? ids[k] : (ids.empty() ? "0" : ids.back());
    // an id read back from feedback text may not be a number: written as the model would, a
    // string, which the parser then refuses like any other malformed id
    const bool numeric =
        !id.empty() && id.size() < 19 &&
        std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; });
    s.object[key] = numeric ? json(std::stoll(id)) : json(id);
    plain += "New grasp " + std::to_string(k + 1) + ": " + id + "\n";
  }
  s.object["reason"] = reason;
  s.plain = plain + "Reason: '" + reason + "'";
  return s;
}

Semantic Fixation(const SyntheticProfile& p, const Request& req, Rng& rng) {
  if (!req.oracle || req.oracle->candidates.empty()) {
    std::set<std::string> taken;
    return FixationAnswer(Draw(rng, req.allowed_ids, {}, 3, &taken),
                          "Selected candidates that appear to follow the instruction.");
  }
  const std::vector<CandidateTruth>& all = req.oracle->candidates;
  std::vector<const CandidateTruth*> valid, opposite, small, every;
  for (const auto& c : all) {
    every.push_back(&c);
    if (c.valid) {
      valid.push_back(&c);
    } else if (c.displacement_m < 0.0) {
      opposite.push_back(&c);
    } else {
      small.push_back(&c);
    }
  }
  // the kind's candidates by magnitude, topped up with the others nearest in magnitude
  auto draw = [&](const std::vector<const CandidateTruth*>& kind, std::set<std::string>* taken) {
    std::vector<std::string> ids = DrawByMagnitude(rng, kind, 3, p.magnitude_scale, taken);
    if (ids.size() < 3) {
      std::vector<const CandidateTruth*> rest = every;
      std::sort(rest.begin(), rest.end(), [](const CandidateTruth* a, const CandidateTruth* b) {
        return std::abs(a->displacement_m) < std::abs(b->displacement_m) ||
               (std::abs(a->displacement_m) == std::abs(b->displacement_m) && a->id < b->id);
      });
      for (const CandidateTruth* c : rest) {
        if (ids.size() == 3) break;
        if (taken->insert(c->id).second) ids.push_back(c->id);
      }
    }
    return ids;
  };

  // memory of this instruction's rejections
  const Memory memory = ReadMemory(req.shown);
  const Recall recall = Decide(p, memory, rng);
  if (recall == Recall::kRepropose) {
    return FixationAnswer(memory.rejected.back(),
                          "These candidates move the grasp in the instructed direction; the "
                          "earlier selection still fits the instruction best.");
  }
  if (recall == Recall::kRepair) {
    // avoid the rejected ids while enough valid candidates remain
    std::vector<const CandidateTruth*> fresh;
    for (const CandidateTruth* c : valid) {
      if (!memory.rejected_ids.count(c->id)) fresh.push_back(c);
    }
    std::set<std::string> taken;
    const auto& pool = fresh.size() >= std::min<std::size_t>(3, valid.size()) ? fresh : valid;
    return FixationAnswer(draw(pool, &taken),
                          "Revised after the feedback: these candidates move the grasp in the "
                          "instructed direction by at least 10 percent of the travel range.");
  }

  // a fresh draw at the profile's error rates
  std::set<std::string> taken;
  const double u = rng.Uniform();
  if (u < p.p_opposite) {
    return FixationAnswer(draw(opposite, &taken),
                          "These candidates move the grasp in the instructed direction.");
  }
  if (u < p.p_opposite + p.p_too_small) {
    return FixationAnswer(draw(small, &taken),
                          "These candidates adjust the grasp slightly as instructed.");
  }
  std::vector<std::string> ids = draw(valid, &taken);
  if (ids.size() == 3 && valid.size() >= 3 && rng.Bernoulli(p.p_fallback_invalid)) {
    std::vector<const CandidateTruth*> invalid;
    for (const CandidateTruth* c : every) {
      if (!c->valid && !taken.count(c->id)) invalid.push_back(c);
    }
    if (!invalid.empty()) {
      // the invalid fallback nearest the threshold: a near miss
      std::set<std::string> none;
      ids[1 + rng.UniformInt(2)] = DrawByMagnitude(rng, invalid, 1, p.magnitude_scale, &none)[0];
    }
  }
  if (u < p.p_opposite + p.p_too_small + p.p_out_of_set && !ids.empty()) {
    std::vector<std::string> known = req.allowed_ids;
    if (known.empty()) {
      for (const CandidateTruth* c : every) known.push_back(c->id);
    }
    ids[rng.UniformInt(ids.size())] = HallucinatedId(rng, known);
  }
  return FixationAnswer(ids,
                        "These candidates move the grasp in the instructed direction by more than "
                        "10 percent of the travel range.");
}

// the `k`-th nearest tool (1 = the nearest) on side `sign` of size `from`, "" when none
std::string Nth(const std::vector<std::pair<double, std::string>>& sizes, double from, int sign,
                int k) {
  std::vector<std::pair<double, std::string>> side;
  for (const auto& s : sizes) {
    if (sign * (s.first - from) > 1e-9) side.emplace_back(std::abs(s.first - from), s.second);
  }
  std::sort(side.begin(), side.end());
  return static_cast<int>(side.size()) >= k ? side[k - 1].second : "";
}

Semantic ToolAnswer(const std::string& tool) {
  Semantic s;
  const std::string reason = "This tool matches the requested size and the instruction.";
  s.object = {{"new_tool", tool}, {"reason", reason}};
  s.plain = "New tool: " + tool + "\nReason: '" + reason + "'";
  return s;
}

Semantic Tools(const SyntheticProfile& p, const Request& req, Rng& rng) {
  const std::vector<std::string>& tools = req.allowed_ids;
  if (!req.oracle || req.oracle->expected_tool.empty()) {
    return ToolAnswer(tools.empty() ? "hex_driver" : Pick(rng, tools));
  }
  const std::string& expected = req.oracle->expected_tool;
  const Memory memory = ReadMemory(req.shown);
  const Recall recall = Decide(p, memory, rng);
  if (recall == Recall::kRepropose && !memory.rejected.back().empty()) {
    return ToolAnswer(memory.rejected.back().front());
  }
  if (recall == Recall::kRepair) return ToolAnswer(expected);

  // sizes as the prompt lists them
  std::vector<std::pair<double, std::string>> sizes;
  double held = 0, want = 0;
  for (const auto& [name, text] : req.shown.tools) {
    sizes.emplace_back(ReadSizeMm(text).value_or(0), name);
    if (name == req.shown.current_tool) held = sizes.back().first;
    if (name == expected) want = sizes.back().first;
  }
  const int comparative =
      req.shown.current_tool.empty() ? 0 : ReadComparative(req.shown.instruction);
  static const std::vector<std::string> kInvented = {"hex_7mm", "torx_t20", "phillips_2",
                                                     "hex_1.5mm"};
  const double u = rng.Uniform();
  std::string tool = expected;
  if (comparative != 0) {
    if (u < p.p_comparative_reversed) {
      tool = Nth(sizes, held, -comparative, 1);
    } else if (u < p.p_comparative_reversed + p.p_comparative_overshoot) {
      tool = Nth(sizes, held, comparative, 2);
    } else if (u < p.p_comparative_reversed + p.p_comparative_overshoot + p.p_tool_out_of_set) {
      tool = Pick(rng, kInvented);
    }
  } else if (u < p.p_wrong_tool && tools.size() > 1) {
    // a neighbouring size, either side
    const std::string up = Nth(sizes, want, 1, 1), down = Nth(sizes, want, -1, 1);
    if (!up.empty() && !down.empty()) {
      tool = rng.Bernoulli(0.5) ? up : down;
    } else if (!up.empty() || !down.empty()) {
      tool = up.empty() ? down : up;
    } else {
      std::vector<std::string> wrong;
      for (const auto& t : tools) {
        if (t != expected) wrong.push_back(t);
      }
      tool = Pick(rng, wrong);
    }
  } else if (u < p.p_wrong_tool + p.p_tool_out_of_set) {
    tool = Pick(rng, kInvented);
  }
  if (tool.empty()) tool = expected;  // no tool lies that way: the model gets it right
  return ToolAnswer(tool);
}

// `reason_detail` names what the checker found (internal NO); "" for a generic reason
Semantic VerdictAnswer(const Request& req, bool yes, const std::string& reason_detail) {
  Semantic s;
  std::string reason;
  if (req.role == Role::kInternal) {
    reason = yes ? "The selected candidates are consistent with the instruction."
             : reason_detail.empty()
                 ? "The selected candidates do not move the grasp in the instructed "
                   "direction by at least 10 percent of the travel range."
                 : reason_detail;
  } else {
    reason = yes ? "The images show the instructed change of the grasp."
                 : "The before and after images do not show the instructed change.";
  }
  s.object = {{"verdict", yes ? "YES" : "NO"}, {"reason", reason}};
  s.plain = std::string(yes ? "YES" : "NO") + "\nReason: " + reason;
  return s;
}

Semantic Internal(const SyntheticProfile& p, const Request& req, Rng& rng) {
  const bool fixation = !req.shown.proposal_ids.empty();
  const bool grip = req.shown.proposal_grip.has_value();
  ProposalError error = ProposalError::kNone;
  if (grip) {
    // a grip proposal breaks the direction rule (as an opposite move) or the size rule
    if (req.oracle && !req.oracle->proposal_consistent) {
      error =
          req.oracle->grip_error == "size" ? ProposalError::kTooSmall : ProposalError::kOpposite;
    }
  } else if (fixation && req.oracle && !req.oracle->candidates.empty()) {
    error = ConsistentProposal(req.oracle->candidates, req.shown.proposal_ids);
  } else if (req.oracle && !req.oracle->proposal_consistent) {
    error = fixation ? ProposalError::kOpposite : ProposalError::kWrongTool;
  }
  const bool no = rng.Bernoulli(p.InternalNo(error));
  // the NO reason names the proposal, so the selector can tell what was rejected
  const std::string ids = grip       ? GripId(*req.shown.proposal_grip)
                          : fixation ? Join(req.shown.proposal_ids)
                                     : req.shown.proposal_tool;
  std::string detail;
  switch (error) {
    case ProposalError::kOpposite:
      detail = "moves the grasp the opposite way to the instruction.";
      break;
    case ProposalError::kTooSmall:
      detail = "does not move the grasp by at least 10 percent of the travel range.";
      break;
    case ProposalError::kFallback:
      detail = "includes a lower-ranked candidate that does not move the grasp as instructed.";
      break;
    case ProposalError::kWrongTool:
      detail = "is not the tool the instruction asks for.";
      break;
    case ProposalError::kNone:
      detail = fixation ? "may not move the grasp far enough in the instructed direction."
                        : "may not be the tool the instruction asks for.";
      break;
  }
  if (grip) {
    detail = error == ProposalError::kOpposite ? "changes the grip the other way than asked."
             : error == ProposalError::kTooSmall
                 ? "does not change the grip by the amount asked."
                 : "may not change the grip as the instruction asks.";
  }
  return VerdictAnswer(req, !no, ids.empty() ? "" : "The proposal [" + ids + "] " + detail);
}

json WrongKeys(Role role, const json& o) {
  switch (role) {
    case Role::kSelectFixation:
      return {{"grasps", {o["new_grasp_1"], o["new_grasp_2"], o["new_grasp_3"]}},
              {"reason", o["reason"]}};
    case Role::kSelectTools:
      return {{"tool", o["new_tool"]}, {"explanation", o["reason"]}};
    case Role::kSelectGrip:
      return {{"width", o["width_mm"]}, {"force", o["force_n"]}, {"reason", o["reason"]}};
    default:
      return {{"answer", o["verdict"]}, {"reason", o["reason"]}};
  }
}

std::int64_t ApproxTokens(std::size_t chars) { return static_cast<std::int64_t>(chars / 4 + 1); }

}  // namespace

ProposalError ConsistentProposal(const std::vector<CandidateTruth>& candidates,
                                 const std::vector<std::string>& ids) {
  std::size_t n_valid = 0;
  for (const auto& c : candidates) n_valid += c.valid ? 1 : 0;
  const std::size_t k = std::min<std::size_t>(3, n_valid);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < std::max<std::size_t>(k, 1); ++i) {
    const CandidateTruth* c = nullptr;
    if (i < ids.size()) {
      for (const auto& t : candidates) {
        if (t.id == ids[i]) c = &t;
      }
    }
    const bool ok = c != nullptr && c->valid && seen.insert(c->id).second;
    if (ok) continue;
    if (i > 0) return ProposalError::kFallback;
    return c != nullptr && c->displacement_m < 0.0 ? ProposalError::kOpposite
                                                   : ProposalError::kTooSmall;
  }
  return ProposalError::kNone;
}

SyntheticReply SyntheticAnswer(const SyntheticProfile& p, const Request& req, std::uint64_t seed) {
  // one stream per decision kind, so changing one rate leaves the other draws alone
  Rng semantic_rng(Mix64(seed ^ HashString("semantic")));
  Rng format_rng(Mix64(seed ^ HashString("format")));
  Rng cost_rng(Mix64(seed ^ HashString("cost")));

  Semantic s;
  switch (req.role) {
    case Role::kSelectFixation:
      s = Fixation(p, req, semantic_rng);
      break;
    case Role::kSelectTools:
      s = Tools(p, req, semantic_rng);
      break;
    case Role::kSelectGrip: {
      GripAnswerText g = SyntheticGrip(p, req, semantic_rng);
      s.object = std::move(g.object);
      s.plain = std::move(g.plain);
      break;
    }
    case Role::kInternal:
      s = Internal(p, req, semantic_rng);
      break;
    case Role::kExternal: {
      const Oracle o = req.oracle.value_or(Oracle{});
      // with the gripper's measurements in the prompt, no image condition applies
      const double fn = o.grip_measurements_shown ? 1.0 / (1.0 + std::exp(-p.fn_logit_base))
                                                  : p.ExternalFalseNegative(o);
      const double fp =
          o.grip_measurements_shown ? p.external_false_positive : p.ExternalFalsePositive(o);
      const bool yes =
          o.execution_succeeded ? !semantic_rng.Bernoulli(fn) : semantic_rng.Bernoulli(fp);
      s = VerdictAnswer(req, yes, "");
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
          ? static_cast<std::int64_t>(std::llround(cost_rng.LogNormal(
                p.tokens.reasoning_tokens_median, p.tokens.reasoning_tokens_sigma)))
          : 0;
  const std::int64_t completion_tokens = ApproxTokens(text.size()) + reasoning_tokens;
  // a grip selection is timed as a tool selection (one Action Target, a short answer)
  const Role timed = req.role == Role::kSelectGrip ? Role::kSelectTools : req.role;
  const LatencyModel lm = p.latency.count(timed) ? p.latency.at(timed) : LatencyModel{};
  const double latency =
      cost_rng.LogNormal(lm.mean_s * std::exp(-0.5 * lm.sigma * lm.sigma), lm.sigma);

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
